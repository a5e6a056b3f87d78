"""Factories for the logic tests: boxes, table-top scenes, quaternions and one-grounding truth."""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from math import cos, radians, sin
from typing import Any

import numpy as np
import pytest

from dominfer.logic.scene import ObjectState, SceneArrays
from dominfer.logic.vocabulary import Vocabulary

TABLE_TOP = 0.0  # z of the table surface in every factory scene
CUBE = (0.04, 0.04, 0.04)  # default box size, metres
TABLE: ObjectState = {"type": "table", "size": (1.2, 1.6, 0.1), "position": (0.5, 0.0, -0.05)}

BoxFactory = Callable[..., ObjectState]
SceneFactory = Callable[..., SceneArrays]
Truth = Callable[..., bool]
Timeline = Callable[..., list[bool]]


def _quat(axis: str, degrees: float) -> tuple[float, float, float, float]:
    """The ``xyzw`` quaternion of a rotation by ``degrees`` about world axis ``axis``."""
    half = radians(degrees) / 2.0
    v = [0.0, 0.0, 0.0]
    v["xyz".index(axis)] = sin(half)
    return (v[0], v[1], v[2], cos(half))


def _box(
    type_: str,
    x: float,
    y: float,
    z: float | None = None,
    *,
    size: Sequence[float] = CUBE,
    quaternion: Sequence[float] = (0.0, 0.0, 0.0, 1.0),
    **properties: float,
) -> ObjectState:
    """A box of ``type_`` centred at (x, y, z); with ``z=None`` an unrotated box on the table."""
    centre_z = TABLE_TOP + size[2] / 2.0 if z is None else z
    state: ObjectState = {
        "type": type_,
        "size": tuple(size),
        "position": (x, y, centre_z),
        "quaternion": tuple(quaternion),
    }
    if properties:
        state["properties"] = properties
    return state


@pytest.fixture
def quat() -> Callable[[str, float], tuple[float, float, float, float]]:
    """``quat(axis, degrees)``: an ``xyzw`` rotation about a world axis."""
    return _quat


@pytest.fixture
def box() -> BoxFactory:
    """``box(type, x, y, z=None, size=..., quaternion=..., **properties)`` → ObjectState."""
    return _box


@pytest.fixture
def tabletop() -> SceneFactory:
    """``tabletop(objects, table=True, **gripper)``: a one-step scene, by default on a table.

    The table is called ``table``; its top is at z = 0 and it spans x ∈ [-0.1, 1.1],
    y ∈ [-0.8, 0.8].
    """

    def make(
        objects: Mapping[str, ObjectState], *, table: bool = True, **gripper: Any
    ) -> SceneArrays:
        everything = {"table": TABLE, **objects} if table else dict(objects)
        return SceneArrays.from_objects(everything, **gripper)

    return make


@pytest.fixture(scope="session")
def vocab() -> Vocabulary:
    """The default vocabulary."""
    return Vocabulary.default()


@pytest.fixture
def timeline(vocab: Vocabulary) -> Timeline:
    """``timeline(scene, predicate, *objects, vocabulary=None)``: the truth at every step."""

    def run(
        scene: SceneArrays, name: str, *objects: str, vocabulary: Vocabulary | None = None
    ) -> list[bool]:
        spec = (vocabulary or vocab).spec(name)
        args = np.array([[scene.index(o) for o in objects]], dtype=np.intp)
        values = spec.evaluate(scene, args.reshape(1, len(objects)))
        return [bool(v) for v in values[:, 0]]

    return run


@pytest.fixture
def holds(timeline: Timeline) -> Truth:
    """``holds(scene, predicate, *objects, vocabulary=None)``: the truth in a one-step scene."""

    def run(scene: SceneArrays, name: str, *objects: str, **kwargs: Vocabulary) -> bool:
        (value,) = timeline(scene, name, *objects, **kwargs)
        return value

    return run
