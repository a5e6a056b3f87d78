"""Where a task problem's objects stand: fixtures placed, movables drawn on the free table.

A problem sampler (:meth:`dominfer.logic.registry.Plugin.task`) gets a :class:`Layout` with the
table already on it and adds the task's fixtures and its movable objects: on a free spot of the
table (uniformly drawn within the arm's comfortable reach, no two footprints overlapping, room for
the gripper's fingers around each), on top of another object, or inside a tray. Every draw comes
from the layout's seeded generator, so the same seed gives the same problem. When the table has no
room left, the layout raises :class:`LayoutError` and the problem is drawn again from the next
key of the same seed.
"""

from __future__ import annotations

from collections.abc import Mapping
from math import hypot

import numpy as np

from dominfer.errors import LogicError
from dominfer.logic.geometry import Vec3
from dominfer.logic.object_models import (
    COLOR_NAMES,
    PALETTE,
    TABLE_CENTER,
    WORKSPACE_RADIUS,
    WORKSPACE_X,
    WORKSPACE_Y,
    Color,
    model,
    support_height,
)
from dominfer.logic.task_problem import ObjectSpec


class LayoutError(LogicError):
    """The objects asked for do not fit: the sampler's draw is tried again from another key."""


class Layout:
    """Objects placed so far, and free-space sampling for the next ones."""

    GAP = 0.035  # m kept free around every footprint, room for the gripper's fingers

    def __init__(self, rng: np.random.Generator) -> None:
        self.rng = rng
        self.objects: list[ObjectSpec] = []
        self._footprints: list[tuple[float, float, float, float]] = []  # x, y, half-x, half-y

    def add_fixture(
        self, name: str, type_: str, xy: tuple[float, float], size: Vec3 | None = None
    ) -> ObjectSpec:
        """A fixture of ``type_`` standing on the table at ``xy`` (its model's size by default);
        a fixture whose name ends with a colour of the palette takes that colour."""
        size = size or model(type_).size
        z = TABLE_CENTER[2] if type_ == "table" else size[2] / 2.0
        spec = ObjectSpec(name, type_, size, _fixture_color(type_, name), (xy[0], xy[1], z))
        self.objects.append(spec)
        if type_ != "table":
            self._footprints.append((xy[0], xy[1], size[0] / 2, size[1] / 2))
        return spec

    def _free(self, x: float, y: float, hx: float, hy: float) -> bool:
        if hypot(x, y) + max(hx, hy) > WORKSPACE_RADIUS:
            return False
        return all(
            abs(x - fx) >= hx + fhx + self.GAP or abs(y - fy) >= hy + fhy + self.GAP
            for fx, fy, fhx, fhy in self._footprints
        )

    def free_xy(self, size: Vec3) -> tuple[float, float]:
        """A uniformly drawn free spot on the table for a footprint of ``size``."""
        hx, hy = size[0] / 2, size[1] / 2
        for _ in range(5000):
            x = float(self.rng.uniform(WORKSPACE_X[0] + hx, WORKSPACE_X[1] - hx))
            y = float(self.rng.uniform(WORKSPACE_Y[0] + hy, WORKSPACE_Y[1] - hy))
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
        """An object of ``type_`` on a free spot of the table (its model's size and colour by
        default), with its initial ``properties``."""
        m = model(type_)
        size = size or m.size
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
        centre."""
        m = model(type_)
        size = size or m.size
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
