"""A log written into every ROS container with the ecosystem's own writers, not dominfer's.

:func:`write_container` takes what an :class:`~dominfer.ingest.tables.IngestedLog` holds (world
poses, properties, labels, joint states, the scene) and writes it as a robot's recorder would:

- ``ros1-bag``: a ROS 1 bag (``rosbags.rosbag1.Writer``, ROS 1 Noetic's definitions), optionally
  split into several bags as ``rosbag record --split`` does, optionally compressed (bz2, lz4);
- ``rosbag2-sqlite3`` / ``rosbag2-mcap``: a rosbag2 folder (``rosbags.rosbag2.Writer``, ROS 2
  Humble's definitions) with SQLite or MCAP storage;
- ``ros1-mcap``: an MCAP file of ROS 1 messages (``mcap_ros1.writer.Writer``, its genpy classes
  generated from the same Noetic definitions).

Poses go on ``/tf`` as ``tf2_msgs/TFMessage`` (one per time, as the log has them), frames posed
once on the latched ``/tf_static``; with ``camera`` (the camera's world pose) the moving frames
are written in the camera's frame under a ``world → camera`` static transform, as a tracker
publishes them. Properties and labels are dominfer's JSON in ``std_msgs/String`` on
``/properties`` and ``/actions``; joints a ``sensor_msgs/JointState`` on ``/joint_states``. The
scene goes where the container has room for it: rosbag2's ``custom_data`` and the MCAP
metadata record (a ROS 1 bag has none: read it with ``ReaderConfig(scene=...)``).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np
import polars as pl

from dominfer.ingest.read.transforms import compose, rotate
from dominfer.ingest.tables import IngestedLog
from dominfer.log_format import (
    ACTIONS_TOPIC,
    PROPERTIES_TOPIC,
    SCENE_METADATA,
    TF_STATIC_TOPIC,
    TF_TOPIC,
    WORLD_FRAME,
    PropertySample,
    SceneInfo,
)
from dominfer.logic.geometry import Pose

Container = Literal["ros1-bag", "rosbag2-sqlite3", "rosbag2-mcap", "ros1-mcap"]
CONTAINERS: tuple[Container, ...] = ("ros1-bag", "rosbag2-sqlite3", "rosbag2-mcap", "ros1-mcap")
JOINT_TOPIC = "/joint_states"
CAMERA = "camera"
SECOND = 1_000_000_000

Transform = tuple[str, str, tuple[float, ...], tuple[float, ...]]  # parent, child, xyz, xyzw
TYPES = {
    TF_TOPIC: "tf2_msgs/msg/TFMessage",
    TF_STATIC_TOPIC: "tf2_msgs/msg/TFMessage",
    PROPERTIES_TOPIC: "std_msgs/msg/String",
    ACTIONS_TOPIC: "std_msgs/msg/String",
    JOINT_TOPIC: "sensor_msgs/msg/JointState",
}
POSE_ARRAY = "geometry_msgs/msg/PoseArray"


@dataclass
class Content:
    """What a log holds, message by message: ``(log time, topic, value)`` in time order.

    A value is what a topic's type (:data:`TYPES`, or ``types``) needs: a TFMessage's list of
    :data:`Transform`, a JointState's ``(names, positions)``, a String's text, a PoseArray's
    ``(frame_id, [(position, quaternion), …])`` (not in ``ros1-mcap``).
    """

    messages: list[tuple[int, str, Any]] = field(default_factory=list)
    scene: SceneInfo | None = None
    types: dict[str, str] = field(default_factory=dict)  # topic → type, beside TYPES

    def type_of(self, topic: str) -> str:
        """The message type of ``topic``: a TFMessage where nothing else says."""
        return self.types.get(topic) or TYPES.get(topic, TYPES[TF_TOPIC])


def content_of(
    log: IngestedLog,
    camera: Pose | None = None,
    *,
    joints: pl.DataFrame | None = None,
    leave_out: frozenset[str] = frozenset(),
) -> Content:
    """The messages a recorder of ``log`` writes (see the module docstring), without the frames
    ``leave_out`` (fixtures that a scene file places, a camera given as ``camera``)."""
    poses = log.poses.filter(~pl.col("frame").is_in(list(leave_out)))
    counts = poses.group_by("frame").len()
    once = set(counts.filter(pl.col("len") == 1).get_column("frame").to_list())
    start = log.start_ns
    static: list[Transform] = []
    if camera is not None:
        static.append((WORLD_FRAME, CAMERA, tuple(camera[0]), tuple(camera[1])))
    ticks: dict[int, list[Transform]] = {}
    for row in poses.sort("t_ns", "frame").iter_rows(named=True):
        position = (row["x"], row["y"], row["z"])
        quaternion = (row["qx"], row["qy"], row["qz"], row["qw"])
        if row["frame"] in once:
            static.append((WORLD_FRAME, row["frame"], position, quaternion))
            continue
        parent = WORLD_FRAME
        if camera is not None:
            parent = CAMERA
            position, quaternion = _in_frame(camera, position, quaternion)
        ticks.setdefault(row["t_ns"], []).append((parent, row["frame"], position, quaternion))
    messages: list[tuple[int, str, Any]] = [(start, TF_STATIC_TOPIC, static)]
    messages += [(t, TF_TOPIC, items) for t, items in ticks.items()]
    properties: dict[int, dict[str, dict[str, float]]] = {}
    for row in log.properties.iter_rows(named=True):
        values = properties.setdefault(row["t_ns"], {}).setdefault(row["object"], {})
        values[row["property"]] = row["value"]
    messages += [
        (t, PROPERTIES_TOPIC, PropertySample(t, v).to_json().decode())
        for t, v in properties.items()
    ]
    messages += [(a.start_ns, ACTIONS_TOPIC, a.to_json().decode()) for a in log.actions]
    if joints is not None:
        for (t,), rows in joints.sort("t_ns", "joint").group_by("t_ns", maintain_order=True):
            names = rows.get_column("joint").to_list()
            positions = rows.get_column("position").to_list()
            messages.append((int(t), JOINT_TOPIC, (names, positions)))
    messages.sort(key=lambda m: m[0])  # stable: /tf_static first
    return Content(messages, log.scene)


def _in_frame(
    frame: Pose, position: tuple[float, ...], quaternion: tuple[float, ...]
) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """A world pose expressed in ``frame`` (a world pose): ``frame⁻¹ · pose``."""
    p, q = np.asarray(frame[0], float), np.asarray(frame[1], float)
    inverse_q = np.array([-q[0], -q[1], -q[2], q[3]])
    inverse_p = -rotate(inverse_q[None], p[None])[0]
    out_p, out_q = compose(
        inverse_p[None], inverse_q[None], np.asarray([position]), np.asarray([quaternion])
    )
    return tuple(out_p[0].tolist()), tuple(out_q[0].tolist())


def write_container(
    content: Content,
    container: Container,
    out: Path,
    *,
    parts: int = 1,
    compression: Literal["none", "bz2", "lz4"] = "none",
) -> list[Path]:
    """``content`` written as ``container`` at ``out`` (a file; a folder for rosbag2); the paths
    to read (several for a ROS 1 bag split into ``parts``)."""
    out.parent.mkdir(parents=True, exist_ok=True)
    if container == "ros1-bag":
        return _ros1_bags(content, out, parts, compression)
    if container == "ros1-mcap":
        _ros1_mcap(content, out)
        return [out]
    _rosbag2(content, out, "sqlite3" if container == "rosbag2-sqlite3" else "mcap")
    return [out]


# --- ROS 1 -------------------------------------------------------------------------------------


def ros1_typestore() -> Any:
    """ROS 1 Noetic's definitions, with tf2_msgs/TFMessage (which rosbags' store lacks)."""
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    store = get_typestore(Stores.ROS1_NOETIC)
    store.register(
        get_types_from_msg("geometry_msgs/TransformStamped[] transforms", TYPES[TF_TOPIC])
    )
    return store


def _message(types: Any, kind: str, value: Any, t_ns: int, seq: int, ros1: bool) -> Any:
    """A rosbags message object of type ``kind`` holding ``value`` (see :class:`Content`)."""
    if kind == TYPES[TF_TOPIC]:
        return types[kind]([_transform_stamped(types, item, t_ns, seq, ros1) for item in value])
    if kind == TYPES[JOINT_TOPIC]:
        names, positions = value
        empty = np.zeros(0, dtype=np.float64)
        header = _header(types, t_ns, "", seq, ros1)
        return types[kind](header, names, np.asarray(positions, dtype=np.float64), empty, empty)
    if kind == POSE_ARRAY:
        frame, poses = value
        return types[kind](
            _header(types, t_ns, frame, seq, ros1),
            [
                types["geometry_msgs/msg/Pose"](
                    types["geometry_msgs/msg/Point"](*p), types["geometry_msgs/msg/Quaternion"](*q)
                )
                for p, q in poses
            ],
        )
    return types[kind](value)


def _header(types: Any, t_ns: int, frame: str, seq: int, ros1: bool) -> Any:
    stamp = types["builtin_interfaces/msg/Time"](t_ns // SECOND, t_ns % SECOND)
    header = types["std_msgs/msg/Header"]
    return header(seq, stamp, frame) if ros1 else header(stamp, frame)


def _transform_stamped(types: Any, item: Transform, t_ns: int, seq: int, ros1: bool) -> Any:
    parent, child, position, quaternion = item
    transform = types["geometry_msgs/msg/Transform"](
        types["geometry_msgs/msg/Vector3"](*position),
        types["geometry_msgs/msg/Quaternion"](*quaternion),
    )
    return types["geometry_msgs/msg/TransformStamped"](
        _header(types, t_ns, parent, seq, ros1), child, transform
    )


def _ros1_bags(
    content: Content, out: Path, parts: int, compression: Literal["none", "bz2", "lz4"]
) -> list[Path]:
    from rosbags.rosbag1 import Writer

    store = ros1_typestore()
    messages = content.messages
    cuts = np.linspace(0, len(messages), parts + 1).round().astype(int)
    paths = []
    for part in range(parts):
        path = out if parts == 1 else out.with_name(f"{out.stem}_{part}{out.suffix}")
        writer = Writer(path)
        if compression != "none":
            writer.set_compression(getattr(Writer.CompressionFormat, compression.upper()))
        writer.chunk_threshold = 64 * 1024  # several chunks, as a real recording has
        with writer:
            connections: dict[str, Any] = {}
            for seq, (t, topic, value) in enumerate(messages[cuts[part] : cuts[part + 1]]):
                kind = content.type_of(topic)
                if topic not in connections:
                    latched = 1 if topic == TF_STATIC_TOPIC else None
                    connections[topic] = writer.add_connection(
                        topic, kind, typestore=store, callerid="/recorder", latching=latched
                    )
                msg = _message(store.types, kind, value, t, seq, ros1=True)
                writer.write(connections[topic], t, store.serialize_ros1(msg, kind))
        paths.append(path)
    return paths


def _ros1_mcap(content: Content, out: Path) -> None:
    from mcap_ros1._vendor.genpy import dynamic  # mcap-ros1-support's own message classes
    from mcap_ros1._vendor.genpy.rostime import Time
    from mcap_ros1.writer import Writer

    store = ros1_typestore()
    classes: dict[str, Any] = {}
    for kind in {content.type_of(topic) for _, topic, _ in content.messages}:
        text, _ = store.generate_msgdef(kind)
        classes.update(dynamic.generate_dynamic(kind.replace("/msg/", "/"), text))

    def header(t_ns: int, frame: str, seq: int) -> Any:
        stamp = Time(t_ns // SECOND, t_ns % SECOND)
        return classes["std_msgs/Header"](seq=seq, stamp=stamp, frame_id=frame)

    with out.open("wb") as stream, Writer(stream) as writer:
        if content.scene is not None:
            writer.add_metadata(SCENE_METADATA, content.scene.to_metadata())
        for seq, (t, topic, value) in enumerate(content.messages):
            if content.type_of(topic) == TYPES[TF_TOPIC]:
                msg = classes["tf2_msgs/TFMessage"](
                    transforms=[
                        classes["geometry_msgs/TransformStamped"](
                            header=header(t, parent, seq),
                            child_frame_id=child,
                            transform=classes["geometry_msgs/Transform"](
                                translation=classes["geometry_msgs/Vector3"](*position),
                                rotation=classes["geometry_msgs/Quaternion"](*quaternion),
                            ),
                        )
                        for parent, child, position, quaternion in value
                    ]
                )
            elif content.type_of(topic) == TYPES[JOINT_TOPIC]:
                names, positions = value
                msg = classes["sensor_msgs/JointState"](
                    header=header(t, "", seq), name=names, position=positions
                )
            else:
                msg = classes["std_msgs/String"](data=value)
            writer.write_message(topic, msg, log_time=t, publish_time=t, sequence=seq)


# --- rosbag2 -----------------------------------------------------------------------------------


def _rosbag2(content: Content, out: Path, storage: Literal["sqlite3", "mcap"]) -> None:
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS2_HUMBLE)
    types = store.types
    plugin = StoragePlugin.SQLITE3 if storage == "sqlite3" else StoragePlugin.MCAP
    writer = Writer(out, version=9, storage_plugin=plugin)
    if content.scene is not None:
        for key, value in content.scene.to_metadata().items():
            writer.set_custom_data(f"{SCENE_METADATA}.{key}", value)
    with writer:
        connections: dict[str, Any] = {}
        for t, topic, value in content.messages:
            kind = content.type_of(topic)
            if topic not in connections:
                connections[topic] = writer.add_connection(topic, kind, typestore=store)
            msg = _message(types, kind, value, t, 0, ros1=False)
            writer.write(connections[topic], t, store.serialize_cdr(msg, kind))


def written(paths: Sequence[Path]) -> str | Path | list[Path]:
    """What :func:`~dominfer.ingest.read.mcap_reader.read_log` is given for ``paths``."""
    return paths[0] if len(paths) == 1 else list(paths)


def ros1_message_bytes(topic: str, value: Any, t_ns: int = SECOND, seq: int = 0) -> bytes:
    """One message of ``topic`` (see :class:`Content`) in ROS 1's serialization, by rosbags."""
    store = ros1_typestore()
    kind = Content().type_of(topic)
    return bytes(store.serialize_ros1(_message(store.types, kind, value, t_ns, seq, True), kind))
