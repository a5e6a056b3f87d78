"""Factories that write small MCAP logs in every format the readers accept.

:class:`LogWriter` writes poses as Foxglove protobuf or JSON messages (with the mcap writer) or
as a ROS 2 bag (with mcap_ros2's writer and the real ``tf2_msgs/msg/TFMessage`` and
``geometry_msgs/msg/PoseStamped`` definitions). :func:`reference_poses` is a small moving scene
with non-trivial orientations; :func:`write_reference` writes it in one format and message kind.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from types import TracebackType
from typing import Any, Literal

import polars as pl
from foxglove_schemas_protobuf.FrameTransform_pb2 import FrameTransform
from foxglove_schemas_protobuf.FrameTransforms_pb2 import FrameTransforms
from foxglove_schemas_protobuf.PoseInFrame_pb2 import PoseInFrame
from foxglove_schemas_protobuf.PosesInFrame_pb2 import PosesInFrame
from mcap.writer import CompressionType, Writer
from mcap_protobuf.schema import register_schema
from mcap_ros2.writer import Writer as Ros2Writer

from dominfer.ingest.tables import POSE_SCHEMA
from dominfer.log_format import (
    ACTIONS_SCHEMA,
    ACTIONS_SCHEMA_NAME,
    ACTIONS_TOPIC,
    PROPERTIES_SCHEMA,
    PROPERTIES_SCHEMA_NAME,
    PROPERTIES_TOPIC,
    SCENE_METADATA,
    ActionLabel,
    PropertySample,
    SceneInfo,
    SceneObject,
    json_schema_bytes,
)

SECOND = 1_000_000_000
Format = Literal["protobuf", "json", "ros2"]
FORMATS: tuple[Format, ...] = ("protobuf", "json", "ros2")
Vec = tuple[float, float, float]
Quat = tuple[float, float, float, float]
Item = tuple[str, str, Vec, Quat]  # parent, child, position, quaternion

SCENE = SceneInfo(
    (
        SceneObject("block0", "block", (0.04, 0.04, 0.04)),
        SceneObject("block1", "block", (0.05, 0.05, 0.05)),
    ),
    task="stacking",
    seed=3,
)

# --- ROS 2 message definitions, as rosbag2 stores them ---------------------------------------

_SEP = "=" * 80
_TIME = """# This message communicates ROS Time defined here:
# https://design.ros2.org/articles/clock_and_time.html

# The seconds component, valid over all int32 values.
int32 sec

# The nanoseconds component, valid in the range [0, 10e9).
uint32 nanosec
"""
_HEADER = """# Standard metadata for higher-level stamped data types.
# This is generally used to communicate timestamped data
# in a particular coordinate frame.

# Two-integer timestamp that is expressed as seconds and nanoseconds.
builtin_interfaces/Time stamp

# Transform frame with which this data is associated.
string frame_id
"""
_QUATERNION = """# This represents an orientation in free space in quaternion form.

float64 x 0
float64 y 0
float64 z 0
float64 w 1
"""
TF_MESSAGE_DEFINITION = f"""geometry_msgs/TransformStamped[] transforms

{_SEP}
MSG: geometry_msgs/TransformStamped
# This expresses a transform from coordinate frame header.frame_id
# to the coordinate frame child_frame_id at the time of header.stamp
#
# This message is mostly used by the
# <a href="https://index.ros.org/p/tf2/">tf2</a> package.
# See its documentation for more information.
#
# The child_frame_id is necessary in addition to the frame_id
# in the Header to communicate the full reference for the transform
# in a self contained message.

# The frame id in the header is used as the reference frame of this transform.
std_msgs/Header header

# The frame id of the child frame to which this transform points.
string child_frame_id

# Translation and rotation in 3-dimensions of child_frame_id from header.frame_id.
Transform transform

{_SEP}
MSG: geometry_msgs/Transform
# This represents the transform between two coordinate frames in free space.

Vector3 translation
Quaternion rotation

{_SEP}
MSG: geometry_msgs/Vector3
# This represents a vector in free space.

# This is semantically different than a point.
# A vector is always anchored at the origin.
# When a transform is applied to a vector, only the rotational component is applied.

float64 x
float64 y
float64 z

{_SEP}
MSG: geometry_msgs/Quaternion
{_QUATERNION}
{_SEP}
MSG: std_msgs/Header
{_HEADER}
{_SEP}
MSG: builtin_interfaces/Time
{_TIME}"""
POSE_STAMPED_DEFINITION = f"""# A Pose with reference coordinate frame and timestamp

std_msgs/Header header
Pose pose

{_SEP}
MSG: geometry_msgs/Pose
# A representation of pose in free space, composed of position and orientation.

Point position
Quaternion orientation

{_SEP}
MSG: geometry_msgs/Point
# This contains the position of a point in free space
float64 x
float64 y
float64 z

{_SEP}
MSG: geometry_msgs/Quaternion
{_QUATERNION}
{_SEP}
MSG: std_msgs/Header
{_HEADER}
{_SEP}
MSG: builtin_interfaces/Time
{_TIME}"""

# --- Foxglove JSON schemas (the parts the tests need) -----------------------------------------

_TIME_SCHEMA = {
    "type": "object",
    "properties": {"sec": {"type": "integer"}, "nsec": {"type": "integer"}},
}
_XYZ = {"type": "object", "properties": {k: {"type": "number"} for k in "xyz"}}
_XYZW = {"type": "object", "properties": {k: {"type": "number"} for k in "xyzw"}}
_FRAME_TRANSFORM_SCHEMA = {
    "title": "foxglove.FrameTransform",
    "type": "object",
    "properties": {
        "timestamp": _TIME_SCHEMA,
        "parent_frame_id": {"type": "string"},
        "child_frame_id": {"type": "string"},
        "translation": _XYZ,
        "rotation": _XYZW,
    },
}
_POSE_SCHEMA = {"type": "object", "properties": {"position": _XYZ, "orientation": _XYZW}}
JSON_SCHEMAS: dict[str, dict[str, Any]] = {
    "foxglove.FrameTransform": _FRAME_TRANSFORM_SCHEMA,
    "foxglove.FrameTransforms": {
        "title": "foxglove.FrameTransforms",
        "type": "object",
        "properties": {"transforms": {"type": "array", "items": _FRAME_TRANSFORM_SCHEMA}},
    },
    "foxglove.PoseInFrame": {
        "title": "foxglove.PoseInFrame",
        "type": "object",
        "properties": {
            "timestamp": _TIME_SCHEMA,
            "frame_id": {"type": "string"},
            "pose": _POSE_SCHEMA,
        },
    },
    "foxglove.PosesInFrame": {
        "title": "foxglove.PosesInFrame",
        "type": "object",
        "properties": {
            "timestamp": _TIME_SCHEMA,
            "frame_id": {"type": "string"},
            "poses": {"type": "array", "items": _POSE_SCHEMA},
        },
    },
}
_PROTOBUF_CLASSES: dict[str, Any] = {
    "foxglove.FrameTransform": FrameTransform,
    "foxglove.FrameTransforms": FrameTransforms,
    "foxglove.PoseInFrame": PoseInFrame,
    "foxglove.PosesInFrame": PosesInFrame,
}


def _stamp_json(t_ns: int) -> dict[str, int]:
    return {"sec": t_ns // SECOND, "nsec": t_ns % SECOND}


def _stamp_ros(t_ns: int) -> dict[str, int]:
    return {"sec": t_ns // SECOND, "nanosec": t_ns % SECOND}


def _xyz(v: Sequence[float]) -> dict[str, float]:
    return {"x": v[0], "y": v[1], "z": v[2]}


def _xyzw(q: Sequence[float]) -> dict[str, float]:
    return {"x": q[0], "y": q[1], "z": q[2], "w": q[3]}


def _fill_transform(tf: Any, t_ns: int, parent: str, child: str, pos: Vec, quat: Quat) -> None:
    tf.timestamp.FromNanoseconds(t_ns)
    tf.parent_frame_id = parent
    tf.child_frame_id = child
    tf.translation.x, tf.translation.y, tf.translation.z = pos
    tf.rotation.x, tf.rotation.y, tf.rotation.z, tf.rotation.w = quat


def _fill_pose(pose: Any, pos: Vec, quat: Quat) -> None:
    pose.position.x, pose.position.y, pose.position.z = pos
    q = pose.orientation
    q.x, q.y, q.z, q.w = quat


class LogWriter:
    """Writes one MCAP log of poses in format ``fmt``; use as a context manager.

    ``scene`` goes into the ``dominfer.scene`` metadata record (None: no record). Message
    times are the sample times unless ``log_time`` is given; ``stamp`` overrides the time
    written inside a message (0 tests the fall-back to the log time).
    """

    def __init__(
        self,
        path: Path,
        fmt: Format,
        scene: SceneInfo | None = SCENE,
        chunk_size: int = 4096,
        chunked: bool = True,
        compression: Literal["lz4", "zstd", "none"] = "lz4",
    ) -> None:
        self.path = path
        self.fmt = fmt
        self.scene = scene
        self.chunk_size = chunk_size
        self.chunked = chunked  # False: no chunks, hence no chunk index (Foxglove formats only)
        self.compression = {
            "lz4": CompressionType.LZ4,
            "zstd": CompressionType.ZSTD,
            "none": CompressionType.NONE,
        }[compression]
        self._schemas: dict[str, Any] = {}
        self._channels: dict[str, int] = {}

    def __enter__(self) -> LogWriter:
        self._file = self.path.open("wb")
        if self.fmt == "ros2":
            self._ros = Ros2Writer(
                self._file, chunk_size=self.chunk_size, compression=self.compression
            )
        else:
            self._mcap = Writer(
                self._file,
                chunk_size=self.chunk_size,
                compression=self.compression,
                use_chunking=self.chunked,
            )
            self._mcap.start(profile="", library="dominfer-tests")
        if self.scene is not None:
            self.metadata(SCENE_METADATA, self.scene.to_metadata())
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        if self.fmt == "ros2":
            self._ros.finish()
        else:
            self._mcap.finish()
        self._file.close()

    def metadata(self, name: str, record: Mapping[str, str]) -> None:
        """A metadata record."""
        (self._ros if self.fmt == "ros2" else self._mcap).add_metadata(name, dict(record))

    # --- poses ----------------------------------------------------------------------------------

    def transforms(
        self,
        topic: str,
        t_ns: int,
        items: Sequence[Item],
        *,
        single: bool = False,
        log_time: int | None = None,
        stamp: int | None = None,
    ) -> None:
        """The transforms ``items`` at ``t_ns``: one FrameTransforms / TFMessage message, or
        (``single``, Foxglove only) one FrameTransform message per item."""
        log_t = t_ns if log_time is None else log_time
        st = t_ns if stamp is None else stamp
        if self.fmt == "ros2":
            if single:
                raise ValueError("ROS 2 has no single-transform message here")
            msg = {
                "transforms": [
                    {
                        "header": {"stamp": _stamp_ros(st), "frame_id": parent},
                        "child_frame_id": child,
                        "transform": {"translation": _xyz(pos), "rotation": _xyzw(quat)},
                    }
                    for parent, child, pos, quat in items
                ]
            }
            self._ros2(topic, "tf2_msgs/msg/TFMessage", TF_MESSAGE_DEFINITION, msg, log_t)
            return
        if single:
            for item in items:
                self._foxglove(topic, "foxglove.FrameTransform", self._one(st, item), log_t)
            return
        if self.fmt == "json":
            body: Any = {"transforms": [self._one(st, item) for item in items]}
        else:
            body = FrameTransforms()
            for parent, child, pos, quat in items:
                _fill_transform(body.transforms.add(), st, parent, child, pos, quat)
        self._foxglove(topic, "foxglove.FrameTransforms", body, log_t)

    def _one(self, stamp: int, item: Item) -> Any:
        parent, child, pos, quat = item
        if self.fmt == "json":
            return {
                "timestamp": _stamp_json(stamp),
                "parent_frame_id": parent,
                "child_frame_id": child,
                "translation": _xyz(pos),
                "rotation": _xyzw(quat),
            }
        msg = FrameTransform()
        _fill_transform(msg, stamp, parent, child, pos, quat)
        return msg

    def poses(
        self,
        topic: str,
        t_ns: int,
        frame_id: str,
        poses: Sequence[tuple[Vec, Quat]],
        *,
        many: bool = False,
        log_time: int | None = None,
        stamp: int | None = None,
    ) -> None:
        """Pose(s) in ``frame_id`` at ``t_ns``: a PoseInFrame (ROS 2: PoseStamped) for one pose,
        a PosesInFrame (Foxglove only) when ``many``."""
        log_t = t_ns if log_time is None else log_time
        st = t_ns if stamp is None else stamp
        if self.fmt == "ros2":
            if many or len(poses) != 1:
                raise ValueError("ROS 2 poses are one PoseStamped per message here")
            (pos, quat) = poses[0]
            msg = {
                "header": {"stamp": _stamp_ros(st), "frame_id": frame_id},
                "pose": {"position": _xyz(pos), "orientation": _xyzw(quat)},
            }
            self._ros2(topic, "geometry_msgs/msg/PoseStamped", POSE_STAMPED_DEFINITION, msg, log_t)
            return
        name = "foxglove.PosesInFrame" if many else "foxglove.PoseInFrame"
        body: Any
        if self.fmt == "json":
            listed = [{"position": _xyz(p), "orientation": _xyzw(q)} for p, q in poses]
            body = {"timestamp": _stamp_json(st), "frame_id": frame_id}
            if many:
                body["poses"] = listed
            else:
                body["pose"] = listed[0]
        else:
            body = _PROTOBUF_CLASSES[name]()
            body.timestamp.FromNanoseconds(st)
            body.frame_id = frame_id
            if many:
                for pos, quat in poses:
                    _fill_pose(body.poses.add(), pos, quat)
            else:
                _fill_pose(body.pose, *poses[0])
        self._foxglove(topic, name, body, log_t)

    # --- other messages -----------------------------------------------------------------------

    def properties(self, sample: PropertySample) -> None:
        """A /properties message (Foxglove formats only)."""
        schema = self._json_schema(PROPERTIES_SCHEMA_NAME, json_schema_bytes(PROPERTIES_SCHEMA))
        self.raw(PROPERTIES_TOPIC, schema, "json", sample.to_json(), sample.t_ns)

    def action(self, label: ActionLabel) -> None:
        """An /actions message (Foxglove formats only)."""
        schema = self._json_schema(ACTIONS_SCHEMA_NAME, json_schema_bytes(ACTIONS_SCHEMA))
        self.raw(ACTIONS_TOPIC, schema, "json", label.to_json(), label.start_ns)

    def raw(self, topic: str, schema_id: int, encoding: str, data: bytes, log_time: int) -> None:
        """Any message, on a channel of ``schema_id`` (see :meth:`schema`)."""
        channel = self._channels.get(topic)
        if channel is None:
            channel = self._mcap.register_channel(
                topic=topic, message_encoding=encoding, schema_id=schema_id
            )
            self._channels[topic] = channel
        self._mcap.add_message(
            channel_id=channel, log_time=log_time, publish_time=log_time, data=data
        )

    def schema(self, name: str, encoding: str, data: bytes) -> int:
        """Register any schema (Foxglove formats only); its id."""
        key = f"{encoding}:{name}"
        if key not in self._schemas:
            self._schemas[key] = self._mcap.register_schema(name=name, encoding=encoding, data=data)
        return int(self._schemas[key])

    def foxglove(self, topic: str, name: str, body: Any, log_time: int) -> None:
        """Any Foxglove message ``name`` (a protobuf message, or a JSON value) on ``topic``."""
        self._foxglove(topic, name, body, log_time)

    def _json_schema(self, name: str, data: bytes) -> int:
        return self.schema(name, "jsonschema", data)

    def _foxglove(self, topic: str, name: str, body: Any, log_time: int) -> None:
        if self.fmt == "json":
            schema = self._json_schema(name, json.dumps(JSON_SCHEMAS[name]).encode())
            self.raw(topic, schema, "json", json.dumps(body).encode(), log_time)
            return
        key = f"protobuf:{name}"
        if key not in self._schemas:
            self._schemas[key] = register_schema(self._mcap, _PROTOBUF_CLASSES[name])
        self.raw(topic, self._schemas[key], "protobuf", body.SerializeToString(), log_time)

    def _ros2(self, topic: str, name: str, definition: str, msg: Any, log_time: int) -> None:
        if name not in self._schemas:
            self._schemas[name] = self._ros.register_msgdef(name, definition)
        self._ros.write_message(topic, self._schemas[name], msg, log_time=log_time)


# --- a reference scene -------------------------------------------------------------------------


def quat_about(axis: Vec, angle: float) -> Quat:
    """The unit quaternion of a rotation by ``angle`` radians about the unit vector ``axis``."""
    s = math.sin(angle / 2)
    return (axis[0] * s, axis[1] * s, axis[2] * s, math.cos(angle / 2))


def reference_poses(
    n_frames: int = 20, rate_hz: float = 10.0
) -> dict[str, list[tuple[int, Vec, Quat]]]:
    """World poses of the scene's two blocks and the gripper: moving and turning, ``rate_hz``."""
    out: dict[str, list[tuple[int, Vec, Quat]]] = {"block0": [], "block1": [], "gripper": []}
    axis = (0.0, 0.6, 0.8)
    for k in range(n_frames):
        t = round(k * SECOND / rate_hz)
        a = 0.1 * k
        out["block0"].append((t, (0.5 + 0.01 * k, -0.1, 0.02), quat_about((0, 0, 1), a)))
        out["block1"].append((t, (0.4, 0.2 - 0.005 * k, 0.025 + 0.001 * k), quat_about(axis, -a)))
        out["gripper"].append((t, (0.45, 0.0, 0.3 - 0.01 * k), quat_about((1, 0, 0), math.pi)))
    return out


def expected_table(poses: Mapping[str, Sequence[tuple[int, Vec, Quat]]]) -> pl.DataFrame:
    """The pose table ``read_log`` should give for world poses ``poses``."""
    rows = [(t, f, *p, *q) for f, samples in poses.items() for t, p, q in samples]
    return pl.DataFrame(rows, schema=POSE_SCHEMA, orient="row").sort("frame", "t_ns")


MessageKind = Literal["transforms", "transform", "pose", "poses"]
KINDS: tuple[tuple[Format, MessageKind], ...] = (
    ("protobuf", "transforms"),
    ("protobuf", "transform"),
    ("protobuf", "pose"),
    ("protobuf", "poses"),
    ("json", "transforms"),
    ("json", "transform"),
    ("json", "pose"),
    ("json", "poses"),
    ("ros2", "transforms"),
    ("ros2", "pose"),
)
"""Every (format, message kind) a log can carry poses in."""


def write_reference(
    path: Path,
    fmt: Format,
    kind: MessageKind = "transforms",
    n_frames: int = 20,
    chunked: bool = True,
) -> tuple[Path, dict[str, list[tuple[int, Vec, Quat]]]]:
    """The reference scene written as ``kind`` messages in ``fmt``: FrameTransforms /
    TFMessage on /tf, one FrameTransform per object, PoseInFrame / PoseStamped on one topic
    per object (``/tracker/<name>``), or one PosesInFrame on ``/tracker/objects``.
    For ``poses``, frame names must be set with ``ReaderConfig(frame_names=...)``."""
    poses = reference_poses(n_frames)
    frames = list(poses)
    with LogWriter(path, fmt, chunked=chunked) as w:
        for k in range(n_frames):
            t = poses[frames[0]][k][0]
            samples = {f: poses[f][k] for f in frames}
            if kind in ("transforms", "transform"):
                items = [("world", f, p, q) for f, (_, p, q) in samples.items()]
                w.transforms("/tf", t, items, single=kind == "transform")
            elif kind == "pose":
                for f, (_, p, q) in samples.items():
                    w.poses(f"/tracker/{f}", t, "world", [(p, q)])
            else:
                w.poses(
                    "/tracker/objects",
                    t,
                    "world",
                    [(p, q) for _, p, q in samples.values()],
                    many=True,
                )
    return path, poses
