"""Geometric classifiers: support, containment and spatial relations from poses and boxes.

Footprints and vertical extents are those of each box's world axis-aligned bounding box, so a
rotated object is measured as it stands. Lengths are metres. See
:mod:`dominfer.logic.classifiers` for the classifier contract.
"""

from __future__ import annotations

from math import cos, radians

import numpy as np

from dominfer.logic.classifiers import BoolArray
from dominfer.logic.registry import DOMINFER
from dominfer.logic.scene import IndexArray, SceneArrays

# --- shared geometry (also offered to plugins' classifiers, see dominfer.plugins) --------------


def rests_on(
    scene: SceneArrays, upper: IndexArray, lower: IndexArray, z_tol: float, xy_margin: float
) -> BoolArray:
    """(T, G): ``upper[g]``'s bottom is within ``z_tol`` of ``lower[g]``'s top, its centre over
    ``lower[g]``'s footprint grown by ``xy_margin``."""
    gap = scene.bottoms[:, upper] - scene.tops[:, lower]
    offset = np.abs(scene.positions[:, upper, :2] - scene.positions[:, lower, :2])
    over = (offset <= scene.half_extents[:, lower, :2] + xy_margin).all(axis=-1)
    result: BoolArray = (np.abs(gap) <= z_tol) & over
    return result


def rests_on_any(
    scene: SceneArrays, objects: IndexArray, fixture_type: str, z_tol: float, xy_margin: float
) -> BoolArray:
    """(T, G): ``objects[g]`` rests on some object of type ``fixture_type``."""
    out = np.zeros((scene.num_steps, len(objects)), dtype=np.bool_)
    for f in scene.indices_of_type(fixture_type):
        out |= rests_on(scene, objects, np.full_like(objects, f), z_tol, xy_margin)
    return out


def inside(
    scene: SceneArrays, inner: IndexArray, outer: IndexArray, z_tol: float, xy_margin: float
) -> BoolArray:
    """(T, G): ``inner[g]``'s centre lies in the box of ``outer[g]`` (footprint grown by
    ``xy_margin``, top raised by ``z_tol``)."""
    centre = scene.positions[:, inner]
    offset = np.abs(centre[..., :2] - scene.positions[:, outer, :2])
    over = (offset <= scene.half_extents[:, outer, :2] + xy_margin).all(axis=-1)
    z = centre[..., 2]
    between = (z >= scene.bottoms[:, outer]) & (z <= scene.tops[:, outer] + z_tol)
    result: BoolArray = over & between
    return result


def inside_any(
    scene: SceneArrays, objects: IndexArray, fixture_type: str, z_tol: float, xy_margin: float
) -> BoolArray:
    """(T, G): ``objects[g]``'s centre lies in the box of some object of type ``fixture_type``
    (footprint grown by ``xy_margin``, top raised by ``z_tol``)."""
    out = np.zeros((scene.num_steps, len(objects)), dtype=np.bool_)
    centre = scene.positions[:, objects]
    for f in scene.indices_of_type(fixture_type):
        offset = np.abs(centre[..., :2] - scene.positions[:, f, np.newaxis, :2])
        over = (offset <= scene.half_extents[:, f, np.newaxis, :2] + xy_margin).all(axis=-1)
        z = centre[..., 2]
        between = (z >= scene.bottoms[:, f, np.newaxis]) & (
            z <= scene.tops[:, f, np.newaxis] + z_tol
        )
        out |= over & between
    return out


# --- task predicates ---------------------------------------------------------------------------


@DOMINFER.predicate(
    "on",
    rests_on=True,
    parameters=(("a", "movable"), ("b", "support")),
    z_tol=0.015,  # m, |a's bottom − b's top|
    xy_margin=0.005,  # m, b's footprint grows by this on every side
)
def on(scene: SceneArrays, args: IndexArray, *, z_tol: float, xy_margin: float) -> BoolArray:
    """a rests on top of b: a's bottom at b's top height, a's centre over b's footprint."""
    return rests_on(scene, args[:, 0], args[:, 1], z_tol, xy_margin)


@DOMINFER.predicate(
    "on_table",
    rests_on=True,
    parameters=(("a", "movable"),),
    z_tol=0.015,  # m, |a's bottom − the table top|
    xy_margin=0.0,  # m, the table footprint grows by this on every side
)
def on_table(scene: SceneArrays, args: IndexArray, *, z_tol: float, xy_margin: float) -> BoolArray:
    """a rests on a table: a's bottom at the table top height, a's centre over the table."""
    return rests_on_any(scene, args[:, 0], "table", z_tol, xy_margin)


@DOMINFER.predicate(
    "clear",
    parameters=(("a", "support"),),
    z_tol=0.015,  # m, as for on
    xy_margin=0.005,  # m, as for on
)
def clear(scene: SceneArrays, args: IndexArray, *, z_tol: float, xy_margin: float) -> BoolArray:
    """No other movable object rests on a (on, with these tolerances)."""
    objects = args[:, 0]
    movables = scene.indices_of_type("movable")
    n_obj, n_mov = len(objects), len(movables)
    upper = np.tile(movables, n_obj)
    lower = np.repeat(objects, n_mov)
    resting = rests_on(scene, upper, lower, z_tol, xy_margin)
    resting = resting.reshape(scene.num_steps, n_obj, n_mov)
    resting &= movables[np.newaxis, np.newaxis, :] != objects[np.newaxis, :, np.newaxis]
    return np.logical_not(resting.any(axis=-1))


@DOMINFER.predicate(
    "in_region",
    rests_on=True,
    parameters=(("a", "movable"), ("r", "region")),
    z_tol=0.015,  # m, |a's bottom − r's top surface|
    xy_margin=0.0,  # m, r's footprint grows by this on every side
)
def in_region(scene: SceneArrays, args: IndexArray, *, z_tol: float, xy_margin: float) -> BoolArray:
    """a rests in region r: a's centre over r's footprint, a's bottom at r's surface height."""
    return rests_on(scene, args[:, 0], args[:, 1], z_tol, xy_margin)


@DOMINFER.predicate(
    "in_sink",
    rests_on=True,
    parameters=(("a", "movable"),),
    z_tol=0.015,  # m, a's centre may be this far above the sink's rim
    xy_margin=0.0,  # m, the sink's footprint grows by this on every side
)
def in_sink(scene: SceneArrays, args: IndexArray, *, z_tol: float, xy_margin: float) -> BoolArray:
    """a's centre is inside the box of a sink."""
    return inside_any(scene, args[:, 0], "sink", z_tol, xy_margin)


@DOMINFER.predicate(
    "on_stove",
    rests_on=True,
    parameters=(("a", "movable"),),
    z_tol=0.015,  # m, |a's bottom − the stove's top|
    xy_margin=0.0,  # m, the stove's footprint grows by this on every side
)
def on_stove(scene: SceneArrays, args: IndexArray, *, z_tol: float, xy_margin: float) -> BoolArray:
    """a rests on the top surface of a stove."""
    return rests_on_any(scene, args[:, 0], "stove", z_tol, xy_margin)


@DOMINFER.predicate(
    "in_bin",
    rests_on=True,
    parameters=(("a", "movable"),),
    z_tol=0.015,  # m, a's centre may be this far above the bin's rim
    xy_margin=0.0,  # m, the bin's footprint grows by this on every side
)
def in_bin(scene: SceneArrays, args: IndexArray, *, z_tol: float, xy_margin: float) -> BoolArray:
    """a's centre is inside the box of a bin."""
    return inside_any(scene, args[:, 0], "bin", z_tol, xy_margin)


@DOMINFER.predicate(
    "on_peg",
    parameters=(("a", "movable"), ("p", "peg")),
    radius_tol=0.01,  # m, horizontal distance from a's centre to the peg's vertical axis
    z_tol=0.015,  # m, a's bottom may sink this far below the top of p's base
    height=0.15,  # m, the length of p's stick above its base
)
def on_peg(
    scene: SceneArrays, args: IndexArray, *, radius_tol: float, z_tol: float, height: float
) -> BoolArray:
    """a is threaded on peg p: a's centre on p's axis, a's bottom along p's stick."""
    a, p = args[:, 0], args[:, 1]
    offset = scene.positions[:, a, :2] - scene.positions[:, p, :2]
    centred = np.linalg.norm(offset, axis=-1) <= radius_tol
    rise = scene.bottoms[:, a] - scene.tops[:, p]  # height of a's bottom over the base
    result: BoolArray = centred & (rise >= -z_tol) & (rise < height)
    return result


# --- distractors: part of P so that choosing matters, needed by no task -------------------------


@DOMINFER.predicate(
    "near",
    parameters=(("a", "movable"), ("b", "movable")),
    max_distance=0.1,  # m, between the centres
)
def near(scene: SceneArrays, args: IndexArray, *, max_distance: float) -> BoolArray:
    """The centres of a and b are closer than a distance."""
    offset = scene.positions[:, args[:, 0]] - scene.positions[:, args[:, 1]]
    result: BoolArray = np.linalg.norm(offset, axis=-1) < max_distance
    return result


@DOMINFER.predicate(
    "left_of",
    parameters=(("a", "movable"), ("b", "movable")),
    margin=0.02,  # m, along world y
)
def left_of(scene: SceneArrays, args: IndexArray, *, margin: float) -> BoolArray:
    """a is left of b as the robot sees it: a's y exceeds b's by a margin."""
    y = scene.positions[..., 1]
    result: BoolArray = y[:, args[:, 0]] > y[:, args[:, 1]] + margin
    return result


@DOMINFER.predicate(
    "in_front_of",
    parameters=(("a", "movable"), ("b", "movable")),
    margin=0.02,  # m, along world x
)
def in_front_of(scene: SceneArrays, args: IndexArray, *, margin: float) -> BoolArray:
    """a is in front of b as the robot sees it: a's x is below b's by a margin."""
    x = scene.positions[..., 0]
    result: BoolArray = x[:, args[:, 0]] < x[:, args[:, 1]] - margin
    return result


@DOMINFER.predicate(
    "above",
    parameters=(("a", "movable"), ("b", "movable")),
    z_tol=0.005,  # m, a's bottom may sink this far below b's top
)
def above(scene: SceneArrays, args: IndexArray, *, z_tol: float) -> BoolArray:
    """a is above b, touching or not: a's bottom over b's top and their footprints overlap."""
    a, b = args[:, 0], args[:, 1]
    offset = np.abs(scene.positions[:, a, :2] - scene.positions[:, b, :2])
    reach = scene.half_extents[:, a, :2] + scene.half_extents[:, b, :2]
    overlap = (offset < reach).all(axis=-1)
    result: BoolArray = overlap & (scene.bottoms[:, a] >= scene.tops[:, b] - z_tol)
    return result


@DOMINFER.predicate(
    "upright",
    parameters=(("a", "movable"),),
    max_angle_deg=10.0,  # degrees between a's local z axis and world z
)
def upright(scene: SceneArrays, args: IndexArray, *, max_angle_deg: float) -> BoolArray:
    """a's local z axis points up, within an angle."""
    result: BoolArray = scene.rotations[:, args[:, 0], 2, 2] >= cos(radians(max_angle_deg))
    return result


@DOMINFER.predicate(
    "touching",
    parameters=(("a", "movable"), ("b", "movable")),
    max_gap=0.005,  # m, between the world bounding boxes (overlap counts as touching)
)
def touching(scene: SceneArrays, args: IndexArray, *, max_gap: float) -> BoolArray:
    """The world bounding boxes of a and b are closer than a gap."""
    a, b = args[:, 0], args[:, 1]
    offset = np.abs(scene.positions[:, a] - scene.positions[:, b])
    gap = (offset - scene.half_extents[:, a] - scene.half_extents[:, b]).max(axis=-1)
    result: BoolArray = gap < max_gap
    return result
