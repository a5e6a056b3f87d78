"""Where a held object can go: free spots on the table, in regions and trays, on other objects.

Geometry is read off the world's boxes (the same boxes the classifiers see), so a placement made
here is one the classifiers recognise: on the table, in the region, in the sink, on the cube.
"""

from __future__ import annotations

from math import hypot

import numpy as np

from dominfer.errors import LogicError
from dominfer.logic.object_models import (
    DEFAULT_TABLETOP,
    WORKSPACE_RADIUS,
    Shape,
    Tabletop,
    model,
    support_height,
)
from dominfer.sim.world import World

GAP = 0.03  # m kept free between footprints: room for the fingers
TRAY_SPACING = 0.08  # m between the spots of a tray's or the stove's grid
CLEARANCE = 0.001  # m between a placed object's bottom and its support, so it is set down, not in

Spot = tuple[float, float, float]  # x, y of the box centre, z of the box bottom


def _footprint(world: World, name: str) -> tuple[float, float, float, float]:
    pos, _ = world.pose(name)
    size = world.obj(name).spec.size
    return float(pos[0]), float(pos[1]), size[0] / 2, size[1] / 2


def _clear_of(
    world: World, x: float, y: float, hx: float, hy: float, skip: set[str], gap: float
) -> bool:
    for o in world.objects.values():
        if o.name in skip or o.spec.type in ("table", "region") or o.name == world.held:
            continue
        ox, oy, ohx, ohy = _footprint(world, o.name)
        if abs(x - ox) < hx + ohx + gap and abs(y - oy) < hy + ohy + gap:
            return False
    return True


def tabletop(world: World) -> Tabletop:
    """The world's table as a :class:`~dominfer.logic.object_models.Tabletop`: where on it
    objects may be put down (the simulator's own table gives exactly the arm's reach)."""
    tables = world.of_type("table")
    if not tables:
        return DEFAULT_TABLETOP
    spec = tables[0].spec
    try:
        return Tabletop(spec.size, spec.position)
    except LogicError:  # a table out of the arm's reach: put down within reach, as ever
        return DEFAULT_TABLETOP


def table_spot(world: World, held: str, rng: np.random.Generator) -> Spot | None:
    """A free spot on the table for ``held``, outside every fixture, within reach."""
    size = world.obj(held).spec.size
    hx, hy = size[0] / 2, size[1] / 2
    regions = [_footprint(world, r.name) for r in world.of_type("region")]
    table = tabletop(world)
    (x0, x1), (y0, y1) = table.workspace_x, table.workspace_y
    for _ in range(400):
        x = float(rng.uniform(x0 + hx, x1 - hx))
        y = float(rng.uniform(y0 + hy, y1 - hy))
        if hypot(x, y) + max(hx, hy) > table.workspace_radius:
            continue
        in_region = any(
            abs(x - rx) < hx + rhx + GAP and abs(y - ry) < hy + rhy + GAP
            for rx, ry, rhx, rhy in regions
        )
        if not in_region and _clear_of(world, x, y, hx, hy, {held}, GAP):
            return x, y, 0.0
    return None


def area_spot(world: World, held: str, area: str, rng: np.random.Generator) -> Spot | None:
    """A free spot whose centre lies inside fixture ``area`` (a region, tray or stove top)."""
    size = world.obj(held).spec.size
    hx, hy = size[0] / 2, size[1] / 2
    ax, ay, ahx, ahy = _footprint(world, area)
    spec = world.obj(area).spec
    z = world.bottom(area) + support_height(spec.type, spec.size)
    # Keep the object's whole footprint inside, walls included, where the area allows it.
    tray = model(spec.type).shape is Shape.TRAY  # the sink, the bin, a plugin's bowl
    wall = 0.012 if tray else 0.0
    mx, my = max(ahx - hx - wall, 0.0), max(ahy - hy - wall, 0.0)
    if tray or spec.type == "stove":  # a 3×3 grid that leaves the fingers room
        mx, my = min(mx, TRAY_SPACING), min(my, TRAY_SPACING)
    # Corners first, then edges, then the centre: the order that packs the most objects.
    candidates = [(ax + i * mx, ay + j * my) for i in (-1, 0, 1) for j in (-1, 0, 1)]
    candidates.sort(key=lambda c: (-hypot(c[0] - ax, c[1] - ay), c))
    candidates += [
        (float(ax + rng.uniform(-mx, mx)), float(ay + rng.uniform(-my, my))) for _ in range(200)
    ]
    for x, y in candidates:
        if hypot(x, y) + max(hx, hy) > WORKSPACE_RADIUS + 0.05:
            continue
        if _clear_of(world, x, y, hx, hy, {held, area}, GAP):
            return x, y, z
    return None


def top_spot(world: World, support: str) -> Spot:
    """Centred on top of ``support`` (a movable or a peg's base)."""
    pos, _ = world.pose(support)
    return float(pos[0]), float(pos[1]), world.top(support)


def resting_on(world: World, support: str, z_tol: float = 0.015) -> list[str]:
    """Movables whose box rests on top of ``support`` (bottom at its top, centre over it)."""
    sx, sy, shx, shy = _footprint(world, support)
    top = world.top(support)
    out = []
    for o in world.movables():
        if o.name in (support, world.held):
            continue
        pos, _ = world.pose(o.name)
        if (
            abs(world.bottom(o.name) - top) <= z_tol
            and abs(pos[0] - sx) <= shx + 0.005
            and abs(pos[1] - sy) <= shy + 0.005
        ):
            out.append(o.name)
    return out


def supports_of(world: World, name: str, z_tol: float = 0.015) -> list[str]:
    """Everything ``name`` rests on or in: movables, fixtures and the table."""
    pos, _ = world.pose(name)
    bottom = world.bottom(name)
    out = []
    for o in world.objects.values():
        if o.name == name:
            continue
        ox, oy, ohx, ohy = _footprint(world, o.name)
        if abs(pos[0] - ox) > ohx or abs(pos[1] - oy) > ohy:
            continue
        surface = world.bottom(o.name) + (
            support_height(o.spec.type, o.spec.size) if o.fixture else o.spec.size[2]
        )
        if abs(bottom - surface) <= z_tol:
            out.append(o.name)
    return out
