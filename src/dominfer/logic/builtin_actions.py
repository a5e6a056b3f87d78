"""dominfer's own action signatures and their typical effects, registered as the built-in plugin's.

The signatures are what the vocabulary offers; the preconditions and effects of a task's actions
are learned from its demonstrations. The typical effects say how segmentation recognises each
action in an unlabelled demonstration, and are registered in the order segmentation prefers them
when two explain a change equally well
(see :func:`dominfer.ingest.segment.action_effects.name_change`).
"""

from __future__ import annotations

from dominfer.logic.registry import DOMINFER

_O = ("o", "movable")
_FROM = "on_table(o)|in_sink(o)|on_stove(o)|in_bin(o)|in_region(o,r)"

DOMINFER.action(
    "pick", (_O,), effect=("+holding(o)!", "-hand_empty()", f"-{_FROM}!"),
    description="o is grasped and lifted off the table, a region, the sink, stove or bin",
)  # fmt: skip
DOMINFER.action(
    "unstack", (_O, ("u", "support")),
    effect=("+holding(o)!", "-hand_empty()", "-on(o,u)!", "+clear(u)"),
    description="o is grasped and lifted off the support u",
)  # fmt: skip
DOMINFER.action(
    "put_down", (_O,), effect=("-holding(o)!", "+hand_empty()", "+on_table(o)!"),
    description="held o is released onto the table",
)  # fmt: skip
DOMINFER.action(
    "stack", (_O, ("u", "support")),
    effect=("-holding(o)!", "+hand_empty()", "+on(o,u)!", "-clear(u)"),
    description="held o is released onto the support u",
)  # fmt: skip
DOMINFER.action(
    "place", (_O, ("r", "region")), effect=("-holding(o)!", "+hand_empty()", "+in_region(o,r)!"),
    description="held o is released into region r",
)  # fmt: skip
DOMINFER.action(
    "put_in_sink", (_O,), effect=("-holding(o)!", "+hand_empty()", "+in_sink(o)!"),
    description="held o is released into the sink",
)  # fmt: skip
DOMINFER.action(
    "put_on_stove", (_O,), effect=("-holding(o)!", "+hand_empty()", "+on_stove(o)!"),
    description="held o is released onto the stove",
)  # fmt: skip
DOMINFER.action(
    "put_in_bin", (_O,), effect=("-holding(o)!", "+hand_empty()", "+in_bin(o)!"),
    description="held o is released into the bin",
)  # fmt: skip
DOMINFER.action(
    "place_on_peg", (_O, ("p", "peg")),
    effect=("-holding(o)!", "+hand_empty()", "+on_peg(o,p)!"),
    description="held o is threaded onto peg p",
)  # fmt: skip
DOMINFER.action(
    "wash", (_O,), effect=("+cleaned(o)!",), event="cleaned", requires=("in_sink(o)",),
    description="o in the sink becomes clean",
)  # fmt: skip
DOMINFER.action(
    "cook", (_O,), effect=("+cooked(o)!",), event="cooked", requires=("on_stove(o)",),
    description="o on the stove becomes cooked",
)  # fmt: skip
DOMINFER.action(
    "draw", (("pen", "pen"), ("paper", "paper")), effect=("+drawn(paper)!",), event="drawn",
    requires=("holding(pen)",), description="paper is drawn on with the held pen",
)  # fmt: skip
DOMINFER.action(
    "label", (("pen", "pen"), _O), effect=("+labeled(o)!",), event="labeled",
    requires=("holding(pen)",), description="o is labelled with the held pen",
)  # fmt: skip
# Distractors: skills no task needs, so that choosing actions matters.
DOMINFER.action("push", (_O,), description="o is pushed along the table")
DOMINFER.action("rotate", (_O,), description="o is turned a quarter turn where it stands")
DOMINFER.action("inspect", (_O,), description="the camera looks at o from above")
