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

Time is integer nanoseconds; a message's log time and publish time are its sample time (an action
label's is its start). Lengths are metres, quaternions are ``(x, y, z, w)``.

Values that break the format raise :class:`~dominfer.errors.IngestError` (a ``ValueError``).
"""

from __future__ import annotations

import json
import math
import numbers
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


def as_pose(value: PoseLike | Sequence[Any], where: str = "pose") -> Pose:
    """``value`` as a :data:`Pose`: finite numbers and a quaternion of norm 1 (within 1e-3)."""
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
    from foxglove_schemas_protobuf.FrameTransforms_pb2 import FrameTransforms

    t_ns = _int(t_ns, "t_ns", "frame transforms")
    _check_key(parent, "parent frame", "frame transforms")
    message = FrameTransforms()
    for child, value in poses.items():
        _check_key(child, "child frame", "frame transforms")
        (x, y, z), (qx, qy, qz, qw) = as_pose(value, f"pose of {child!r} at {t_ns} ns")
        tf = message.transforms.add()
        tf.timestamp.FromNanoseconds(t_ns)
        tf.parent_frame_id = parent
        tf.child_frame_id = child
        tf.translation.x, tf.translation.y, tf.translation.z = x, y, z
        tf.rotation.x, tf.rotation.y, tf.rotation.z, tf.rotation.w = qx, qy, qz, qw
    return message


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
