"""dominfer's own object types and properties, registered as the built-in plugin's.

Every type descends from one of the generic roots (:data:`~dominfer.logic.registry.GENERIC_TYPES`):
the movables the robot picks up, and the fixtures that stay where they are. A peg's box is its base
plate; its stick (of height ``on_peg``'s ``height``) rises from the centre of the base's top, and
its type descends from ``support``, the classic Towers of Hanoi encoding: on(disk, disk|peg),
clear(peg).
"""

from __future__ import annotations

from dominfer.logic.object_models import PALETTE, TABLE_SIZE
from dominfer.logic.registry import DOMINFER

_GREY = (0.6, 0.6, 0.6, 1.0)

DOMINFER.object_type("block", "movable", size=(0.04, 0.04, 0.04), color=PALETTE["red"], mass=0.1)
DOMINFER.object_type("food", "movable", size=(0.04, 0.04, 0.03), color=(0.9, 0.6, 0.3, 1.0),
                     mass=0.08)  # fmt: skip
DOMINFER.object_type("plate", "movable", size=(0.1, 0.1, 0.015), color=(0.95, 0.95, 0.95, 1.0),
                     mass=0.2)  # fmt: skip
DOMINFER.object_type("pen", "movable", size=(0.016, 0.13, 0.016), color=(0.1, 0.1, 0.1, 1.0),
                     mass=0.02)  # fmt: skip
DOMINFER.object_type("paper", "movable", size=(0.09, 0.12, 0.002), color=(1.0, 1.0, 0.97, 1.0),
                     mass=0.01)  # fmt: skip
DOMINFER.object_type("disk", "movable", size=(0.05, 0.05, 0.02), shape="cylinder",
                     color=PALETTE["blue"], mass=0.05)  # fmt: skip
DOMINFER.object_type("table", "fixture", size=TABLE_SIZE, color=(0.75, 0.62, 0.45, 1.0))
DOMINFER.object_type("region", "fixture", size=(0.12, 0.12, 0.002), color=_GREY)
DOMINFER.object_type("sink", "fixture", size=(0.3, 0.3, 0.07), shape="tray",
                     color=(0.7, 0.75, 0.8, 1.0))  # fmt: skip
DOMINFER.object_type("stove", "fixture", size=(0.3, 0.3, 0.03), color=(0.2, 0.2, 0.2, 1.0))
DOMINFER.object_type("bin", "fixture", size=(0.3, 0.3, 0.08), shape="tray",
                     color=(0.3, 0.45, 0.3, 1.0))  # fmt: skip
DOMINFER.object_type("peg", "support", size=(0.1, 0.1, 0.01), shape="peg",
                     color=(0.5, 0.35, 0.2, 1.0), fixture=True)  # fmt: skip

DOMINFER.property("temperature", "degrees Celsius")
DOMINFER.property("dirt", "fraction of the surface that is dirty, 0..1")
DOMINFER.property("ink", "fraction of the surface drawn on, 0..1")
DOMINFER.property("label", "fraction of the label applied, 0..1")
