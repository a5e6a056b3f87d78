"""Write a recording as an MCAP file in the dominfer log format (see :mod:`dominfer.log_format`).

:class:`LogWriter` is shared by every stage that writes logs: the simulator's recorder
(:class:`dominfer.sim.recorder.McapRecorder`) and the capture of human demonstrations
(:class:`dominfer.ingest.capture.writer.CaptureWriter`). Each subclass names the error of its
stage in :attr:`LogWriter.error`.
"""

from __future__ import annotations

import importlib.util
from collections.abc import Iterable, Mapping
from contextlib import ExitStack
from numbers import Integral
from pathlib import Path
from types import TracebackType
from typing import IO, Any, ClassVar, Literal, Self

from dominfer import __version__
from dominfer.atomic import atomic_path
from dominfer.errors import DominferError, IngestError
from dominfer.log_format import (
    ACTIONS_SCHEMA,
    ACTIONS_SCHEMA_NAME,
    ACTIONS_TOPIC,
    CDR_ENCODING,
    GRIPPER_FRAME,
    JOINT_STATES_TOPIC,
    JSON_ENCODING,
    JSONSCHEMA_ENCODING,
    PROPERTIES_SCHEMA,
    PROPERTIES_SCHEMA_NAME,
    PROPERTIES_TOPIC,
    PROTOBUF_ENCODING,
    RECORDING_METADATA,
    ROBOT_DESCRIPTION_TOPIC,
    ROS2_JOINT_STATE,
    ROS2_JOINT_STATE_DEFINITION,
    ROS2_STRING,
    ROS2_STRING_DEFINITION,
    ROS2MSG_ENCODING,
    SCENE_METADATA,
    TF_STATIC_TOPIC,
    TF_TOPIC,
    WORLD_FRAME,
    ActionLabel,
    JointState,
    PoseLike,
    PropertySample,
    RobotDescription,
    SceneInfo,
    encode_ros2_string,
    frame_transforms_bytes,
    json_schema_bytes,
)

Compression = Literal["zstd", "lz4", "none"]


def best_compression() -> Compression:
    """The chunk compression to use: zstd if installed, else lz4, else none."""
    candidates: tuple[tuple[Compression, str], ...] = (("zstd", "zstandard"), ("lz4", "lz4"))
    for name, module in candidates:
        if importlib.util.find_spec(module) is not None:
            return name
    return "none"


class LogWriter:
    """Writes one recording into an MCAP file, atomically, as a context manager.

    ``with LogWriter(path, scene) as rec: rec.write_poses(...)`` writes to a temporary file
    beside ``path`` and moves it onto ``path`` only when the block ends without an exception, so
    a failed recording leaves nothing new behind and an older file at ``path`` survives.

    Arguments: ``path`` the target file; ``scene`` stored as the ``dominfer.scene`` metadata
    record; ``profile`` the MCAP header profile (empty: a custom format); ``application_id`` and
    ``recording_id`` stored in the ``dominfer.recording`` record for Rerun (no recording id by
    default, so equal rollouts give byte-equal files); ``metadata`` further named string-map
    records (e.g. the simulator's settings); ``compression`` of the chunks, by default the best
    installed; ``chunk_size`` bytes of messages per chunk.

    Timestamps are integer nanoseconds and must not go backwards on any one topic; a message's
    log time and publish time are its sample time (an action label's is its start).
    """

    error: ClassVar[type[DominferError]] = DominferError  # what a subclass's stage raises

    def __init__(
        self,
        path: str | Path,
        scene: SceneInfo,
        *,
        profile: str = "",
        application_id: str = "dominfer",
        recording_id: str | None = None,
        metadata: Mapping[str, Mapping[str, str]] | None = None,
        compression: Compression | None = None,
        chunk_size: int = 1024 * 1024,
    ) -> None:
        if not isinstance(scene, SceneInfo):
            raise self.error(f"scene must be a SceneInfo, got {type(scene).__name__}")
        self.path = Path(path)
        self.scene = scene
        self.profile = profile
        self.application_id = application_id
        self.recording_id = recording_id
        self.compression: Compression = best_compression() if compression is None else compression
        if self.compression not in ("zstd", "lz4", "none"):
            raise self.error(f"unknown compression {compression!r} (known: zstd, lz4, none)")
        if chunk_size <= 0:
            raise self.error(f"chunk_size must be positive, got {chunk_size}")
        self.chunk_size = chunk_size
        if not isinstance(application_id, str) or not application_id:
            raise self.error(f"application_id must be a non-empty string, got {application_id!r}")
        if recording_id is not None and (not isinstance(recording_id, str) or not recording_id):
            raise self.error(f"recording_id must be a non-empty string, got {recording_id!r}")
        self._metadata = {name: dict(record) for name, record in (metadata or {}).items()}
        for name, record in self._metadata.items():
            if name in (SCENE_METADATA, RECORDING_METADATA):
                raise self.error(f"metadata record {name!r} is written by the recorder itself")
            if not all(isinstance(k, str) and isinstance(v, str) for k, v in record.items()):
                raise self.error(f"metadata record {name!r} must map strings to strings")
        self._frames = frozenset(scene.names) | {GRIPPER_FRAME}
        self._writer: Any = None
        self._stack: ExitStack | None = None
        self._channels: dict[str, int] = {}
        self._schemas: dict[str, int] = {}
        self._last_time: dict[str, int] = {}
        self._counts: dict[str, int] = {}

    # --- lifetime ----------------------------------------------------------------------------

    def __enter__(self) -> Self:
        if self._stack is not None:
            raise self.error(f"recorder for {self.path} is already open; use it in one `with`")
        from mcap.writer import CompressionType, Writer

        kinds = {
            "zstd": CompressionType.ZSTD,
            "lz4": CompressionType.LZ4,
            "none": CompressionType.NONE,
        }
        stack = ExitStack()
        try:
            tmp = stack.enter_context(atomic_path(self.path))
            stream: IO[bytes] = stack.enter_context(tmp.open("wb"))
            writer = Writer(stream, chunk_size=self.chunk_size, compression=kinds[self.compression])
            writer.start(profile=self.profile, library=f"dominfer/{__version__}")
            writer.add_metadata(SCENE_METADATA, self.scene.to_metadata())
            recording = {"application_id": self.application_id}
            if self.recording_id is not None:
                recording["recording_id"] = self.recording_id
            writer.add_metadata(RECORDING_METADATA, recording)
            for name, record in self._metadata.items():
                writer.add_metadata(name, record)
        except BaseException as failure:  # the exception makes atomic_path drop the file
            stack.__exit__(type(failure), failure, failure.__traceback__)
            raise
        self._stack = stack
        self._writer = writer
        self._channels, self._schemas, self._last_time, self._counts = {}, {}, {}, {}
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        stack, writer = self._stack, self._writer
        self._stack = self._writer = None
        if stack is None:
            return
        if exc is None:
            try:
                writer.finish()
            except BaseException as failure:
                stack.__exit__(type(failure), failure, failure.__traceback__)
                raise
        # closes the file, then moves it onto the target, or removes it if the body raised
        stack.__exit__(exc_type, exc, tb)

    @property
    def counts(self) -> Mapping[str, int]:
        """Messages written so far, per topic."""
        return dict(self._counts)

    @property
    def message_count(self) -> int:
        """Messages written so far, all topics together."""
        return sum(self._counts.values())

    # --- messages ----------------------------------------------------------------------------

    def write_poses(
        self, t_ns: int, poses: Mapping[str, PoseLike], parent: str = WORLD_FRAME
    ) -> None:
        """One ``/tf`` message: the poses of the objects in ``poses`` in frame ``parent`` (the
        world, or a camera whose own pose is on ``/tf_static``).

        ``poses`` maps a scene object name or ``gripper`` to (position xyz, quaternion xyzw).
        """
        unknown = sorted(set(poses) - self._frames)
        if unknown:
            known = ", ".join(sorted(self._frames))
            raise self.error(
                f"{TF_TOPIC}: pose for unknown frame(s) {', '.join(map(repr, unknown))} at "
                f"{t_ns} ns (known: {known})"
            )
        if not poses:
            raise self.error(f"{TF_TOPIC}: no poses to write at {t_ns} ns")
        self._write_transforms(TF_TOPIC, t_ns, [(parent, c, pose) for c, pose in poses.items()])

    def write_static_transform(
        self, t_ns: int, child: str, pose: PoseLike, *, parent: str = WORLD_FRAME
    ) -> None:
        """One ``/tf_static`` message: the fixed pose of frame ``child`` in frame ``parent``."""
        self._write_transforms(TF_STATIC_TOPIC, t_ns, [(parent, child, pose)])

    def write_properties(self, sample: PropertySample) -> None:
        """One ``/properties`` message at ``sample.t_ns``."""
        if not isinstance(sample, PropertySample):
            raise self.error(f"{PROPERTIES_TOPIC}: expected a PropertySample, got {sample!r}")
        unknown = sorted(set(sample.values) - self._frames)
        if unknown:
            known = ", ".join(sorted(self._frames))
            raise self.error(
                f"{PROPERTIES_TOPIC}: properties of unknown object(s) "
                f"{', '.join(map(repr, unknown))} at {sample.t_ns} ns (known: {known})"
            )
        self._write_json(
            PROPERTIES_TOPIC,
            PROPERTIES_SCHEMA_NAME,
            PROPERTIES_SCHEMA,
            sample.t_ns,
            sample.to_json(),
        )

    def write_action(self, label: ActionLabel) -> None:
        """One ``/actions`` message, logged at ``label.start_ns``."""
        if not isinstance(label, ActionLabel):
            raise self.error(f"{ACTIONS_TOPIC}: expected an ActionLabel, got {label!r}")
        self._write_json(
            ACTIONS_TOPIC, ACTIONS_SCHEMA_NAME, ACTIONS_SCHEMA, label.start_ns, label.to_json()
        )

    def write_joint_state(self, state: JointState) -> None:
        """One ``/joint_states`` message at ``state.t_ns``: ROS 2 ``sensor_msgs/msg/JointState``
        in CDR."""
        if not isinstance(state, JointState):
            raise self.error(f"{JOINT_STATES_TOPIC}: expected a JointState, got {state!r}")
        self._write_cdr(
            JOINT_STATES_TOPIC,
            ROS2_JOINT_STATE,
            ROS2_JOINT_STATE_DEFINITION,
            state.t_ns,
            state.to_cdr(),
        )

    def write_link_transforms(
        self, t_ns: int, transforms: Iterable[tuple[str, str, PoseLike]], *, static: bool = False
    ) -> None:
        """One ``/tf`` message (``static``: ``/tf_static``) of a robot's links: each
        ``(parent, child, pose)`` the pose of a link in its parent link's frame, the root link's
        in ``world``. A link may not take the name of a scene object, the gripper or the world.
        """
        topic = TF_STATIC_TOPIC if static else TF_TOPIC
        transforms = list(transforms)
        if not transforms:
            raise self.error(f"{topic}: no link transforms to write at {t_ns} ns")
        taken = sorted({child for _, child, _ in transforms} & (self._frames | {WORLD_FRAME}))
        if taken:
            raise self.error(
                f"{topic}: link(s) {', '.join(map(repr, taken))} at {t_ns} ns take the name of "
                "a scene object or a reserved frame; rename them"
            )
        self._write_transforms(topic, t_ns, transforms)

    def write_robot_description(self, description: RobotDescription, t_ns: int) -> None:
        """The robot's URDF as one ``/robot_description`` message at ``t_ns`` (ROS 2
        ``std_msgs/msg/String`` in CDR), and its package (the URDF and its meshes) as
        attachments."""
        if not isinstance(description, RobotDescription):
            raise self.error(f"expected a RobotDescription, got {description!r}")
        self._write_cdr(
            ROBOT_DESCRIPTION_TOPIC,
            ROS2_STRING,
            ROS2_STRING_DEFINITION,
            t_ns,
            encode_ros2_string(description.urdf),
        )
        for name, media_type, data in description.attachments():
            self.write_attachment(name, data, media_type=media_type)

    def write_protobuf(self, topic: str, t_ns: int, message: Any) -> None:
        """One protobuf message (a Foxglove schema such as ``CompressedImage``) on ``topic``."""
        self._write_serialized(topic, t_ns, type(message), message.SerializeToString())

    def write_attachment(
        self, name: str, data: bytes, *, media_type: str = "application/octet-stream"
    ) -> None:
        """Attach a file (a mesh, a URDF) to the recording under ``name``."""
        writer = self._open_writer(f"attachment {name!r}")
        writer.add_attachment(
            create_time=0, log_time=0, name=name, media_type=media_type, data=data
        )

    # --- internals ---------------------------------------------------------------------------

    def _open_writer(self, what: str) -> Any:
        if self._writer is None:
            raise self.error(
                f"cannot write {what}: the recorder for {self.path} is not open "
                "(use it as `with {type(self).__name__}(path, scene) as rec:`)"
            )
        return self._writer

    def _check_time(self, topic: str, t_ns: int) -> int:
        """``t_ns`` as an int, unless it goes back in time on ``topic``."""
        given: object = t_ns  # numpy integers are fine, floats and bools are not
        if isinstance(given, bool) or not isinstance(given, Integral):
            raise self.error(f"{topic}: timestamp must be integer nanoseconds, got {given!r}")
        t = int(given)
        if t < 0:
            raise self.error(f"{topic}: timestamp {t} ns is negative")
        last = self._last_time.get(topic)
        if last is not None and t < last:
            raise self.error(
                f"{topic}: timestamp {t} ns is before the previous one on this topic, {last} ns "
                f"({self.path}); time must not go backwards on a topic"
            )
        return t

    def _channel(self, topic: str, encoding: str, schema_id: int) -> int:
        channel = self._channels.get(topic)
        if channel is None:
            channel = self._writer.register_channel(
                topic=topic, message_encoding=encoding, schema_id=schema_id
            )
            self._channels[topic] = channel
        return channel

    def _add(self, topic: str, channel: int, t_ns: int, data: bytes) -> None:
        count = self._counts.get(topic, 0)
        self._writer.add_message(
            channel_id=channel, log_time=t_ns, publish_time=t_ns, data=data, sequence=count
        )
        self._counts[topic] = count + 1
        self._last_time[topic] = t_ns

    def _write_serialized(self, topic: str, t_ns: int, message_type: Any, data: bytes) -> None:
        """One protobuf message of ``message_type``, serialized as ``data``."""
        writer = self._open_writer(f"{topic} message")
        t = self._check_time(topic, t_ns)
        name = message_type.DESCRIPTOR.full_name
        schema = self._schemas.get(name)
        if schema is None:
            from mcap_protobuf.schema import register_schema

            schema = self._schemas[name] = register_schema(writer, message_type)
        self._add(topic, self._channel(topic, PROTOBUF_ENCODING, schema), t, data)

    def _write_transforms(
        self, topic: str, t_ns: int, transforms: Iterable[tuple[str, str, PoseLike]]
    ) -> None:
        """One ``foxglove.FrameTransforms`` message, serialized by the format's own encoder
        (the same bytes as the protobuf library's, in half the time)."""
        from foxglove_schemas_protobuf.FrameTransforms_pb2 import FrameTransforms

        self._open_writer(f"{topic} message")
        t = self._check_time(topic, t_ns)
        try:
            data = frame_transforms_bytes(t, transforms)
        except IngestError as exc:  # the format's check of a value the writer was given
            raise self.error(f"{topic}: {exc}") from exc
        self._write_serialized(topic, t, FrameTransforms, data)

    def _write_cdr(
        self, topic: str, schema_name: str, definition: str, t_ns: int, data: bytes
    ) -> None:
        writer = self._open_writer(f"{topic} message")
        t = self._check_time(topic, t_ns)
        schema_id = self._schemas.get(schema_name)
        if schema_id is None:
            schema_id = writer.register_schema(
                name=schema_name, encoding=ROS2MSG_ENCODING, data=definition.encode("utf-8")
            )
            self._schemas[schema_name] = schema_id
        self._add(topic, self._channel(topic, CDR_ENCODING, schema_id), t, data)

    def _write_json(
        self, topic: str, schema_name: str, schema: Mapping[str, Any], t_ns: int, data: bytes
    ) -> None:
        writer = self._open_writer(f"{topic} message")
        t = self._check_time(topic, t_ns)
        schema_id = self._schemas.get(schema_name)
        if schema_id is None:
            schema_id = writer.register_schema(
                name=schema_name, encoding=JSONSCHEMA_ENCODING, data=json_schema_bytes(schema)
            )
            self._schemas[schema_name] = schema_id
        self._add(topic, self._channel(topic, JSON_ENCODING, schema_id), t, data)
