"""Where a task problem's objects stand: fixtures placed, movables drawn on the free table.

A problem sampler (:meth:`dominfer.logic.registry.Plugin.task`) gets a :class:`Layout` with the
table already on it and adds the task's fixtures and its movable objects: on a free spot of the
table (uniformly drawn within the arm's comfortable reach, no two footprints overlapping, room for
the gripper's fingers around each), on top of another object, or inside a tray. Every draw comes
from the layout's seeded generator, so the same seed gives the same problem. When the table has no
room left, the layout raises :class:`LayoutError` and the problem is drawn again from the next
key of the same seed.

A layout's :class:`ProblemSetting` says what it lays out on and with: the table
(:class:`~dominfer.logic.object_models.Tabletop`: its size and where objects may stand) and the
size of each object type where the sampler names none (:meth:`Layout.size_of`). The default
setting is the simulator's own: its 0.9 × 1.2 m table and every type's model size, so that the
same seed gives byte for byte the problem it always gave; a setting taken from a recorded scene
(:func:`dominfer.inference.validation.setting_from_scenes`) lays problems out in the user's
setup: their table's size, their objects' sizes.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from math import hypot
from types import MappingProxyType

import numpy as np

from dominfer.errors import LogicError
from dominfer.logic.geometry import Vec3
from dominfer.logic.object_models import (
    COLOR_NAMES,
    DEFAULT_TABLETOP,
    PALETTE,
    Color,
    Tabletop,
    model,
    support_height,
)
from dominfer.logic.task_problem import ObjectSpec


class LayoutError(LogicError):
    """The objects asked for do not fit: the sampler's draw is tried again from another key."""


@dataclass(frozen=True)
class ProblemSetting:
    """What problems are laid out on and with (see the module docstring)."""

    # The table: its size, where it stands, where objects may be drawn.
    tabletop: Tabletop = DEFAULT_TABLETOP
    # Object type → the sizes its objects take where a sampler names none, in turn (the
    # i-th object of the type drawn gets the i-th size, cycling); a type not listed takes its
    # model's size.
    sizes: Mapping[str, tuple[Vec3, ...]] = field(default_factory=dict)

    def __post_init__(self) -> None:
        sizes: dict[str, tuple[Vec3, ...]] = {}
        for type_, given in self.sizes.items():
            listed = tuple((float(s[0]), float(s[1]), float(s[2])) for s in given)
            if not listed or any(v <= 0 for s in listed for v in s):
                raise LogicError(f"sizes of {type_!r} must be positive boxes, got {given!r}")
            sizes[type_] = listed
        object.__setattr__(self, "sizes", MappingProxyType(sizes))

    def __hash__(self) -> int:
        return hash((self.tabletop, tuple(sorted(self.sizes.items()))))

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, ProblemSetting):
            return NotImplemented
        return self.tabletop == other.tabletop and dict(self.sizes) == dict(other.sizes)

    @property
    def default(self) -> bool:
        """True for the simulator's own setting."""
        return self.tabletop == DEFAULT_TABLETOP and not self.sizes

    def describe(self) -> str:
        """``a 0.90 × 1.20 m table; block 0.05 × 0.05 × 0.05 m``, or the simulator's setting
        in words."""
        if self.default:
            return f"the simulator's setting ({self.tabletop.describe()}, the types' model sizes)"
        parts = [self.tabletop.describe()]
        for type_, sizes in sorted(self.sizes.items()):
            boxes = ", ".join(" × ".join(f"{v:g}" for v in s) for s in sizes)
            parts.append(f"{type_} {boxes} m")
        return "; ".join(parts)


DEFAULT_SETTING = ProblemSetting()
"""The simulator's setting: its table, the types' model sizes."""


class Layout:
    """Objects placed so far, and free-space sampling for the next ones, in a ``setting``."""

    GAP = 0.035  # m kept free around every footprint, room for the gripper's fingers

    def __init__(self, rng: np.random.Generator, setting: ProblemSetting = DEFAULT_SETTING) -> None:
        self.rng = rng
        self.setting = setting
        self.objects: list[ObjectSpec] = []
        self._footprints: list[tuple[float, float, float, float]] = []  # x, y, half-x, half-y
        self._drawn: dict[str, int] = {}  # objects of each type sized so far

    @property
    def tabletop(self) -> Tabletop:
        """The table the objects stand on."""
        return self.setting.tabletop

    def size_of(self, type_: str) -> Vec3:
        """The size of the next object of ``type_`` whose sampler names none: the setting's
        sizes of the type in turn, else the type's model size."""
        sizes = self.setting.sizes.get(type_)
        if not sizes:
            return model(type_).size
        index = self._drawn.get(type_, 0)
        self._drawn[type_] = index + 1
        return sizes[index % len(sizes)]

    def add_table(self) -> ObjectSpec:
        """The setting's table, where it stands."""
        table = self.tabletop
        return self.add_fixture("table", "table", (table.center[0], table.center[1]), table.size)

    def add_fixture(
        self, name: str, type_: str, xy: tuple[float, float], size: Vec3 | None = None
    ) -> ObjectSpec:
        """A fixture of ``type_`` standing on the table at ``xy`` (:meth:`size_of` by default);
        a fixture whose name ends with a colour of the palette takes that colour."""
        size = size or self.size_of(type_)
        z = self.tabletop.center[2] if type_ == "table" else size[2] / 2.0
        spec = ObjectSpec(name, type_, size, _fixture_color(type_, name), (xy[0], xy[1], z))
        self.objects.append(spec)
        if type_ != "table":
            self._footprints.append((xy[0], xy[1], size[0] / 2, size[1] / 2))
        return spec

    def _free(self, x: float, y: float, hx: float, hy: float) -> bool:
        if hypot(x, y) + max(hx, hy) > self.tabletop.workspace_radius:
            return False
        return all(
            abs(x - fx) >= hx + fhx + self.GAP or abs(y - fy) >= hy + fhy + self.GAP
            for fx, fy, fhx, fhy in self._footprints
        )

    def free_xy(self, size: Vec3) -> tuple[float, float]:
        """A uniformly drawn free spot on the table for a footprint of ``size``."""
        hx, hy = size[0] / 2, size[1] / 2
        (x0, x1), (y0, y1) = self.tabletop.workspace_x, self.tabletop.workspace_y
        if x0 + hx > x1 - hx or y0 + hy > y1 - hy:
            raise LayoutError(
                f"a {size[0]:.2f}×{size[1]:.2f} m object does not fit the reachable part of "
                f"{self.tabletop.describe()}"
            )
        for _ in range(5000):
            x = float(self.rng.uniform(x0 + hx, x1 - hx))
            y = float(self.rng.uniform(y0 + hy, y1 - hy))
            if self._free(x, y, hx, hy):
                return x, y
        raise LayoutError(f"no free spot on the table for a {size[0]:.2f}×{size[1]:.2f} m object")

    def add_on_table(
        self,
        name: str,
        type_: str,
        *,
        size: Vec3 | None = None,
        color: Color | None = None,
        properties: Mapping[str, float] | None = None,
    ) -> ObjectSpec:
        """An object of ``type_`` on a free spot of the table (:meth:`size_of` and its model's
        colour by default), with its initial ``properties``."""
        m = model(type_)
        size = size or self.size_of(type_)
        x, y = self.free_xy(size)
        return self._add(name, type_, size, color or m.color, (x, y, size[2] / 2), properties)

    def add_on(
        self,
        name: str,
        type_: str,
        below: ObjectSpec,
        *,
        size: Vec3 | None = None,
        color: Color | None = None,
        properties: Mapping[str, float] | None = None,
        offset: tuple[float, float] = (0.0, 0.0),
    ) -> ObjectSpec:
        """Put an object on top of (or, for a tray, inside) ``below``, ``offset`` from its
        centre (:meth:`size_of` by default)."""
        m = model(type_)
        size = size or self.size_of(type_)
        base = below.position[2] - below.size[2] / 2
        top = base + (support_height(below.type, below.size) if below.fixture else below.size[2])
        position = (below.position[0] + offset[0], below.position[1] + offset[1], top + size[2] / 2)
        return self._add(name, type_, size, color or m.color, position, properties, footprint=False)

    def _add(
        self,
        name: str,
        type_: str,
        size: Vec3,
        color: Color,
        position: Vec3,
        properties: Mapping[str, float] | None,
        *,
        footprint: bool = True,
    ) -> ObjectSpec:
        spec = ObjectSpec(name, type_, size, color, position, 0.0, properties or {})
        self.objects.append(spec)
        if footprint:
            self._footprints.append((position[0], position[1], size[0] / 2, size[1] / 2))
        return spec


def _fixture_color(type_: str, name: str) -> Color:
    for color in COLOR_NAMES:
        if name.endswith(color):
            r, g, b, _ = PALETTE[color]
            return (r, g, b, 0.6)
    return model(type_).color


def grid_offsets(n: int, size: Vec3, spacing: float = 0.08) -> list[tuple[float, float]]:
    """Up to nine spots in a tray or on a plate: a 3×3 grid with ``spacing``, centre first."""
    cells = [(i, j) for i in (-1, 0, 1) for j in (-1, 0, 1)]
    cells.sort(key=lambda c: (abs(c[0]) + abs(c[1]), c))
    if n > len(cells) or spacing * 1.5 > size[0] / 2 + 0.01:
        raise LayoutError(f"{n} objects do not fit a {size[0]:.2f} m tray")
    return [(i * spacing, j * spacing) for i, j in cells[:n]]
