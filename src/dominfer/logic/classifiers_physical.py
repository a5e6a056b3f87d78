"""Physical classifiers: the gripper's grasp, object properties and object sizes.

Lengths are metres, temperatures °C, dirt / ink / label fractions 0..1. A property that is NaN for
an object (it has none) makes its predicate False, as NaN compares False. See
:mod:`dominfer.logic.classifiers` for the classifier contract.
"""

from __future__ import annotations

import numpy as np

from dominfer.logic.classifiers import BoolArray
from dominfer.logic.geometry import FloatArray
from dominfer.logic.registry import DOMINFER
from dominfer.logic.scene import IndexArray, SceneArrays

# --- shared helpers ---------------------------------------------------------------------------


def _min_horizontal_extent(scene: SceneArrays, objects: IndexArray) -> FloatArray:
    """(T, G): the smaller full extent of the two box axes that are not the most vertical one."""
    vertical = np.abs(scene.rotations[:, objects, 2, :])  # world-z part of each box axis
    sizes = np.broadcast_to(scene.sizes[objects], vertical.shape).copy()
    np.put_along_axis(sizes, vertical.argmax(axis=-1)[..., np.newaxis], np.inf, axis=-1)
    smallest: FloatArray = sizes.min(axis=-1)
    return smallest


def _holding(
    scene: SceneArrays, objects: IndexArray, grasp_tol: float, width_margin: float
) -> BoolArray:
    """(T, G): the gripper is closed on ``objects[g]``."""
    offset = scene.positions[:, objects] - scene.gripper_position[:, np.newaxis]
    near = np.linalg.norm(offset, axis=-1) <= grasp_tol
    width = scene.gripper_width[:, np.newaxis]
    closed = width <= _min_horizontal_extent(scene, objects) + width_margin
    result: BoolArray = near & closed
    return result


def _constant(scene: SceneArrays, values: BoolArray) -> BoolArray:
    """(G,) → (T, G) for a relation that does not change over time."""
    return np.broadcast_to(values, (scene.num_steps, len(values))).copy()


# --- the gripper -------------------------------------------------------------------------------


@DOMINFER.predicate(
    "holding",
    parameters=(("a", "movable"),),
    grasp_tol=0.03,  # m, distance from a's centre to the gripper's tool centre point
    width_margin=0.005,  # m, finger gap may exceed a's smallest horizontal extent by this
)
def holding(
    scene: SceneArrays, args: IndexArray, *, grasp_tol: float, width_margin: float
) -> BoolArray:
    """The gripper is closed on a: a's centre at the gripper and the fingers no wider than a."""
    return _holding(scene, args[:, 0], grasp_tol, width_margin)


@DOMINFER.predicate(
    "hand_empty",
    parameters=(),
    grasp_tol=0.03,  # m, as for holding
    width_margin=0.005,  # m, as for holding
)
def hand_empty(
    scene: SceneArrays, args: IndexArray, *, grasp_tol: float, width_margin: float
) -> BoolArray:
    """The gripper holds no movable object (holding, with these tolerances)."""
    held = _holding(scene, scene.indices_of_type("movable"), grasp_tol, width_margin)
    empty = ~held.any(axis=-1, keepdims=True)
    return np.broadcast_to(empty, (scene.num_steps, len(args))).copy()


# --- properties and sizes ------------------------------------------------------------------------


def _property(scene: SceneArrays, name: str, args: IndexArray) -> FloatArray:
    """(T, G) values of property ``name`` of ``args[:, 0]``; NaN where an object has none."""
    return scene.property(name)[:, args[:, 0]]


@DOMINFER.predicate(
    "cleaned",
    parameters=(("a", "movable"),),
    max_dirt=0.1,  # dirt fraction (0..1); clean when strictly below
)
def cleaned(scene: SceneArrays, args: IndexArray, *, max_dirt: float) -> BoolArray:
    """a's dirt is below a threshold."""
    result: BoolArray = _property(scene, "dirt", args) < max_dirt  # NaN compares False
    return result


@DOMINFER.predicate(
    "cooked",
    parameters=(("a", "movable"),),
    min_temperature=70.0,  # °C; cooked at or above
)
def cooked(scene: SceneArrays, args: IndexArray, *, min_temperature: float) -> BoolArray:
    """a's temperature has reached the cooking temperature."""
    result: BoolArray = _property(scene, "temperature", args) >= min_temperature
    return result


@DOMINFER.predicate(
    "labeled",
    parameters=(("a", "movable"),),
    min_label=0.5,  # label fraction (0..1); labeled at or above
)
def labeled(scene: SceneArrays, args: IndexArray, *, min_label: float) -> BoolArray:
    """a carries a label (label fraction at or above a threshold)."""
    result: BoolArray = _property(scene, "label", args) >= min_label
    return result


@DOMINFER.predicate(
    "drawn",
    parameters=(("p", "paper"),),
    min_ink=0.5,  # ink fraction (0..1); drawn at or above
)
def drawn(scene: SceneArrays, args: IndexArray, *, min_ink: float) -> BoolArray:
    """Paper p has been drawn on (ink fraction at or above a threshold)."""
    result: BoolArray = _property(scene, "ink", args) >= min_ink
    return result


@DOMINFER.predicate(
    "smaller",
    parameters=(("a", "movable"), ("b", "support")),
    margin=0.005,  # m, a's largest horizontal extent must be this much below b's
)
def smaller(scene: SceneArrays, args: IndexArray, *, margin: float) -> BoolArray:
    """a is smaller than b: a's largest horizontal box extent is below b's by a margin."""
    extent = scene.sizes[:, :2].max(axis=1)
    return _constant(scene, extent[args[:, 0]] < extent[args[:, 1]] - margin)
