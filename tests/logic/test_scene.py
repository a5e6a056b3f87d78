"""SceneArrays: validation, the one-step constructor, concatenation and derived geometry."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import pytest

from dominfer.errors import LogicError, UnknownNameError
from dominfer.logic.registry import registry
from dominfer.logic.scene import ObjectState, SceneArrays, rotation_matrices

# The factories of conftest.py.
BoxFactory = Callable[..., ObjectState]
SceneFactory = Callable[..., SceneArrays]
Quat = Callable[[str, float], tuple[float, float, float, float]]


def _arrays(t: int = 2, n: int = 3) -> dict[str, Any]:
    """Valid keyword arguments of a (t, n) scene."""
    return {
        "names": tuple(f"o{i}" for i in range(n)),
        "types": ("block",) * n,
        "sizes": np.full((n, 3), 0.04),
        "positions": np.zeros((t, n, 3)),
        "quaternions": np.tile([0.0, 0.0, 0.0, 1.0], (t, n, 1)),
        "gripper_position": np.zeros((t, 3)),
        "gripper_quaternion": np.tile([1.0, 0.0, 0.0, 0.0], (t, 1)),
        "gripper_width": np.full(t, 0.08),
        "properties": {"dirt": np.full((t, n), np.nan)},
    }


def test_valid_arrays_are_kept_as_read_only_float_copies() -> None:
    kwargs = _arrays()
    scene = SceneArrays(**kwargs)
    assert (scene.num_steps, scene.num_objects) == (2, 3)
    assert scene.positions.dtype == np.float64
    kwargs["positions"][0, 0, 0] = 5.0  # the caller's array is not shared
    assert scene.positions[0, 0, 0] == 0.0
    with pytest.raises(ValueError):
        scene.positions[0, 0, 0] = 1.0
    assert np.isnan(scene.properties["dirt"]).all()


@pytest.mark.parametrize(
    ("field", "value", "message"),
    [
        ("sizes", np.full((3, 2), 0.04), "sizes has shape (3, 2)"),
        ("sizes", np.full((2, 3), 0.04), "sizes has shape (2, 3)"),
        ("positions", np.zeros((2, 4, 3)), "positions has shape"),
        ("positions", np.zeros((2, 3)), "positions has shape"),
        ("positions", np.zeros((0, 3, 3)), "at least one time step"),
        ("quaternions", np.zeros((2, 3, 3)), "quaternions has shape"),
        ("quaternions", np.tile([0.0, 0.0, 0.0, 1.0], (1, 3, 1)), "quaternions has shape"),
        ("quaternions", np.zeros((2, 3, 4)), "zero quaternion"),
        ("gripper_position", np.zeros((3, 3)), "gripper_position has shape"),
        ("gripper_quaternion", np.zeros((2, 3)), "gripper_quaternion has shape"),
        ("gripper_width", np.zeros((2, 1)), "gripper_width has shape"),
        ("gripper_width", np.full(2, -0.01), "must not be negative"),
        ("sizes", np.full((3, 3), -0.04), "must not be negative"),
        ("properties", {"dirt": np.zeros((2, 2))}, "property 'dirt' has shape"),
        ("properties", {"dirt": np.full((2, 3), np.inf)}, "infinite"),
        ("types", ("block", "block"), "3 names but 2 types"),
        ("names", ("a", "a", "b"), "declared twice"),
        ("names", ("a", "B", "c"), "not a valid name"),
        ("sizes", [["x", 1, 2]] * 3, "not an array of numbers"),
    ],
)
def test_bad_arrays_raise_logic_error(field: str, value: Any, message: str) -> None:
    kwargs = _arrays()
    kwargs[field] = value
    with pytest.raises(LogicError, match=message.replace("(", r"\(").replace(")", r"\)")):
        SceneArrays(**kwargs)


@pytest.mark.parametrize("field", ["positions", "quaternions", "sizes", "gripper_position"])
def test_nan_is_refused_outside_properties(field: str) -> None:
    kwargs = _arrays()
    bad = np.array(kwargs[field], dtype=float)
    bad.flat[1] = np.nan
    kwargs[field] = bad
    with pytest.raises(LogicError, match="NaN"):
        SceneArrays(**kwargs)


def test_unknown_type_and_property_name_the_known_ones() -> None:
    kwargs = _arrays()
    kwargs["types"] = ("block", "teapot", "block")
    with pytest.raises(UnknownNameError, match="teapot") as exc:
        SceneArrays(**kwargs)
    assert "sink" in exc.value.known
    kwargs = _arrays()
    kwargs["properties"] = {"temprature": np.zeros((2, 3))}
    with pytest.raises(UnknownNameError, match="temprature") as exc:
        SceneArrays(**kwargs)
    assert exc.value.known == ("dirt", "ink", "label", "temperature")


def test_quaternions_are_normalised() -> None:
    kwargs = _arrays()
    kwargs["quaternions"] = np.tile([0.0, 0.0, 0.0, 2.0], (2, 3, 1))
    scene = SceneArrays(**kwargs)
    np.testing.assert_allclose(scene.quaternions[..., 3], 1.0)


def test_from_objects_builds_one_step_in_the_given_order(box: BoxFactory) -> None:
    scene = SceneArrays.from_objects(
        {
            "c": box("block", 0.1, 0.2, 0.3, dirt=0.5),
            "a": box("food", 0.4, 0.5, size=(0.02, 0.03, 0.06), temperature=20.0),
            "s": {"type": "sink", "size": (0.3, 0.3, 0.1), "position": (0.0, 0.0, 0.0)},
        },
        gripper_width=0.05,
    )
    assert scene.names == ("c", "a", "s")
    assert scene.types == ("block", "food", "sink")
    assert scene.positions.shape == (1, 3, 3)
    np.testing.assert_allclose(scene.positions[0, 1], (0.4, 0.5, 0.03))
    np.testing.assert_allclose(scene.sizes[1], (0.02, 0.03, 0.06))
    np.testing.assert_allclose(scene.quaternions[0, 2], (0.0, 0.0, 0.0, 1.0))
    np.testing.assert_equal(scene.property("dirt"), [[0.5, np.nan, np.nan]])
    np.testing.assert_equal(scene.property("temperature"), [[np.nan, 20.0, np.nan]])
    assert np.isnan(scene.property("ink")).all() and scene.property("ink").shape == (1, 3)
    assert scene.gripper_width.tolist() == [0.05]


@pytest.mark.parametrize(
    ("state", "message"),
    [
        ({"type": "block", "size": (0.04, 0.04, 0.04)}, "has no 'position'"),
        ({"type": "block", "size": (0.04, 0.04), "position": (0, 0, 0)}, "size of object 'a'"),
        ({"type": "block", "size": (1, 1, 1), "position": (0, 0, 0), "pose": 1}, "pose"),
        (
            {"type": "block", "size": (1, 1, 1), "position": (0, 0, 0), "quaternion": (0, 0, 1)},
            "quaternion of object 'a'",
        ),
    ],
)
def test_from_objects_rejects_bad_object_states(state: Any, message: str) -> None:
    with pytest.raises(LogicError, match=message):
        SceneArrays.from_objects({"a": state})


def test_concat_stacks_time_and_fills_missing_properties(box: BoxFactory) -> None:
    first = SceneArrays.from_objects({"a": box("block", 0.1, 0.0, dirt=0.9)})
    second = SceneArrays.from_objects({"a": box("block", 0.2, 0.0)}, gripper_width=0.01)
    both = SceneArrays.concat([first, second, first])
    assert both.num_steps == 3
    assert both.positions[:, 0, 0].tolist() == [0.1, 0.2, 0.1]
    assert both.gripper_width.tolist() == [0.08, 0.01, 0.08]
    np.testing.assert_equal(both.property("dirt")[:, 0], [0.9, np.nan, 0.9])
    other = SceneArrays.from_objects({"b": box("block", 0.1, 0.0)})
    with pytest.raises(LogicError, match="other objects"):
        SceneArrays.concat([first, other])
    resized = SceneArrays.from_objects({"a": box("block", 0.1, 0.0, size=(0.05, 0.05, 0.05))})
    with pytest.raises(LogicError, match="sizes"):
        SceneArrays.concat([first, resized])
    with pytest.raises(LogicError, match="at least one"):
        SceneArrays.concat([])


def test_lookups(tabletop: SceneFactory, box: BoxFactory) -> None:
    scene = tabletop({"b": box("block", 0.1, 0.0), "p": box("paper", 0.3, 0.0)})
    assert scene.index("p") == 2
    with pytest.raises(UnknownNameError, match="known objects: b, p, table"):
        scene.index("q")
    assert scene.indices_of_type("movable").tolist() == [1, 2]
    assert scene.indices_of_type("fixture").tolist() == [0]
    assert scene.indices_of_type("paper").tolist() == [2]
    with pytest.raises(UnknownNameError):
        scene.property("colour")


def test_rotation_matrices_turn_x_into_y_about_z(quat: Quat) -> None:
    rot = rotation_matrices(np.array([quat("z", 90.0)]))[0]
    np.testing.assert_allclose(rot @ [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], atol=1e-12)
    rot = rotation_matrices(np.array([quat("x", 90.0)]))[0]
    np.testing.assert_allclose(rot @ [0.0, 0.0, 1.0], [0.0, -1.0, 0.0], atol=1e-12)


def test_world_extents_follow_the_orientation(box: BoxFactory, quat: Quat) -> None:
    size = (0.1, 0.02, 0.04)
    scene = SceneArrays.from_objects(
        {
            "flat": box("block", 0.0, 0.0, 0.5, size=size),
            "yawed": box("block", 0.0, 0.0, 0.5, size=size, quaternion=quat("z", 90.0)),
            "diag": box("block", 0.0, 0.0, 0.5, size=size, quaternion=quat("z", 45.0)),
            "tipped": box("block", 0.0, 0.0, 0.5, size=size, quaternion=quat("y", 90.0)),
        }
    )
    half = scene.half_extents[0]
    np.testing.assert_allclose(half[0], (0.05, 0.01, 0.02), atol=1e-12)
    np.testing.assert_allclose(half[1], (0.01, 0.05, 0.02), atol=1e-12)
    diag = (0.05 + 0.01) / np.sqrt(2.0)
    np.testing.assert_allclose(half[2], (diag, diag, 0.02), atol=1e-12)
    np.testing.assert_allclose(half[3], (0.02, 0.01, 0.05), atol=1e-12)
    np.testing.assert_allclose(scene.bottoms[0], (0.48, 0.48, 0.48, 0.45), atol=1e-12)
    np.testing.assert_allclose(scene.tops[0], (0.52, 0.52, 0.52, 0.55), atol=1e-12)


def test_object_types_are_the_vocabulary_hierarchy() -> None:
    parents = {t.name: t.parent for t in registry().types.types}
    assert parents == {
        "object": None,
        "support": "object",
        "movable": "support",
        "peg": "support",
        "fixture": "object",
        **dict.fromkeys(("block", "food", "plate", "pen", "paper", "disk"), "movable"),
        **dict.fromkeys(("table", "region", "sink", "stove", "bin"), "fixture"),
    }
