"""The dominfer log format: what the simulator writes into an MCAP file and ingest reads back.

One MCAP file holds one recording:

- ``/tf``: ``foxglove.FrameTransforms`` in protobuf, one message per pose sample with one
  ``FrameTransform`` per object (parent ``world``, child = object name, the gripper as child
  ``gripper``). Protobuf rather than JSON because Rerun and Foxglove both open it natively.
- ``/tf_static``: the same message type, for transforms that never move.
- ``/properties``: :class:`PropertySample` as JSON, the continuous non-pose properties
  (temperature, dirt, ink, label; the gripper's width under object ``gripper``, property ``width``).
- ``/actions``: :class:`ActionLabel` as JSON, one message per executed action.
- metadata record ``dominfer.scene``: :class:`SceneInfo` (object names, types, sizes, colours,
  fixture flags, task, seed), see :meth:`SceneInfo.to_metadata`.
- metadata record ``dominfer.recording``: application id and recording id, so that Rerun
  recordings made from the log can carry the same ids.

The robot (simulated logs; a human demonstration has none):

- ``/joint_states``: :class:`JointState`, ROS 2 ``sensor_msgs/msg/JointState`` in CDR with its
  ``ros2msg`` schema (Foxglove has no protobuf schema of joint states), one message per pose
  sample: the arm's 7 joints and 2 fingers, positions only (velocity and effort empty);
- ``/tf`` also carries the arm's links, in a message of their own at each sample (a dropped
  tracker message never drops them): one ``FrameTransform`` per moving joint, parent link →
  child link, as ROS's ``robot_state_publisher`` writes them; ``/tf_static`` the robot's base
  (``world`` → root link) and the fixed joints, once. Rerun's MCAP import builds no link
  transforms from a URDF and joint states, so the log holds them;
- ``/robot_description``: the URDF as ROS 2 ``std_msgs/msg/String`` (CDR, ``ros2msg``), once,
  as ROS publishes it: Rerun's MCAP import and Foxglove draw the robot from it, with mesh URIs
  ``package://<package>/…`` resolved through ``ROS_PACKAGE_PATH``;
- attachments: the robot's package, :class:`RobotDescription` — the URDF as
  ``<package>/<name>.urdf`` and each mesh as ``<package>/<path>``, so that the attachments
  written into a folder make a package that ``ROS_PACKAGE_PATH`` can point at.

Time is integer nanoseconds; a message's log time and publish time are its sample time (an action
label's is its start). Lengths are metres, quaternions are ``(x, y, z, w)``.

Values that break the format raise :class:`~dominfer.errors.IngestError` (a ``ValueError``).
"""

from __future__ import annotations

import functools
import json
import math
import numbers
import struct
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import TYPE_CHECKING, Any, NamedTuple, TypeAlias

from dominfer.errors import IngestError, LogicError
from dominfer.logic.action import GroundAction
from dominfer.logic.geometry import Pose
from dominfer.logic.terms import check_name

if TYPE_CHECKING:
    from foxglove_schemas_protobuf.FrameTransforms_pb2 import FrameTransforms

FORMAT_VERSION = 1
"""Version of this format; a reader refuses files written with a newer one."""

TF_TOPIC = "/tf"
TF_STATIC_TOPIC = "/tf_static"
PROPERTIES_TOPIC = "/properties"
ACTIONS_TOPIC = "/actions"
JOINT_STATES_TOPIC = "/joint_states"
ROBOT_DESCRIPTION_TOPIC = "/robot_description"

WORLD_FRAME = "world"
GRIPPER_FRAME = "gripper"
GRIPPER_WIDTH = "width"
"""The property under object ``gripper`` that holds the distance between the fingers (metres)."""

SCENE_METADATA = "dominfer.scene"
RECORDING_METADATA = "dominfer.recording"
"""Metadata record with keys ``application_id`` and ``recording_id``."""

TF_SCHEMA_NAME = "foxglove.FrameTransforms"
PROPERTIES_SCHEMA_NAME = "dominfer.PropertySample"
ACTIONS_SCHEMA_NAME = "dominfer.ActionLabel"

PROTOBUF_ENCODING = "protobuf"
JSON_ENCODING = "json"
JSONSCHEMA_ENCODING = "jsonschema"
CDR_ENCODING = "cdr"
ROS2MSG_ENCODING = "ros2msg"

RESERVED_FRAMES = frozenset({WORLD_FRAME, GRIPPER_FRAME})
"""Frame names no scene object may take."""

_QUATERNION_TOLERANCE = 1e-3  # |‖q‖ - 1| allowed; float32 sources are far inside it

PoseLike: TypeAlias = tuple[Iterable[float], Iterable[float]]
"""Anything :func:`as_pose` accepts: two sequences or numpy arrays of 3 and 4 numbers."""

PROPERTIES_SCHEMA: Mapping[str, Any] = MappingProxyType(
    {
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "title": PROPERTIES_SCHEMA_NAME,
        "description": "Continuous non-pose properties of the scene's objects at one time.",
        "type": "object",
        "properties": {
            "t_ns": {
                "type": "integer",
                "minimum": 0,
                "description": "sample time, nanoseconds",
            },
            "values": {
                "type": "object",
                "description": "object name → property name → value",
                "additionalProperties": {
                    "type": "object",
                    "additionalProperties": {"type": "number"},
                },
            },
        },
        "required": ["t_ns", "values"],
        "additionalProperties": False,
    }
)
"""JSON schema of a ``/properties`` message."""

ACTIONS_SCHEMA: Mapping[str, Any] = MappingProxyType(
    {
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "title": ACTIONS_SCHEMA_NAME,
        "description": "One executed action over the half-open time window [start_ns, end_ns).",
        "type": "object",
        "properties": {
            "name": {"type": "string", "minLength": 1, "description": "action name"},
            "arguments": {
                "type": "array",
                "items": {"type": "string", "minLength": 1},
                "description": "object names the action is applied to, in order",
            },
            "start_ns": {"type": "integer", "minimum": 0, "description": "first nanosecond"},
            "end_ns": {"type": "integer", "minimum": 1, "description": "first nanosecond after"},
        },
        "required": ["name", "arguments", "start_ns", "end_ns"],
        "additionalProperties": False,
    }
)
"""JSON schema of an ``/actions`` message."""


def json_schema_bytes(schema: Mapping[str, Any]) -> bytes:
    """``schema`` as the bytes an MCAP ``jsonschema`` schema record holds."""
    return json.dumps(_plain(schema), separators=(",", ":")).encode("utf-8")


# --- checks ------------------------------------------------------------------------------------


def _fail(what: str, where: str | None) -> IngestError:
    return IngestError(what if not where else f"{where}: {what}")


def _check_name(name: object, kind: str, where: str) -> str:
    """``name`` if it is a name that survives PDDL and Fast Downward, else IngestError."""
    if not isinstance(name, str):
        raise _fail(f"{kind} name must be a string, got {name!r}", where)
    try:
        check_name(name, kind)
    except LogicError as exc:
        raise _fail(str(exc), where) from None
    return name


def _check_key(key: object, kind: str, where: str) -> str:
    if not isinstance(key, str) or not key or key != key.strip():
        raise _fail(f"{kind} {key!r} is not a non-empty string without outer spaces", where)
    return key


def _int(value: object, what: str, where: str, *, minimum: int | None = 0) -> int:
    """``value`` as an int (numpy integers too, never bools or floats)."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise _fail(f"{what} must be an integer, got {value!r}", where)
    number = int(value)
    if minimum is not None and number < minimum:
        raise _fail(f"{what} must be at least {minimum}, got {number}", where)
    return number


def _float(value: object, what: str, where: str) -> float:
    """``value`` as a finite float (ints too, never bools)."""
    if isinstance(value, float):  # first: the ABC check below is slow, and poses are many floats
        number = float(value)
    elif isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise _fail(f"{what} must be a number, got {value!r}", where)
    else:
        number = float(value)
    if not math.isfinite(number):
        raise _fail(f"{what} must be finite, got {number}", where)
    return number


def _floats(value: object, n: int, what: str, where: str) -> tuple[float, ...]:
    """``value`` as ``n`` finite floats (a sequence or a numpy array)."""
    if not isinstance(value, tuple | list):
        if isinstance(value, str | bytes) or not isinstance(value, Iterable):
            raise _fail(f"{what} must be {n} numbers, got {value!r}", where)
        value = list(value)
    if len(value) != n:
        raise _fail(f"{what} must be {n} numbers, got {len(value)}", where)
    out = []
    for i, v in enumerate(value):
        if isinstance(v, float) and math.isfinite(v):
            out.append(float(v))
        else:
            out.append(_float(v, f"{what}[{i}]", where))
    return tuple(out)


_UNIT_SQUARED = ((1 - _QUATERNION_TOLERANCE) ** 2, (1 + _QUATERNION_TOLERANCE) ** 2)


def _plain_pose(value: Any) -> Pose | None:
    """``value`` as a :data:`Pose` when it is two sequences (or float arrays) of 3 and 4 finite
    floats with a unit quaternion; None for anything else, which :func:`as_pose` then checks
    and explains. The recorders' poses take this way: it is several times faster."""
    try:
        position, quaternion = value
        if not isinstance(position, tuple | list):
            position = position.tolist()
        if not isinstance(quaternion, tuple | list):
            quaternion = quaternion.tolist()
        x, y, z = position
        qx, qy, qz, qw = quaternion
    except (TypeError, ValueError, AttributeError):
        return None
    if not (
        type(x) is float
        and type(y) is float
        and type(z) is float
        and type(qx) is float
        and type(qy) is float
        and type(qz) is float
        and type(qw) is float
        and math.isfinite(x + y + z + qx + qy + qz + qw)
    ):
        return None
    low, high = _UNIT_SQUARED
    if not low <= qx * qx + qy * qy + qz * qz + qw * qw <= high:
        return None
    return (x, y, z), (qx, qy, qz, qw)


def as_pose(value: PoseLike | Sequence[Any], where: str = "pose") -> Pose:
    """``value`` as a :data:`Pose`: finite numbers and a quaternion of norm 1 (within 1e-3)."""
    plain = _plain_pose(value)
    if plain is not None:
        return plain
    is_pair = isinstance(value, tuple | list) or (
        not isinstance(value, str | bytes) and isinstance(value, Sequence)
    )
    if not is_pair or len(value) != 2:
        raise _fail(f"expected (position xyz, quaternion xyzw), got {value!r}", where)
    x, y, z = _floats(value[0], 3, "position", where)
    qx, qy, qz, qw = _floats(value[1], 4, "quaternion", where)
    norm = math.sqrt(qx * qx + qy * qy + qz * qz + qw * qw)
    if abs(norm - 1.0) > _QUATERNION_TOLERANCE:
        raise _fail(
            f"quaternion {(qx, qy, qz, qw)} has norm {norm:.6g}, not 1",
            where + " (normalise it before logging)",
        )
    return (x, y, z), (qx, qy, qz, qw)


# --- scene -------------------------------------------------------------------------------------


@dataclass(frozen=True, order=True)
class SceneObject:
    """One object of the scene: its name (its frame on ``/tf``), type, box size and looks.

    ``size`` is the full box extent ``(x, y, z)`` in the object frame in metres; ``color`` is RGBA
    in ``[0, 1]`` or None; ``fixture`` marks objects that never move (table, regions, stove, …).
    """

    name: str
    type: str
    size: tuple[float, float, float]
    color: tuple[float, float, float, float] | None = None
    fixture: bool = False

    def __post_init__(self) -> None:
        where = f"scene object {self.name!r}"
        _check_name(self.name, "object", where)
        if self.name in RESERVED_FRAMES:
            raise _fail(f"the name {self.name!r} is reserved for a frame", where)
        _check_name(self.type, "type", where)
        size = _floats(self.size, 3, "size", where)
        if any(s < 0 for s in size):
            raise _fail(f"size must not be negative, got {size}", where)
        object.__setattr__(self, "size", size)
        if self.color is not None:
            color = _floats(self.color, 4, "color", where)
            if any(not 0.0 <= c <= 1.0 for c in color):
                raise _fail(f"color must be RGBA in [0, 1], got {color}", where)
            object.__setattr__(self, "color", color)
        if not isinstance(self.fixture, bool):
            raise _fail(f"fixture must be True or False, got {self.fixture!r}", where)

    def to_dict(self) -> dict[str, Any]:
        """The object as the JSON value stored in the scene metadata."""
        return {
            "name": self.name,
            "type": self.type,
            "size": list(self.size),
            "color": None if self.color is None else list(self.color),
            "fixture": self.fixture,
        }

    @classmethod
    def from_dict(cls, data: object, where: str = SCENE_METADATA) -> SceneObject:
        """The object stored by :meth:`to_dict`; IngestError if ``data`` is not one."""
        obj = _expect_keys(data, {"name", "type", "size", "color", "fixture"}, set(), where)
        try:
            return cls(obj["name"], obj["type"], obj["size"], obj["color"], obj["fixture"])
        except IngestError as exc:
            raise _fail(str(exc), where) from None


PLUGINS_EXTRA = "plugins"
"""The scene's ``extra`` key that lists the plugins a recording was made with (``name=version,…``);
absent for a recording of dominfer's own tasks and types."""


@dataclass(frozen=True)
class SceneInfo:
    """The scene of a recording: its objects, the task and seed it came from, and free extras.

    ``extra`` holds any further string facts (e.g. the simulator version); it is stored read-only.
    """

    objects: tuple[SceneObject, ...]
    task: str | None = None
    seed: int | None = None
    extra: Mapping[str, str] = field(default_factory=dict)

    def __post_init__(self) -> None:
        where = "scene"
        objects = tuple(self.objects)
        seen: set[str] = set()
        for obj in objects:
            if not isinstance(obj, SceneObject):
                raise _fail(f"objects must be SceneObject, got {obj!r}", where)
            if obj.name in seen:
                raise _fail(f"object {obj.name!r} is listed twice", where)
            seen.add(obj.name)
        object.__setattr__(self, "objects", objects)
        if self.task is not None:
            _check_key(self.task, "task", where)
        if self.seed is not None:
            object.__setattr__(self, "seed", _int(self.seed, "seed", where, minimum=None))
        if not isinstance(self.extra, Mapping):
            raise _fail(f"extra must be a mapping of strings, got {self.extra!r}", where)
        extra: dict[str, str] = {}
        for key in sorted(self.extra, key=str):
            value = self.extra[key]
            _check_key(key, "extra key", where)
            if not isinstance(value, str):
                raise _fail(f"extra[{key!r}] must be a string, got {value!r}", where)
            extra[key] = value
        object.__setattr__(self, "extra", MappingProxyType(extra))

    def __hash__(self) -> int:
        return hash((self.objects, self.task, self.seed, tuple(self.extra.items())))

    def __reduce__(self) -> tuple[Any, ...]:
        return (type(self), (self.objects, self.task, self.seed, dict(self.extra)))

    @property
    def names(self) -> tuple[str, ...]:
        """The object names, in scene order."""
        return tuple(o.name for o in self.objects)

    def object_named(self, name: str) -> SceneObject:
        """The object called ``name``; IngestError listing the known names if there is none."""
        for obj in self.objects:
            if obj.name == name:
                return obj
        known = ", ".join(self.names) or "none"
        raise IngestError(f"scene has no object {name!r} (objects: {known})")

    def to_metadata(self) -> dict[str, str]:
        """The scene as the string map of the ``dominfer.scene`` MCAP metadata record.

        Keys: ``format_version``, ``objects`` (JSON list of :meth:`SceneObject.to_dict`),
        ``extra`` (JSON object), and ``task`` (plain string) and ``seed`` (decimal) when set.
        """
        data = {
            "format_version": str(FORMAT_VERSION),
            "objects": json.dumps([o.to_dict() for o in self.objects], separators=(",", ":")),
            "extra": json.dumps(dict(self.extra), separators=(",", ":")),
        }
        if self.task is not None:
            data["task"] = self.task
        if self.seed is not None:
            data["seed"] = str(self.seed)
        return data

    @classmethod
    def from_metadata(cls, data: Mapping[str, str], where: str = SCENE_METADATA) -> SceneInfo:
        """The scene stored by :meth:`to_metadata`; IngestError if ``data`` is not one."""
        if not isinstance(data, Mapping):
            raise _fail(f"expected a string map, got {type(data).__name__}", where)
        meta = _expect_keys(
            dict(data), {"format_version", "objects", "extra"}, {"task", "seed"}, where
        )
        for key, value in meta.items():
            if not isinstance(value, str):
                raise _fail(f"value of {key!r} must be a string, got {value!r}", where)
        version = meta["format_version"]
        if not version.isdigit():
            raise _fail(f"format_version {version!r} is not a number", where)
        if int(version) > FORMAT_VERSION:
            raise _fail(
                f"written with log format version {version}; this dominfer reads up to "
                f"{FORMAT_VERSION}",
                where + " (upgrade dominfer)",
            )
        objects = _load_json(meta["objects"], f"{where} objects")
        if not isinstance(objects, list):
            raise _fail(f"objects must be a JSON list, got {meta['objects']!r}", where)
        extra = _load_json(meta["extra"], f"{where} extra")
        if not isinstance(extra, dict):
            raise _fail(f"extra must be a JSON object, got {meta['extra']!r}", where)
        seed: int | None = None
        if "seed" in meta:
            try:
                seed = int(meta["seed"])
            except ValueError:
                raise _fail(f"seed {meta['seed']!r} is not an integer", where) from None
        parsed = tuple(
            SceneObject.from_dict(o, f"{where} objects[{i}]") for i, o in enumerate(objects)
        )
        try:
            return cls(parsed, meta.get("task"), seed, extra)
        except IngestError as exc:
            raise _fail(str(exc), where) from None


# --- /properties -------------------------------------------------------------------------------


@dataclass(frozen=True)
class PropertySample:
    """Continuous non-pose properties at one time: object name → property name → value.

    The gripper's finger distance is ``values["gripper"]["width"]``. Names are sorted and the
    mapping is stored read-only.
    """

    t_ns: int
    values: Mapping[str, Mapping[str, float]]

    def __post_init__(self) -> None:
        where = "property sample"
        object.__setattr__(self, "t_ns", _int(self.t_ns, "t_ns", where))
        if not isinstance(self.values, Mapping):
            raise _fail(f"values must be a mapping, got {self.values!r}", where)
        values: dict[str, Mapping[str, float]] = {}
        for obj in sorted(self.values, key=str):
            props = self.values[obj]
            _check_key(obj, "object name", where)
            if not isinstance(props, Mapping):
                raise _fail(f"values[{obj!r}] must be a mapping, got {props!r}", where)
            checked = {}
            for prop in sorted(props, key=str):
                _check_key(prop, "property name", where)
                checked[prop] = _float(props[prop], f"values[{obj!r}][{prop!r}]", where)
            values[obj] = MappingProxyType(checked)
        object.__setattr__(self, "values", MappingProxyType(values))

    def __hash__(self) -> int:
        return hash((self.t_ns, tuple((obj, tuple(p.items())) for obj, p in self.values.items())))

    def __reduce__(self) -> tuple[Any, ...]:
        return (type(self), (self.t_ns, {o: dict(p) for o, p in self.values.items()}))

    def to_json(self) -> bytes:
        """The sample as a ``/properties`` message (UTF-8 JSON, see :data:`PROPERTIES_SCHEMA`)."""
        data = {"t_ns": self.t_ns, "values": {o: dict(p) for o, p in self.values.items()}}
        return json.dumps(data, separators=(",", ":"), allow_nan=False).encode("utf-8")

    @classmethod
    def from_json(cls, data: bytes | str, where: str = PROPERTIES_TOPIC) -> PropertySample:
        """The sample in a ``/properties`` message; IngestError if ``data`` is not one."""
        obj = _expect_keys(_load_json(data, where), {"t_ns", "values"}, set(), where)
        try:
            return cls(obj["t_ns"], obj["values"])
        except IngestError as exc:
            raise _fail(str(exc), where) from None


# --- /actions ----------------------------------------------------------------------------------


@dataclass(frozen=True, order=True)
class ActionLabel:
    """One executed action ``name(arguments…)`` over the half-open window ``[start_ns, end_ns)``."""

    name: str
    arguments: tuple[str, ...]
    start_ns: int
    end_ns: int

    def __post_init__(self) -> None:
        where = f"action label {self.name!r}"
        _check_name(self.name, "action", where)
        given: object = self.arguments  # callers pass lists, and sometimes a lone string
        if isinstance(given, str) or not isinstance(given, Iterable):
            raise _fail(f"arguments must be a sequence of names, got {given!r}", where)
        arguments = tuple(given)
        for arg in arguments:
            _check_name(arg, "object", where)
        object.__setattr__(self, "arguments", arguments)
        start = _int(self.start_ns, "start_ns", where)
        end = _int(self.end_ns, "end_ns", where)
        if start >= end:
            raise _fail(f"start_ns {start} is not before end_ns {end}", where)
        object.__setattr__(self, "start_ns", start)
        object.__setattr__(self, "end_ns", end)

    @classmethod
    def from_action(cls, action: GroundAction, start_ns: int, end_ns: int) -> ActionLabel:
        """The label of ``action`` executed over ``[start_ns, end_ns)``."""
        return cls(action.name, action.objects, start_ns, end_ns)

    @property
    def action(self) -> GroundAction:
        """The labelled action as a plan step."""
        return GroundAction(self.name, self.arguments)

    @property
    def duration_ns(self) -> int:
        """Length of the window in nanoseconds."""
        return self.end_ns - self.start_ns

    def contains(self, t_ns: int) -> bool:
        """Whether ``t_ns`` lies in ``[start_ns, end_ns)``."""
        return self.start_ns <= t_ns < self.end_ns

    def to_json(self) -> bytes:
        """The label as an ``/actions`` message (UTF-8 JSON, see :data:`ACTIONS_SCHEMA`)."""
        data = {
            "name": self.name,
            "arguments": list(self.arguments),
            "start_ns": self.start_ns,
            "end_ns": self.end_ns,
        }
        return json.dumps(data, separators=(",", ":")).encode("utf-8")

    @classmethod
    def from_json(cls, data: bytes | str, where: str = ACTIONS_TOPIC) -> ActionLabel:
        """The label in an ``/actions`` message; IngestError if ``data`` is not one."""
        keys = {"name", "arguments", "start_ns", "end_ns"}
        obj = _expect_keys(_load_json(data, where), keys, set(), where)
        if not isinstance(obj["arguments"], list):
            raise _fail(f"arguments must be a JSON list, got {obj['arguments']!r}", where)
        try:
            return cls(obj["name"], tuple(obj["arguments"]), obj["start_ns"], obj["end_ns"])
        except IngestError as exc:
            raise _fail(str(exc), where) from None


# --- /tf ---------------------------------------------------------------------------------------


class Transform(NamedTuple):
    """One ``FrameTransform``: the pose of frame ``child`` in frame ``parent`` at ``t_ns``."""

    t_ns: int
    parent: str
    child: str
    pose: Pose


def encode_frame_transforms(
    t_ns: int, poses: Mapping[str, PoseLike], parent: str = WORLD_FRAME
) -> FrameTransforms:
    """A ``foxglove.FrameTransforms`` message: one transform per child frame, all at ``t_ns``."""
    _check_key(parent, "parent frame", "frame transforms")
    return encode_transforms(t_ns, ((parent, child, pose) for child, pose in poses.items()))


def encode_transforms(
    t_ns: int, transforms: Iterable[tuple[str, str, PoseLike]]
) -> FrameTransforms:
    """A ``foxglove.FrameTransforms`` message of ``(parent, child, pose)`` transforms at ``t_ns``
    (the links of a robot, each in the frame of its parent link)."""
    from foxglove_schemas_protobuf.FrameTransforms_pb2 import FrameTransforms

    t_ns = _int(t_ns, "t_ns", "frame transforms")
    seconds, nanos = divmod(t_ns, 1_000_000_000)  # as Timestamp.FromNanoseconds splits it
    message = FrameTransforms()
    add = message.transforms.add
    checked: set[str] = set()
    for parent, child, value in transforms:
        if parent not in checked:
            checked.add(_check_key(parent, "parent frame", "frame transforms"))
        _check_key(child, "child frame", "frame transforms")
        (x, y, z), (qx, qy, qz, qw) = as_pose(value, f"pose of {child!r} at {t_ns} ns")
        tf = add()
        stamp, translation, rotation = tf.timestamp, tf.translation, tf.rotation
        stamp.seconds = seconds
        stamp.nanos = nanos
        tf.parent_frame_id = parent
        tf.child_frame_id = child
        translation.x = x
        translation.y = y
        translation.z = z
        rotation.x = qx
        rotation.y = qy
        rotation.z = qz
        rotation.w = qw
    return message


def frame_transforms_bytes(t_ns: int, transforms: Iterable[tuple[str, str, PoseLike]]) -> bytes:
    """:func:`encode_transforms`'s message serialized, byte for byte as the protobuf library
    serializes it, but faster: a recorder writes one at every sample."""
    t_ns = _int(t_ns, "t_ns", "frame transforms")
    seconds, nanos = divmod(t_ns, 1_000_000_000)
    stamp = (b"\x08" + _varint(seconds) if seconds else b"") + (
        b"\x10" + _varint(nanos) if nanos else b""
    )
    head = b"\x0a" + _varint(len(stamp)) + stamp
    out = []
    for parent, child, value in transforms:
        (x, y, z), (qx, qy, qz, qw) = _plain_pose(value) or as_pose(
            value, f"pose of {child!r} at {t_ns} ns"
        )
        if x and y and z:  # no zero (nor -0.0): all three fields
            translation = _VECTOR3.pack(0x22, 27, 0x09, x, 0x11, y, 0x19, z)
        else:
            translation = _doubles(0x22, (x, y, z))
        if qx and qy and qz and qw:
            rotation = _QUATERNION.pack(0x2A, 36, 0x09, qx, 0x11, qy, 0x19, qz, 0x21, qw)
        else:
            rotation = _doubles(0x2A, (qx, qy, qz, qw))
        body = head + _name(0x12, parent) + _name(0x1A, child) + translation + rotation
        out.append(b"\x0a" + _varint(len(body)) + body)
    return b"".join(out)


_VECTOR3 = struct.Struct("<BBBdBdBd")
_QUATERNION = struct.Struct("<BBBdBdBdBd")
_DOUBLE = struct.Struct("<Bd")


def _varint(value: int) -> bytes:
    out = bytearray()
    while value > 0x7F:
        out.append((value & 0x7F) | 0x80)
        value >>= 7
    out.append(value)
    return bytes(out)


@functools.lru_cache(maxsize=4096)  # a recorder writes the same frame names at every sample
def _name(tag: int, name: str) -> bytes:
    """A frame-name field, checked (IngestError for an empty one or one with outer spaces)."""
    kind = "parent frame" if tag == 0x12 else "child frame"
    data = _check_key(name, kind, "frame transforms").encode("utf-8")
    return bytes((tag,)) + _varint(len(data)) + data


def _doubles(tag: int, values: tuple[float, ...]) -> bytes:
    """A Vector3 or Quaternion field; proto3 leaves out a +0.0 (not a -0.0)."""
    body = b""
    for i, v in enumerate(values):
        if v or math.copysign(1.0, v) < 0:
            body += _DOUBLE.pack(0x09 + 8 * i, v)
    return bytes((tag, len(body))) + body  # at most 4 × 9 bytes: a one-byte length


def decode_frame_transforms(message: Any, where: str = TF_TOPIC) -> tuple[Transform, ...]:
    """The transforms of a decoded ``foxglove.FrameTransforms`` message, in message order.

    IngestError when a transform has no frame names or a pose that is not finite and unit.
    """
    out = []
    for i, tf in enumerate(message.transforms):
        at = f"{where} transform {i}"
        parent = _check_key(tf.parent_frame_id, "parent frame", at)
        child = _check_key(tf.child_frame_id, "child frame", at)
        t_ns = _int(tf.timestamp.ToNanoseconds(), "timestamp", at)
        pose = as_pose(
            (
                (tf.translation.x, tf.translation.y, tf.translation.z),
                (tf.rotation.x, tf.rotation.y, tf.rotation.z, tf.rotation.w),
            ),
            f"{at} ({child!r} at {t_ns} ns)",
        )
        out.append(Transform(t_ns, parent, child, pose))
    return tuple(out)


# --- JSON helpers ------------------------------------------------------------------------------


def _plain(value: Any) -> Any:
    """``value`` with read-only mappings turned into dicts, for ``json.dumps``."""
    if isinstance(value, Mapping):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    return value


def _no_duplicates(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, value in pairs:
        if key in out:
            raise ValueError(f"duplicate key {key!r}")
        out[key] = value
    return out


def _load_json(data: bytes | str, where: str) -> Any:
    """``data`` parsed as strict JSON (UTF-8, no duplicate keys, no NaN)."""
    if isinstance(data, bytes | bytearray | memoryview):
        try:
            data = bytes(data).decode("utf-8")
        except UnicodeDecodeError as exc:
            raise _fail(f"message is not UTF-8 ({exc})", where) from None
    if not isinstance(data, str):
        raise _fail(f"expected JSON text, got {type(data).__name__}", where)

    def no_constant(name: str) -> Any:
        raise ValueError(f"{name} is not JSON")

    try:
        return json.loads(data, object_pairs_hook=_no_duplicates, parse_constant=no_constant)
    except ValueError as exc:
        shown = data if len(data) <= 80 else data[:77] + "..."
        raise _fail(f"not valid JSON ({exc}): {shown!r}", where) from None


def _expect_keys(
    data: object, required: set[str], optional: set[str], where: str
) -> dict[str, Any]:
    """``data`` as a dict holding every key of ``required`` and no key outside ``optional``."""
    if not isinstance(data, dict):
        raise _fail(f"expected a JSON object, got {type(data).__name__}", where)
    missing = sorted(required - data.keys())
    if missing:
        raise _fail(f"missing key(s) {', '.join(missing)}", where)
    unknown = sorted(str(k) for k in data.keys() - required - optional)
    if unknown:
        known = ", ".join(sorted(required | optional))
        raise _fail(f"unknown key(s) {', '.join(unknown)} (known: {known})", where)
    return data


ROS2_TF_MESSAGE = "tf2_msgs/msg/TFMessage"
"""The ROS 2 message of transforms, as a bag carries it (see ingest.read.ros)."""
_ROS2_SEPARATOR = "=" * 80
ROS2_TF_DEFINITION = "\n".join(
    [
        "geometry_msgs/TransformStamped[] transforms",
        _ROS2_SEPARATOR,
        "MSG: geometry_msgs/TransformStamped",
        "std_msgs/Header header",
        "string child_frame_id",
        "Transform transform",
        _ROS2_SEPARATOR,
        "MSG: geometry_msgs/Transform",
        "Vector3 translation",
        "Quaternion rotation",
        _ROS2_SEPARATOR,
        "MSG: geometry_msgs/Vector3",
        "float64 x",
        "float64 y",
        "float64 z",
        _ROS2_SEPARATOR,
        "MSG: geometry_msgs/Quaternion",
        "float64 x 0",
        "float64 y 0",
        "float64 z 0",
        "float64 w 1",
        _ROS2_SEPARATOR,
        "MSG: std_msgs/Header",
        "builtin_interfaces/Time stamp",
        "string frame_id",
        _ROS2_SEPARATOR,
        "MSG: builtin_interfaces/Time",
        "int32 sec",
        "uint32 nanosec",
    ]
)
"""Its ``ros2msg`` definition, for writers of ROS 2 bags (the human-demo generator, benchmarks)."""


# --- the robot: /joint_states, /robot_description, its package as attachments -------------------

ROS2_JOINT_STATE = "sensor_msgs/msg/JointState"
"""The ROS 2 message of joint states, the schema of ``/joint_states``."""
ROS2_JOINT_STATE_DEFINITION = "\n".join(
    [
        "std_msgs/Header header",
        "string[] name",
        "float64[] position",
        "float64[] velocity",
        "float64[] effort",
        _ROS2_SEPARATOR,
        "MSG: std_msgs/Header",
        "builtin_interfaces/Time stamp",
        "string frame_id",
        _ROS2_SEPARATOR,
        "MSG: builtin_interfaces/Time",
        "int32 sec",
        "uint32 nanosec",
    ]
)
"""Its ``ros2msg`` definition."""
ROS2_STRING = "std_msgs/msg/String"
"""The ROS 2 message of ``/robot_description``."""
ROS2_STRING_DEFINITION = "string data"
"""Its ``ros2msg`` definition."""

URDF_MEDIA_TYPE = "application/xml"
MESH_MEDIA_TYPES: Mapping[str, str] = MappingProxyType(
    {
        ".stl": "model/stl",
        ".obj": "model/obj",
        ".dae": "model/vnd.collada+xml",
        ".glb": "model/gltf-binary",
        ".gltf": "model/gltf+json",
    }
)
"""The media type of a mesh attachment, by file suffix (others: ``application/octet-stream``)."""

_CDR_HEADERS = {b"\x00\x00": ">", b"\x00\x01": "<"}  # plain CDR, big- and little-endian
_CDR_LE = b"\x00\x01\x00\x00"
_NS = 1_000_000_000
_MAX_SEC = 2**31 - 1  # builtin_interfaces/Time.sec is an int32


@dataclass(frozen=True)
class JointState:
    """The robot's joint positions at ``t_ns``: radians for revolute joints, metres for
    prismatic ones, one per name (a ``/joint_states`` message)."""

    t_ns: int
    names: tuple[str, ...]
    positions: tuple[float, ...]

    def __post_init__(self) -> None:
        where = "joint state"
        object.__setattr__(self, "t_ns", _int(self.t_ns, "t_ns", where))
        given: object = self.names
        if type(given) is not tuple and (isinstance(given, str) or not isinstance(given, Iterable)):
            raise _fail(f"names must be a sequence of joint names, got {given!r}", where)
        names = tuple(given)
        for name in names:
            _check_key(name, "joint name", where)
        if len(set(names)) != len(names):
            twice = sorted({n for n in names if names.count(n) > 1})
            raise _fail(f"joint(s) {', '.join(twice)} named twice", where)
        object.__setattr__(self, "names", names)
        positions = _floats(self.positions, len(names), "positions", where)
        object.__setattr__(self, "positions", positions)

    def to_cdr(self) -> bytes:
        """The state as a ``sensor_msgs/msg/JointState`` in little-endian CDR (velocity and
        effort empty, ``header.frame_id`` empty)."""
        sec, nanosec = divmod(self.t_ns, _NS)
        if sec > _MAX_SEC:
            raise _fail(f"t_ns {self.t_ns} is past 2038, which a ROS 2 stamp cannot hold", "")
        n = len(self.names)
        return b"".join(
            (
                _STAMP.pack(0x100, sec, nanosec),  # the encapsulation header, then the stamp
                _joint_names_cdr(self.names),
                struct.pack(f"<{n}d", *self.positions),
                b"\x00" * 8,  # velocity and effort: empty
            )
        )

    @classmethod
    def from_cdr(cls, data: bytes, where: str = JOINT_STATES_TOPIC) -> JointState:
        """The state in a CDR ``sensor_msgs/msg/JointState``; IngestError if it is not one, or
        has no position of each joint. Its time is the message's stamp (0 when unset)."""
        t_ns, names, positions = decode_joint_state(data, where)
        if len(positions) != len(names):
            raise _fail(f"{len(names)} joint names but {len(positions)} positions", where)
        return cls(t_ns, names, positions)


_STAMP = struct.Struct("<IiI")  # the header 00 01 00 00 (0x100 little-endian), sec, nanosec


@functools.lru_cache(maxsize=64)  # a recorder names the same joints at every sample
def _joint_names_cdr(names: tuple[str, ...]) -> bytes:
    """What a JointState holds between its stamp and its positions' values: the empty frame
    id, the names, the positions' count, aligned for the doubles that follow."""
    out = _CdrWriter()
    out.u32(0)  # the stamp's place: 8 bytes
    out.u32(0)
    out.string("")
    out.u32(len(names))
    for name in names:
        out.string(name)
    out.u32(len(names))
    if names:
        out.align(8)
    return out.bytes()[12:]


def decode_joint_state(
    data: bytes, where: str = JOINT_STATES_TOPIC
) -> tuple[int, tuple[str, ...], tuple[float, ...]]:
    """``(stamp ns, names, positions)`` of a CDR ``sensor_msgs/msg/JointState`` (plain CDR,
    either byte order); positions may be empty, as ROS allows. IngestError if it is not one."""
    try:
        cdr = _CdrReader(data)
        sec = cdr.i32()
        nanosec = cdr.u32()
        cdr.string()  # header.frame_id
        names = tuple(cdr.string() for _ in range(cdr.count(4)))
        positions = cdr.doubles()
    except (struct.error, UnicodeDecodeError, ValueError) as exc:
        raise _fail(f"message is not a CDR {ROS2_JOINT_STATE} ({exc})", where) from None
    if sec < 0 or not 0 <= nanosec < _NS:
        raise _fail(f"stamp {sec} s {nanosec} ns is not a time after 1970", where)
    if positions and len(positions) != len(names):
        raise _fail(f"{len(names)} joint names but {len(positions)} positions", where)
    return sec * _NS + nanosec, names, positions


def encode_ros2_string(text: str) -> bytes:
    """``text`` as a ``std_msgs/msg/String`` in little-endian CDR."""
    out = _CdrWriter()
    out.string(text)
    return out.bytes()


def decode_ros2_string(data: bytes, where: str = ROBOT_DESCRIPTION_TOPIC) -> str:
    """The text of a CDR ``std_msgs/msg/String``; IngestError if it is not one."""
    try:
        return _CdrReader(data).string()
    except (struct.error, UnicodeDecodeError, ValueError) as exc:
        raise _fail(f"message is not a CDR {ROS2_STRING} ({exc})", where) from None


class _CdrWriter:
    """Little-endian plain CDR: each field aligned to its size, counted after the header."""

    def __init__(self) -> None:
        self._out = bytearray(_CDR_LE)

    def align(self, n: int) -> None:
        self._out += b"\x00" * (-(len(self._out) - 4) % n)

    def u32(self, value: int) -> None:
        self.align(4)
        self._out += struct.pack("<I", value)

    def string(self, text: str) -> None:
        data = text.encode("utf-8")
        self.u32(len(data) + 1)
        self._out += data + b"\x00"

    def doubles(self, values: Sequence[float]) -> None:
        self.u32(len(values))
        if values:
            self.align(8)
            self._out += struct.pack(f"<{len(values)}d", *values)

    def bytes(self) -> bytes:
        return bytes(self._out)


class _CdrReader:
    """Reads what :class:`_CdrWriter` writes, in either byte order; struct.error or ValueError
    where the data ends early or does not fit."""

    def __init__(self, data: bytes) -> None:
        order = _CDR_HEADERS.get(bytes(data[:2]))
        if order is None:
            raise ValueError(f"CDR encapsulation {bytes(data[:2]).hex()} is not plain CDR")
        self._data = data
        self._order = order
        self._pos = 4

    def _align(self, n: int) -> None:
        self._pos += -(self._pos - 4) % n

    def _unpack(self, code: str, size: int) -> Any:
        self._align(size)
        (value,) = struct.unpack_from(self._order + code, self._data, self._pos)
        self._pos += size
        return value

    def i32(self) -> int:
        return int(self._unpack("i", 4))

    def u32(self) -> int:
        return int(self._unpack("I", 4))

    def count(self, size: int) -> int:
        """A sequence's length, checked against the bytes left for items of ``size`` bytes."""
        n = self.u32()
        if n * size > len(self._data) - self._pos:
            raise ValueError(f"a sequence of {n} items runs past the message's end")
        return n

    def string(self) -> str:
        n = self.count(1)
        if n == 0:
            raise ValueError("a string without its terminating NUL")
        raw = self._data[self._pos : self._pos + n]
        self._pos += n
        if raw[-1:] != b"\x00":
            raise ValueError("a string without its terminating NUL")
        return bytes(raw[:-1]).decode("utf-8")

    def doubles(self) -> tuple[float, ...]:
        n = self.count(8)
        if not n:
            return ()
        self._align(8)
        values = struct.unpack_from(f"{self._order}{n}d", self._data, self._pos)
        self._pos += 8 * n
        return tuple(values)


def _package_path(path: object, what: str, where: str) -> str:
    """``path`` if it is a relative path inside a package (``meshes/link0.stl``)."""
    if not isinstance(path, str) or not path or path.startswith("/") or "\\" in path:
        raise _fail(f"{what} {path!r} is not a relative path inside the package", where)
    if any(part in ("", ".", "..") for part in path.split("/")):
        raise _fail(f"{what} {path!r} is not a relative path inside the package", where)
    return path


@dataclass(frozen=True)
class RobotDescription:
    """A robot's URDF and the meshes it names: what a log carries so that its robot is drawn.

    ``urdf`` names each mesh ``package://<package>/<path>``; ``meshes`` maps each ``<path>`` to
    the file's bytes; ``urdf_name`` is the URDF's file name at the package's root. As
    attachments (:meth:`attachments`) they are the files of that package, named by their path
    under a folder that ``ROS_PACKAGE_PATH`` can point at.
    """

    package: str
    urdf: str
    meshes: Mapping[str, bytes] = field(default_factory=dict)
    urdf_name: str = "robot.urdf"

    def __post_init__(self) -> None:
        where = "robot description"
        if not isinstance(self.package, str) or not self.package or "/" in self.package:
            raise _fail(f"package must be a name without '/', got {self.package!r}", where)
        _package_path(self.package, "package", where)
        if not isinstance(self.urdf, str) or not self.urdf.strip():
            raise _fail("the URDF is empty", where)
        name = _package_path(self.urdf_name, "urdf_name", where)
        if "/" in name or not name.endswith(".urdf"):
            raise _fail(f"urdf_name must be a file name ending in .urdf, got {name!r}", where)
        if not isinstance(self.meshes, Mapping):
            raise _fail(f"meshes must map paths to bytes, got {self.meshes!r}", where)
        meshes: dict[str, bytes] = {}
        for path in sorted(self.meshes, key=str):
            data = self.meshes[path]
            _package_path(path, "mesh path", where)
            if path == name:
                raise _fail(f"a mesh takes the URDF's name {name!r}", where)
            if not isinstance(data, bytes | bytearray):
                raise _fail(f"meshes[{path!r}] must be bytes, got {type(data).__name__}", where)
            meshes[path] = bytes(data)
        object.__setattr__(self, "meshes", MappingProxyType(meshes))

    def __hash__(self) -> int:
        return hash((self.package, self.urdf, self.urdf_name, tuple(self.meshes.items())))

    def __reduce__(self) -> tuple[Any, ...]:
        return (type(self), (self.package, self.urdf, dict(self.meshes), self.urdf_name))

    @property
    def uri_prefix(self) -> str:
        """What the URDF's mesh URIs start with: ``package://<package>/``."""
        return f"package://{self.package}/"

    def relative_urdf(self) -> str:
        """The URDF with its mesh URIs relative to its own folder, the package's root: the file
        to load from a folder that holds the attachments."""
        return self.urdf.replace(self.uri_prefix, "")

    def attachments(self) -> tuple[tuple[str, str, bytes], ...]:
        """``(name, media type, data)`` of each attachment: the URDF, then each mesh."""
        out = [(f"{self.package}/{self.urdf_name}", URDF_MEDIA_TYPE, self.urdf.encode("utf-8"))]
        for path, data in self.meshes.items():
            suffix = path[path.rfind(".") :].lower() if "." in path else ""
            media = MESH_MEDIA_TYPES.get(suffix, "application/octet-stream")
            out.append((f"{self.package}/{path}", media, data))
        return tuple(out)

    @classmethod
    def from_attachments(
        cls, attachments: Mapping[str, bytes], where: str = "attachments"
    ) -> RobotDescription | None:
        """The description among a log's attachments (by name), None if none is a URDF;
        IngestError if several are, or the URDF is not UTF-8."""
        urdfs = sorted(n for n in attachments if n.endswith(".urdf") and n.count("/") == 1)
        if not urdfs:
            return None
        if len(urdfs) > 1:
            raise _fail(f"more than one URDF is attached: {', '.join(urdfs)}", where)
        package, name = urdfs[0].split("/")
        try:
            urdf = attachments[urdfs[0]].decode("utf-8")
        except UnicodeDecodeError as exc:
            raise _fail(f"the URDF {urdfs[0]} is not UTF-8 ({exc})", where) from None
        meshes = {
            n[len(package) + 1 :]: data
            for n, data in attachments.items()
            if n.startswith(package + "/") and n != urdfs[0]
        }
        try:
            return cls(package, urdf, meshes, name)
        except IngestError as exc:
            raise _fail(str(exc), where) from None
