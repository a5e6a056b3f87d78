"""The classifier input: object boxes, poses, properties and the gripper state over time.

A :class:`SceneArrays` holds T time steps of N objects (fixtures included) as numpy arrays, in the
world frame (metres, robot at the origin facing +x, z up). Quaternions are ``(x, y, z, w)``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from functools import cached_property
from types import MappingProxyType
from typing import TYPE_CHECKING, Required, TypedDict

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dominfer.errors import LogicError, UnknownNameError
from dominfer.logic.geometry import FloatArray, rotation_matrices
from dominfer.logic.terms import check_name, check_unique

if TYPE_CHECKING:
    from dominfer.logic.registry import Registry

IndexArray = NDArray[np.intp]

_SCENE = "SceneArrays"


class ObjectState(TypedDict, total=False):
    """One object at one time step, for :meth:`SceneArrays.from_objects`."""

    type: Required[str]
    size: Required[Sequence[float]]  # full box extents (x, y, z) in the object frame, metres
    position: Required[Sequence[float]]  # box centre in the world frame, metres
    quaternion: Sequence[float]  # (x, y, z, w); identity when left out
    properties: Mapping[str, float]  # a registered property's name → value; absent: has none


_OBJECT_KEYS = frozenset(ObjectState.__annotations__)


def registry() -> Registry:
    """The registry (imported late: the registry's modules import this one)."""
    from dominfer.logic.registry import registry as loaded

    return loaded()


def _shape_text(shape: Sequence[int | str]) -> str:
    return "(" + ", ".join(str(s) for s in shape) + ")"


def _array(
    value: ArrayLike, shape: Sequence[int | str], what: str, *, allow_nan: bool = False
) -> FloatArray:
    """``value`` as a read-only float64 copy of the given shape (``str`` entries match any size)."""
    try:
        arr = np.array(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise LogicError(f"{what} is not an array of numbers ({exc})", where=_SCENE) from None
    fits = arr.ndim == len(shape) and all(
        isinstance(want, str) or want == got for want, got in zip(shape, arr.shape, strict=False)
    )
    if not fits:
        raise LogicError(
            f"{what} has shape {arr.shape}, expected {_shape_text(shape)}", where=_SCENE
        )
    bad = np.isinf(arr) if allow_nan else ~np.isfinite(arr)
    if bad.any():
        index = tuple(int(i) for i in np.argwhere(bad)[0])
        kind = "an infinite value" if allow_nan else "a NaN or infinite value"
        raise LogicError(f"{what} has {kind} at index {index}", where=_SCENE)
    arr.flags.writeable = False
    return arr


def _unit_quaternions(value: ArrayLike, shape: Sequence[int | str], what: str) -> FloatArray:
    arr = _array(value, shape, what)
    norm = np.linalg.norm(arr, axis=-1, keepdims=True)
    if (norm < 1e-9).any():
        index = tuple(int(i) for i in np.argwhere(norm[..., 0] < 1e-9)[0])
        raise LogicError(f"{what} has a zero quaternion at index {index}", where=_SCENE)
    unit: FloatArray = arr / norm
    unit.flags.writeable = False
    return unit


@dataclass(frozen=True, eq=False)
class SceneArrays:
    """T time steps of N boxes, their properties and the gripper: what the classifiers read.

    Validated on construction; arrays are stored as read-only float64 copies and quaternions are
    normalised. Equality is identity (arrays have no useful ``==``).

    Shapes: ``sizes`` (N, 3) full box extents in the object frame; ``positions`` (T, N, 3) box
    centres; ``quaternions`` (T, N, 4) ``xyzw``; ``properties`` name → (T, N), NaN where an object
    has no such property; ``gripper_position`` (T, 3) tool centre point; ``gripper_quaternion``
    (T, 4); ``gripper_width`` (T,) distance between the fingers. Lengths in metres.
    """

    names: tuple[str, ...]
    types: tuple[str, ...]
    sizes: FloatArray
    positions: FloatArray
    quaternions: FloatArray
    gripper_position: FloatArray
    gripper_quaternion: FloatArray
    gripper_width: FloatArray
    properties: Mapping[str, FloatArray] = field(default_factory=dict)

    def __post_init__(self) -> None:
        names, types = tuple(self.names), tuple(self.types)
        for n in names:
            check_name(n, "object")
        check_unique(names, "object", _SCENE)
        if len(types) != len(names):
            raise LogicError(f"{len(names)} names but {len(types)} types", where=_SCENE)
        reg = registry()
        for t in types:
            if t not in reg.types:
                raise UnknownNameError("type", t, reg.types.names)
        n_obj = len(names)
        positions = _array(self.positions, ("T", n_obj, 3), "positions")
        steps = positions.shape[0]
        if steps == 0:
            raise LogicError("a scene needs at least one time step", where=_SCENE)
        sizes = _array(self.sizes, (n_obj, 3), "sizes")
        if (sizes < 0).any():
            raise LogicError("sizes must not be negative", where=_SCENE)
        width = _array(self.gripper_width, (steps,), "gripper_width")
        if (width < 0).any():
            raise LogicError("gripper_width must not be negative", where=_SCENE)
        props: dict[str, FloatArray] = {}
        for key in sorted(self.properties):
            if key not in reg.properties:
                raise UnknownNameError("property", key, reg.properties)
            what = f"property {key!r}"
            props[key] = _array(self.properties[key], (steps, n_obj), what, allow_nan=True)
        set_ = object.__setattr__
        set_(self, "names", names)
        set_(self, "types", types)
        set_(self, "sizes", sizes)
        set_(self, "positions", positions)
        set_(
            self,
            "quaternions",
            _unit_quaternions(self.quaternions, (steps, n_obj, 4), "quaternions"),
        )
        set_(
            self, "gripper_position", _array(self.gripper_position, (steps, 3), "gripper_position")
        )
        set_(
            self,
            "gripper_quaternion",
            _unit_quaternions(self.gripper_quaternion, (steps, 4), "gripper_quaternion"),
        )
        set_(self, "gripper_width", width)
        set_(self, "properties", MappingProxyType(props))

    # --- construction ---------------------------------------------------------------------------

    @classmethod
    def from_objects(
        cls,
        objects: Mapping[str, ObjectState],
        *,
        gripper_position: Sequence[float] = (0.0, 0.0, 1.0),
        gripper_quaternion: Sequence[float] = (1.0, 0.0, 0.0, 0.0),
        gripper_width: float = 0.08,
    ) -> SceneArrays:
        """A one-step scene (T = 1) from per-object states, in the given order.

        The default gripper is open (8 cm), pointing down, 1 m above the origin.
        """
        names = tuple(objects)
        for name, state in objects.items():
            extra = set(state) - _OBJECT_KEYS
            if extra:
                raise UnknownNameError("object field", min(extra), _OBJECT_KEYS)
            for key in ("type", "size", "position"):
                if key not in state:
                    raise LogicError(f"object {name!r} has no {key!r}", where=_SCENE)
        states = tuple(objects.values())
        n_obj = len(states)

        def column(key: str, rows: Sequence[Sequence[float]]) -> FloatArray:
            width = 4 if key == "quaternion" else 3
            checked = [
                _array(row, (width,), f"{key} of object {name!r}")
                for name, row in zip(names, rows, strict=True)
            ]
            return np.array(checked, dtype=np.float64).reshape(n_obj, width)

        keys = sorted({k for s in states for k in s.get("properties", {})})
        props = {
            k: np.array([[float(s.get("properties", {}).get(k, np.nan)) for s in states]])
            for k in keys
        }
        return cls(
            names=names,
            types=tuple(s["type"] for s in states),
            sizes=column("size", [s["size"] for s in states]),
            positions=column("position", [s["position"] for s in states])[np.newaxis],
            quaternions=column(
                "quaternion", [s.get("quaternion", (0.0, 0.0, 0.0, 1.0)) for s in states]
            )[np.newaxis],
            gripper_position=np.array([gripper_position], dtype=np.float64),
            gripper_quaternion=np.array([gripper_quaternion], dtype=np.float64),
            gripper_width=np.array([gripper_width], dtype=np.float64),
            properties=props,
        )

    @classmethod
    def concat(cls, scenes: Sequence[SceneArrays]) -> SceneArrays:
        """The scenes one after the other in time; they must hold the same objects and sizes.

        A property that only some scenes carry is NaN in the others.
        """
        if not scenes:
            raise LogicError("concat needs at least one scene", where=_SCENE)
        first = scenes[0]
        for i, s in enumerate(scenes[1:], start=1):
            if s.names != first.names or s.types != first.types:
                raise LogicError(f"scene {i} holds other objects than scene 0", where=_SCENE)
            if not np.array_equal(s.sizes, first.sizes):
                raise LogicError(f"scene {i} has other object sizes than scene 0", where=_SCENE)
        keys = sorted({k for s in scenes for k in s.properties})
        return cls(
            names=first.names,
            types=first.types,
            sizes=first.sizes,
            positions=np.concatenate([s.positions for s in scenes]),
            quaternions=np.concatenate([s.quaternions for s in scenes]),
            gripper_position=np.concatenate([s.gripper_position for s in scenes]),
            gripper_quaternion=np.concatenate([s.gripper_quaternion for s in scenes]),
            gripper_width=np.concatenate([s.gripper_width for s in scenes]),
            properties={k: np.concatenate([s.property(k) for s in scenes]) for k in keys},
        )

    # --- lookups --------------------------------------------------------------------------------

    @property
    def num_steps(self) -> int:
        """T, the number of time steps."""
        return int(self.positions.shape[0])

    @property
    def num_objects(self) -> int:
        """N, the number of objects (fixtures included)."""
        return len(self.names)

    def index(self, name: str) -> int:
        """The index of the object called ``name``."""
        try:
            return self.names.index(name)
        except ValueError:
            raise UnknownNameError("object", name, self.names) from None

    def indices_of_type(self, type_name: str) -> IndexArray:
        """Indices of the objects whose type is ``type_name`` or one of its subtypes."""
        return np.array(
            [i for i, t in enumerate(self.types) if registry().types.is_subtype(t, type_name)],
            dtype=np.intp,
        )

    def property(self, name: str) -> FloatArray:
        """The (T, N) values of property ``name``; all NaN when no object carries it."""
        known = registry().properties
        if name not in known:
            raise UnknownNameError("property", name, known)
        values = self.properties.get(name)
        if values is None:
            return np.full((self.num_steps, self.num_objects), np.nan)
        return values

    # --- derived geometry -----------------------------------------------------------------------

    @cached_property
    def rotations(self) -> FloatArray:
        """(T, N, 3, 3) rotation matrices, object frame → world frame."""
        return rotation_matrices(self.quaternions)

    @cached_property
    def half_extents(self) -> FloatArray:
        """(T, N, 3) half extents of each rotated box's world axis-aligned bounding box."""
        extents: FloatArray = np.einsum("tnij,nj->tni", np.abs(self.rotations), self.sizes / 2.0)
        return extents

    @cached_property
    def bottoms(self) -> FloatArray:
        """(T, N) lowest world z of each box."""
        return self.positions[..., 2] - self.half_extents[..., 2]

    @cached_property
    def tops(self) -> FloatArray:
        """(T, N) highest world z of each box."""
        return self.positions[..., 2] + self.half_extents[..., 2]
