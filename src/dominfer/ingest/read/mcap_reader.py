"""Read a robot log, of any container, into an :class:`~dominfer.ingest.tables.IngestedLog`.

:func:`read_log` is the one entry for every container (:mod:`dominfer.ingest.read.containers`:
MCAP, ROS 1 bags, rosbag2 folders and ``.db3`` files, found by their content): each container's
records (:mod:`~dominfer.ingest.read.mcap_records`, :mod:`~dominfer.ingest.read.rosbag1`,
:mod:`~dominfer.ingest.read.rosbag2`) reach the same handlers here, the same transform tree,
checks and tables. It gives the poses of every frame in the world frame, the continuous
properties, the joint states, the action labels (when the log has them), the scene, what was
repaired on the way, and what was read (container, files, encodings).

Accepted pose messages, on the topics of :class:`ReaderConfig` and on any other topic whose
schema is one of them:

- Foxglove ``foxglove.FrameTransforms``, ``FrameTransform``, ``PoseInFrame`` and
  ``PosesInFrame``, in protobuf or JSON (:mod:`dominfer.ingest.read.foxglove`);
- ROS ``tf2_msgs/TFMessage``, ``geometry_msgs/TransformStamped``, ``PoseStamped``,
  ``PoseWithCovarianceStamped`` and ``PoseArray``, in ROS 1's serialization or ROS 2's CDR
  (:mod:`dominfer.ingest.read.ros`).

Every topic of ``sensor_msgs/JointState`` fills the joint table. Properties and labels are
dominfer's JSON, as JSON messages or as the text of a ROS ``std_msgs/String``.

Each sample is stamped with the message's own timestamp (the log time when that is zero) and
chained up the transform tree to the world frame (:mod:`dominfer.ingest.read.transforms`).

Bad input stops with an :class:`~dominfer.errors.IngestError` naming the file, the topic, the
frame and the time, and saying what to do; where the data can still be used it is repaired and
reported as an :class:`~dominfer.ingest.tables.IngestWarning` (see
:mod:`dominfer.ingest.read.pose_checks`). A file that is no log, or damaged inside, is an error. A
file cut short (a recording that crashed: an MCAP file without its closing magic, a bag without
its index) is read as far as it is intact, with a warning saying where it ends, unless
``ReaderConfig(truncated="error")``. An intact file is read through its index; one whose index
is damaged is read from the start, with a warning (``IngestedLog.read_method`` says which).
What one log may make the reader allocate is bounded by ``ReaderConfig.max_chunk_bytes`` and
``max_samples``, and stamps must lie between 1970 and 2262 (int64 nanoseconds). Nothing is ever
written.
"""

from __future__ import annotations

import math
import os
import re
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Any, Literal

import numpy as np
import polars as pl
from mcap.records import Channel, Metadata, Schema
from numpy.typing import NDArray

from dominfer.errors import IngestError
from dominfer.ingest.read import containers, foxglove, ros
from dominfer.ingest.read.mcap_records import MAX_TIME_NS, Messages, ScanLimits
from dominfer.ingest.read.places import Place
from dominfer.ingest.read.pose_checks import (
    check_fixed_poses,
    check_time_order,
    drop_nonfinite,
    frame_samples,
    gap_warnings,
    normalize_quaternions,
)
from dominfer.ingest.read.transforms import (
    ALWAYS,
    BatchDecoder,
    MessageError,
    PoseTrack,
    RawTransforms,
    TransformColumns,
    resolve_world,
)
from dominfer.ingest.tables import (
    JOINT_SCHEMA,
    POSE_SCHEMA,
    PROPERTY_SCHEMA,
    IngestedLog,
    IngestWarning,
)
from dominfer.log_format import (
    ACTIONS_SCHEMA_NAME,
    ACTIONS_TOPIC,
    GRIPPER_FRAME,
    PROPERTIES_SCHEMA_NAME,
    PROPERTIES_TOPIC,
    SCENE_METADATA,
    TF_STATIC_TOPIC,
    TF_TOPIC,
    WORLD_FRAME,
    ActionLabel,
    PropertySample,
    SceneInfo,
    as_pose,
)
from dominfer.logic.geometry import Pose, Vec3, rotation_matrices

ACCEPTED = (
    ", ".join(foxglove.SCHEMAS)
    + " (protobuf or json); "
    + ", ".join(t.replace("/msg/", "/") for t in ros.POSE_TYPES)
    + " (ros1 or cdr)"
)
"""The pose messages the reader accepts, in words."""
SCENE_HINT = (
    "pass a scene file with --scene (dominfer.ingest.scene.scene_file; in Python: "
    "ReaderConfig(scene=...), or reader_config(read_scene(FILE)))"
)
"""What to do about a log that does not say which objects it shows: the CLI option and the
Python field."""


@dataclass(frozen=True)
class ReaderConfig:
    """Where :func:`read_log` finds poses, properties and labels, and how strict it is."""

    # Topics read as poses, in any accepted format; those not in a file are skipped.
    pose_topics: tuple[str, ...] = (TF_TOPIC, TF_STATIC_TOPIC)
    # Also read every other topic whose schema is an accepted pose message.
    discover_pose_topics: bool = True
    # Pose topics whose transforms hold for all time, as ROS 2's /tf_static.
    static_topics: tuple[str, ...] = (TF_STATIC_TOPIC,)
    # Object name of each PoseInFrame / PoseStamped / PoseWithCovarianceStamped topic (default:
    # the topic's last path element); a tuple names a PosesInFrame / PoseArray topic's poses in
    # order (default: "<name>_<i>").
    frame_names: Mapping[str, str | tuple[str, ...]] = field(default_factory=dict)
    # Topic of the continuous properties (dominfer.PropertySample JSON).
    properties_topic: str = PROPERTIES_TOPIC
    # Topic of the action labels (dominfer.ActionLabel JSON).
    actions_topic: str = ACTIONS_TOPIC
    # The frame poses are given in; frames whose parents never lead to it are left out (warned).
    world_frame: str = WORLD_FRAME
    # The gripper's frame in the log; the pose and property tables call it "gripper".
    gripper_frame: str = GRIPPER_FRAME
    # A quaternion whose norm is off 1 by at most this is normalized (counted); beyond: error.
    quaternion_tolerance: float = 0.05
    # ... by at most this is normalized without a warning (float rounding in the recorder).
    quaternion_silent_tolerance: float = 1e-6
    # A frame missing for longer than this many seconds is warned about.
    max_gap_s: float = 1.0
    # A pose holding NaN or inf: "drop" the sample (counted) or stop with an "error".
    nonfinite: Literal["drop", "error"] = "drop"
    # A file cut short: "recover" what is intact (warned) or stop with an "error".
    truncated: Literal["recover", "error"] = "recover"
    # The scene, for logs without a dominfer.scene metadata record; it wins over the record.
    scene: SceneInfo | None = None
    # World poses of frames the log does not pose (a fixture no frame tracks: a scene file's
    # `pose`, see dominfer.ingest.scene.scene_file); a frame the log poses keeps the log's poses.
    fixed_poses: Mapping[str, Pose] = field(default_factory=dict)
    # The box centre in the frame of each object whose frame is elsewhere on it (a scene file's
    # `origin`): every pose of the frame, fixed ones too, is moved there. Not applied to a log
    # with a dominfer.scene record, whose poses are box centres already (warned).
    box_offsets: Mapping[str, Vec3] = field(default_factory=dict)
    # Largest chunk read, decompressed, in bytes; a chunk claiming more is refused before it is
    # decompressed (a damaged size field would otherwise allocate it).
    max_chunk_bytes: int = 1 << 30
    # Most transforms read from one log (one per frame per pose message); more is refused as
    # they are read. The default holds about 10 hours of 30 Hz poses of 100 frames.
    max_samples: int = 100_000_000

    def __post_init__(self) -> None:
        for name in ("pose_topics", "static_topics"):
            value: object = getattr(self, name)
            if isinstance(value, str) or not isinstance(value, tuple | list):
                raise _config(f"{name} must be a tuple of topic names, got {value!r}")
            for topic in value:
                _name(topic, name)
            object.__setattr__(self, name, tuple(value))
        for name in ("properties_topic", "actions_topic", "world_frame", "gripper_frame"):
            _name(getattr(self, name), name)
        special = {self.properties_topic, self.actions_topic}
        clash = sorted(special & set(self.pose_topics)) + (
            [self.actions_topic] if self.properties_topic == self.actions_topic else []
        )
        if clash:
            raise _config(f"topic(s) {', '.join(clash)} cannot serve two roles")
        if self.world_frame == self.gripper_frame:
            raise _config(f"world_frame and gripper_frame are both {self.world_frame!r}")
        if not isinstance(self.frame_names, Mapping):
            raise _config(f"frame_names must map topics to names, got {self.frame_names!r}")
        names: dict[str, str | tuple[str, ...]] = {}
        for topic, given in self.frame_names.items():
            _name(topic, "frame_names topic")
            if isinstance(given, str):
                names[topic] = _name(given, f"frame_names[{topic!r}]")
            elif isinstance(given, tuple | list) and given:
                names[topic] = tuple(_name(n, f"frame_names[{topic!r}]") for n in given)
            else:
                raise _config(f"frame_names[{topic!r}] must be a name or names, got {given!r}")
        object.__setattr__(self, "frame_names", MappingProxyType(names))
        tol, silent = self.quaternion_tolerance, self.quaternion_silent_tolerance
        if not (isinstance(tol, float | int) and 0 <= tol < 1):
            raise _config(f"quaternion_tolerance must lie in [0, 1), got {tol!r}")
        if not (isinstance(silent, float | int) and 0 <= silent <= tol):
            raise _config(
                f"quaternion_silent_tolerance must lie in [0, quaternion_tolerance], got {silent!r}"
            )
        gap = self.max_gap_s
        if not (isinstance(gap, float | int) and gap > 0 and math.isfinite(gap)):
            raise _config(f"max_gap_s must be a positive number of seconds, got {gap!r}")
        for name, known in (("nonfinite", ("drop", "error")), ("truncated", ("recover", "error"))):
            if getattr(self, name) not in known:
                raise _config(
                    f"{name} must be one of {', '.join(known)}, got {getattr(self, name)!r}"
                )
        if self.scene is not None and not isinstance(self.scene, SceneInfo):
            raise _config(f"scene must be a SceneInfo or None, got {type(self.scene).__name__}")
        if not isinstance(self.fixed_poses, Mapping):
            raise _config(f"fixed_poses must map frames to poses, got {self.fixed_poses!r}")
        fixed = {
            _name(frame, "fixed_poses frame"): as_pose(
                pose, f"ReaderConfig: fixed_poses[{frame!r}]"
            )
            for frame, pose in self.fixed_poses.items()
        }
        object.__setattr__(self, "fixed_poses", MappingProxyType(fixed))
        if not isinstance(self.box_offsets, Mapping):
            raise _config(f"box_offsets must map frames to offsets, got {self.box_offsets!r}")
        offsets: dict[str, Vec3] = {}
        for frame, offset in self.box_offsets.items():
            x, y, z = _offset(offset, f"box_offsets[{frame!r}]")
            offsets[_name(frame, "box_offsets frame")] = (x, y, z)
        object.__setattr__(self, "box_offsets", MappingProxyType(offsets))
        for name in ("max_chunk_bytes", "max_samples"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value <= 0:
                raise _config(f"{name} must be a positive integer, got {value!r}")

    def __hash__(self) -> int:
        maps = ("frame_names", "fixed_poses", "box_offsets")
        fields = [getattr(self, f) for f in self.__dataclass_fields__ if f not in maps]
        return hash((*fields, *(tuple(getattr(self, m).items()) for m in maps)))


_PROPERTY_HEAD = re.compile(rb'\{"t_ns":(0|[1-9][0-9]{0,18}),')  # as PropertySample writes it
_SEEN_PROPERTIES = 10_000  # distinct property payloads remembered


def _from_json(parse: Callable[[bytes, str], Any], data: bytes, here: Place, log_time: int) -> Any:
    """``parse(data, "message")``, its IngestError placed ``here`` at ``log_time``; JSON nested
    too deep, or a number too large for a float, is an IngestError too."""
    try:
        return parse(data, "message")
    except IngestError as exc:
        raise here.error(str(exc), log_time) from None
    except RecursionError:
        raise here.error("message: JSON nested too deeply to read", log_time) from None
    except (OverflowError, ValueError) as exc:  # numbers too large, or with too many digits
        raise here.error(f"message: a number is too large ({exc})", log_time) from None


def _time(t_ns: int, what: str, here: Place, log_time: int) -> int:
    """``t_ns`` if dominfer can hold it (before 2262), else an IngestError."""
    if t_ns > MAX_TIME_NS:
        raise here.error(
            f"message: {what} {t_ns} is after the year 2262 (at most {MAX_TIME_NS} ns)", log_time
        )
    return t_ns


def _config(what: str) -> IngestError:
    return IngestError(f"ReaderConfig: {what}")


def _offset(value: object, what: str) -> tuple[float, float, float]:
    if (
        not isinstance(value, tuple | list)
        or len(value) != 3
        or not all(
            isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)
            for v in value
        )
    ):
        raise _config(f"{what} must be three finite numbers (metres), got {value!r}")
    return (float(value[0]), float(value[1]), float(value[2]))


def _name(value: object, what: str) -> str:
    if not isinstance(value, str) or not value or value != value.strip():
        raise _config(f"{what} must be a non-empty name without outer spaces, got {value!r}")
    return value


LogPaths = str | os.PathLike[str] | Sequence[str | os.PathLike[str]]
"""One log's path, or the paths of its files (split bags)."""


def read_log(path_or_paths: LogPaths, config: ReaderConfig | None = None) -> IngestedLog:
    """The log at ``path_or_paths`` read with ``config`` (default :class:`ReaderConfig`).

    The log is a file (MCAP, ROS 1 bag, ``.db3``), a rosbag2 folder, a folder of a ROS 1
    recording's split bags, or several files of one kind read as one recording (split bags);
    its container is found by content (:mod:`dominfer.ingest.read.containers`).

    The pose table holds every frame whose chain of parents reaches the world frame (scene
    objects, the gripper, cameras, …), in the world frame, sorted by frame then time; a frame
    posed only by static transforms gets one row, at the log's first pose time.

    IngestError for a path that is not a readable log, has no usable pose topic, no scene
    (neither the ``dominfer.scene`` record nor ``config.scene``), or poses that cannot be
    trusted (see the module docstring).
    """
    cfg = ReaderConfig() if config is None else config
    if isinstance(path_or_paths, str | os.PathLike):
        paths = [Path(path_or_paths)]
    else:
        paths = [Path(p) for p in path_or_paths]
    found = containers.recording(paths)
    log = _LogReader(Place(found.source), cfg)
    method, files = found.read(log, ScanLimits(max_chunk_bytes=cfg.max_chunk_bytes))
    log.place = log.log_place
    return log.finish(method, found.container, files)


# --- the records -------------------------------------------------------------------------------


class _Handler:
    """What is done with the messages of one channel: ``decode`` takes a batch of them;
    ``pose`` says whether they are pose messages (whose reading order matters)."""

    def __init__(self, decode: BatchDecoder, pose: bool) -> None:
        self.decode = decode
        self.pose = pose


class _LogReader:
    """Takes the records of one log's files and turns them into an IngestedLog."""

    def __init__(self, place: Place, config: ReaderConfig) -> None:
        self.log_place = place  # the log: its file, folder, or first file
        self.place = place  # the file being read
        self.cfg = config
        self.columns = TransformColumns()
        self.joints = ros.JointColumns()
        self.handlers: dict[int, _Handler | None] = {}
        self.found: dict[str, str] = {}  # topic → "schema (encoding)", every topic seen
        self.read_topics: set[str] = set()  # topics with a handler
        self.encodings: set[str] = set()  # message encodings of the topics read
        self.pose_topics: set[str] = set()
        self.unsupported: dict[str, str] = {}  # pose topics whose schema is not accepted
        self.metadata_records: dict[str, dict[str, str]] = {}
        self.property_rows: tuple[list[int], list[str], list[str], list[float]] = ([], [], [], [])
        self.seen_properties: dict[bytes, list[tuple[str, str, float]]] = {}
        self.actions: list[ActionLabel] = []
        self.read = 0
        self.last_time: int | None = None
        self.truncated_at: int | None = None  # the size of a file cut short
        self.warnings: list[IngestWarning] = []

    def topics_to_read(self) -> list[str]:
        """The topics of the channels that have a handler."""
        return sorted(self.read_topics)

    def metadata(self, record: Metadata) -> None:
        """A metadata record; of several with one name the last counts."""
        self.metadata_records[record.name] = dict(record.metadata)

    def messages(self, batch: Messages) -> None:
        """Messages of any channels; those without a handler are skipped. Pose messages are
        decoded in reading order, in runs of one channel."""
        handlers = self.handlers
        ids = np.unique(batch.channel).tolist()
        wanted = [c for c in ids if handlers.get(c) is not None]
        if not wanted:
            return
        runs: list[tuple[int, NDArray[np.intp] | None]] = []
        if len(ids) == 1:
            runs.append((ids[0], None))
        else:
            channel = batch.channel
            poses = [c for c in wanted if handlers[c].pose]  # type: ignore[union-attr]
            runs += [(c, np.flatnonzero(channel == c)) for c in wanted if c not in poses]
            rows = np.flatnonzero(np.isin(channel, poses))
            if len(rows):
                cuts = np.flatnonzero(channel[rows][1:] != channel[rows][:-1]) + 1
                runs += [(int(channel[r[0]]), r) for r in np.split(rows, cuts)]
        for code, taken in runs:
            part = batch if taken is None else batch.take(taken)
            handler = handlers[code]
            if handler is not None:  # always: runs hold wanted channels only
                handler.decode(part)
            self.read += len(part)
            self.last_time = int(part.log_time[-1])
        if len(self.columns) > self.cfg.max_samples:
            raise self.place.error(
                f"the log holds more than {self.cfg.max_samples} transforms",
                self.last_time,
                "raise ReaderConfig.max_samples to read it",
            )

    def index_unusable(self, why: str, hint: str) -> None:
        """The file is whole, but its index is not: it is read from the start."""
        self.warnings.append(self.place.warning(f"the file's index cannot be used ({why}): {hint}"))

    def truncated(self, size: int, hint: str) -> None:
        """The file ends before its closing records."""
        place = self.place
        if self.cfg.truncated == "error":
            raise place.error(
                f"the file is truncated: it ends at byte {size} without its closing records "
                f"(last intact message at log time {self.last_time} ns)",
                hint=hint,
            )
        self.truncated_at = size
        self.warnings.append(
            place.warning(
                f"the file is truncated at byte {size}: read the {self.read} intact messages, "
                f"up to log time {self.last_time} ns; the rest of the recording is lost"
            )
        )

    def channel(self, channel: Channel, schema: Schema | None) -> None:
        """A channel record: decide what to do with its messages."""
        if channel.id in self.handlers:
            return
        topic = channel.topic
        described = (
            f"{schema.name if schema is not None else 'no schema'} ({channel.message_encoding})"
        )
        self.found.setdefault(topic, described)
        here = self.place.at(topic=topic)
        cfg = self.cfg
        handler: _Handler | None
        if topic == cfg.properties_topic:
            handler = self._json_handler(channel, schema, PROPERTIES_SCHEMA_NAME, self._property)
        elif topic == cfg.actions_topic:
            handler = self._json_handler(channel, schema, ACTIONS_SCHEMA_NAME, self._actions)
        elif schema is not None and ros.canonical(schema.name) == ros.JOINT_STATE:
            handler = self._joint_handler(channel, schema, here)
        elif topic in cfg.pose_topics or cfg.discover_pose_topics:
            handler = self._pose_handler(channel, schema, here)
            if handler is not None:
                self.pose_topics.add(topic)
            elif topic in cfg.pose_topics:
                self.unsupported.setdefault(topic, described)
        else:
            handler = None
        self.handlers[channel.id] = handler
        if handler is not None:
            self.read_topics.add(topic)
            self.encodings.add(channel.message_encoding)

    def _pose_handler(
        self, channel: Channel, schema: Schema | None, here: Place
    ) -> _Handler | None:
        topic = channel.topic
        names = self.cfg.frame_names.get(topic) or topic.strip("/").rsplit("/", 1)[-1]
        named = schema is not None and (
            foxglove.names_object(schema.name) or ros.names_object(schema.name)
        )
        if named and not names:
            raise here.error(
                f"cannot name the object posed on topic {topic!r}",
                hint=f"name it with --frame-name {topic}=NAME (in Python: "
                f"ReaderConfig(frame_names={{{topic!r}: NAME}}))",
            )
        code = self.columns.topic_code(topic)
        encoding = channel.message_encoding
        problem = self._definition_problem(channel, schema)
        if problem is not None:
            self.unsupported[topic] = f"{self.found[topic]}, but {problem}"
            return None
        try:
            decode = foxglove.decoder(encoding, schema, code, names, self.columns)
            if decode is None:
                decode = ros.pose_decoder(encoding, schema, code, names, self.columns)
        except IngestError as exc:
            raise here.error(str(exc)) from None
        if decode is None:
            return None
        return self._checked(decode, schema, here, pose=True)

    def _definition_problem(self, channel: Channel, schema: Schema | None) -> str | None:
        """What makes a ROS 1 connection's messages not the type they are named (its MD5)."""
        kind = None if schema is None else ros.canonical(schema.name)
        if kind is None:
            return None
        md5 = channel.metadata.get("md5sum")
        return ros.definition_problem(kind, channel.message_encoding, md5)

    def _joint_handler(self, channel: Channel, schema: Schema, here: Place) -> _Handler | None:
        problem = self._definition_problem(channel, schema)
        decode = ros.joint_decoder(channel.message_encoding, schema, self.joints)
        if problem is not None or decode is None:
            why = problem or f"its encoding {channel.message_encoding!r} is not read"
            described = self.found[channel.topic]
            self.warnings.append(here.warning(f"carries {described}, but {why}: skipped"))
            return None
        return self._checked(decode, schema, here, pose=False)

    def _checked(
        self, decode: BatchDecoder, schema: Schema | None, here: Place, pose: bool
    ) -> _Handler:
        """A handler running ``decode``, its errors placed ``here`` at the message's time."""
        schema_name = "" if schema is None else schema.name

        def handle(batch: Messages) -> None:
            try:
                decode(batch)
            except MessageError as failed:
                log_time = int(batch.log_time[failed.index])
                exc = failed.error
                if isinstance(exc, IngestError):
                    raise here.error(f"bad {schema_name} message: {exc}", log_time) from None
                raise here.error(  # a protobuf schema without our fields
                    f"the {schema_name} message lacks a field this reader needs ({exc})",
                    log_time,
                    "the file's schema differs from Foxglove's",
                ) from None

        return _Handler(handle, pose=pose)

    def _json_handler(
        self,
        channel: Channel,
        schema: Schema | None,
        expected: str,
        take: Callable[[Messages, Place], None],
    ) -> _Handler | None:
        here = self.place.at(topic=channel.topic)
        encoding = channel.message_encoding
        if ros.is_string(encoding, schema) and self._definition_problem(channel, schema) is None:

            def text(batch: Messages) -> None:  # dominfer's JSON as a ROS std_msgs/String
                try:
                    payloads = ros.string_payloads(batch, encoding)
                except MessageError as failed:
                    log_time = int(batch.log_time[failed.index])
                    raise here.error(str(failed.error), log_time) from None
                take(payloads, here)

            return _Handler(text, pose=False)
        if encoding != "json" or (schema is not None and schema.name != expected):
            self.warnings.append(
                here.warning(f"carries {self.found[channel.topic]}, not {expected} (json): skipped")
            )
            return None
        return _Handler(lambda batch: take(batch, here), pose=False)

    def _property(self, batch: Messages, here: Place) -> None:
        # A recorder writes the same values again and again with a new time, so a message that
        # differs from one already read only in its leading t_ns is not parsed again: the rest
        # of its bytes, checked once, give the same values.
        times, objects, properties, values = self.property_rows
        seen, match, data = self.seen_properties, _PROPERTY_HEAD.match, batch.data
        rows = zip(batch.start.tolist(), batch.end.tolist(), batch.log_time.tolist(), strict=True)
        for start, end, log_time in rows:
            head = match(data, start, end)
            rest = data[head.end() : end] if head is not None else b""
            found = seen.get(rest) if head is not None else None
            t_ns = int(head.group(1)) if head is not None else 0
            if found is None or t_ns > MAX_TIME_NS:
                message = data[start:end]
                sample = _from_json(PropertySample.from_json, message, here, log_time)
                t_ns = _time(sample.t_ns, "t_ns", here, log_time)
                found = [(o, p, v) for o, props in sample.values.items() for p, v in props.items()]
                if head is not None and len(seen) < _SEEN_PROPERTIES:
                    seen[rest] = found
            for obj, prop, value in found:
                times.append(t_ns)
                objects.append(obj)
                properties.append(prop)
                values.append(value)

    def _actions(self, batch: Messages, here: Place) -> None:
        data = batch.data
        rows = zip(batch.start.tolist(), batch.end.tolist(), batch.log_time.tolist(), strict=True)
        for start, end, log_time in rows:
            self._action(data[start:end], here, log_time)

    def _action(self, data: bytes, here: Place, log_time: int) -> None:
        label = _from_json(ActionLabel.from_json, data, here, log_time)
        _time(label.end_ns, "end_ns", here, log_time)
        self.actions.append(label)

    # --- the result ----------------------------------------------------------------------------

    def finish(
        self,
        method: Literal["index", "linear"] = "linear",
        container: str = "mcap",
        files: tuple[Path, ...] = (),
    ) -> IngestedLog:
        """The log read so far (its ``files`` of ``container``, through their ``method``),
        checked and resolved into the world frame."""
        # poses of garbage size (1e300 m) overflow to inf on the way and are refused or carried
        # as they are; numpy's warnings about it would only print where a library must not
        with np.errstate(over="ignore", invalid="ignore"):
            return self._finish(method, container, files)

    def _finish(
        self, method: Literal["index", "linear"], container: str, files: tuple[Path, ...]
    ) -> IngestedLog:
        cfg, place = self.cfg, self.log_place
        self._check_topics()
        scene = self._scene()
        raw = self.columns.arrays()
        topics = ", ".join(sorted(self.pose_topics))
        if not len(raw):
            raise place.at(topic=topics).error(
                "the pose topics hold no transforms", hint="is this the right log?"
            )
        static = np.array([t in cfg.static_topics for t in raw.topic_names], dtype=bool)
        raw = drop_nonfinite(raw, place, cfg.nonfinite == "drop", self.warnings)
        if not len(raw):
            raise place.at(topic=topics).error("every pose holds NaN or inf")
        raw = normalize_quaternions(
            raw, place, cfg.quaternion_tolerance, cfg.quaternion_silent_tolerance, self.warnings
        )
        check_time_order(raw, place, static)
        tree = resolve_world(frame_samples(raw, place, static, self.warnings), cfg.world_frame)
        places = _frame_places(raw, place)
        for lost in tree.orphaned:
            self.warnings.append(
                places[lost.frame].warning(
                    f"sample dropped: its parent {lost.parent!r} {lost.reason}",
                    lost.count,
                    lost.first_t_ns,
                )
            )
        unconnected = ", ".join(f"{f} (ends at {r!r})" for f, r in sorted(tree.unconnected.items()))
        if not tree.trajectories:
            raise place.at(topic=topics).error(
                f"no frame connects to the world frame {cfg.world_frame!r}: {unconnected}",
                hint="add the missing transform to the log, or name the root frame with "
                "ReaderConfig(world_frame=...)",
            )
        if unconnected:
            self.warnings.append(
                place.at(topic=topics).warning(
                    f"frames left out, their parents never lead to the world frame "
                    f"{cfg.world_frame!r}: {unconnected}"
                )
            )
        trajectories = self._renamed(tree.trajectories)
        # the places are the log's frames: the gripper's under its name in the log, if renamed
        log_names = (
            {GRIPPER_FRAME: cfg.gripper_frame} if cfg.gripper_frame in tree.trajectories else {}
        )
        gap_warnings(
            trajectories,
            {f: places[log_names.get(f, f)] for f in trajectories},
            round(cfg.max_gap_s * 1e9),
            self.warnings,
        )
        check_fixed_poses(
            cfg.fixed_poses,
            trajectories,
            {f: places.get(f, place.at(frame=f)) for f in cfg.fixed_poses},
            self.warnings,
        )
        trajectories = {**_fixed(cfg.fixed_poses), **trajectories}
        if cfg.box_offsets:
            trajectories = self._box_centres(trajectories, place.at(topic=topics))
        missing = [n for n in scene.names if n not in trajectories]
        if missing:
            self.warnings.append(
                place.at(topic=topics).warning(
                    f"scene object(s) without a pose in the world frame: {', '.join(missing)}"
                )
            )
        return IngestedLog(
            source=place.source,
            scene=scene,
            poses=_pose_table(trajectories, int(raw.t_ns.min())),
            properties=self._property_table(),
            actions=tuple(sorted(self.actions, key=lambda a: (a.start_ns, a.end_ns, a.name))),
            warnings=tuple(self.warnings),
            read_method=method,
            joints=self._joint_table(),
            container=container,
            files=files,
            encodings=tuple(sorted(self.encodings)),
        )

    def _check_topics(self) -> None:
        place = self.place
        if self.truncated_at is not None and not len(self.columns):
            raise place.error(
                f"the file is truncated at byte {self.truncated_at}, before its first intact "
                "pose message",
                hint="the recording stopped before it wrote a whole chunk of poses; re-record it",
            )
        if self.pose_topics:
            for topic, described in sorted(self.unsupported.items()):
                self.warnings.append(
                    place.at(topic=topic).warning(
                        f"{described} is not an accepted pose message: topic skipped "
                        f"(accepted: {ACCEPTED})"
                    )
                )
            return
        if self.unsupported:
            listed = "; ".join(f"{t} carries {d}" for t, d in sorted(self.unsupported.items()))
            raise place.at(topic=", ".join(sorted(self.unsupported))).error(
                f"no pose topic can be read: {listed}",
                hint=f"convert the poses to an accepted message: {ACCEPTED}",
            )
        found = "; ".join(f"{t} ({d})" for t, d in sorted(self.found.items())) or "none"
        nor = (
            ", nor any topic with an accepted pose message" if self.cfg.discover_pose_topics else ""
        )
        raise place.error(
            f"no pose topic: none of {', '.join(self.cfg.pose_topics)} is in the file{nor}; "
            f"the file's topics: {found}",
            hint="name the pose topic with --pose-topic TOPIC (in Python: "
            "ReaderConfig(pose_topics=(...)))",
        )

    def _scene(self) -> SceneInfo:
        if self.cfg.scene is not None:
            return self.cfg.scene
        record = self.metadata_records.get(SCENE_METADATA)
        if record is None:
            raise self.place.error(
                f"no {SCENE_METADATA!r} metadata record: the log does not say which objects "
                "it shows (their types and sizes)",
                hint=SCENE_HINT,
            )
        hint = f"or {SCENE_HINT}"
        try:
            return SceneInfo.from_metadata(record)
        except IngestError as exc:
            raise self.place.error(str(exc), hint=hint) from None
        except RecursionError:
            raise self.place.error(
                f"{SCENE_METADATA}: its JSON is nested too deeply to read", hint=hint
            ) from None
        except (OverflowError, ValueError) as exc:  # numbers too large, or with too many digits
            raise self.place.error(
                f"{SCENE_METADATA}: a number is too large ({exc})", hint=hint
            ) from None

    def _box_centres(
        self, trajectories: dict[str, PoseTrack], place: Place
    ) -> dict[str, PoseTrack]:
        """``trajectories`` with each frame of ``box_offsets`` moved to its box centre; as they
        are (warned) for a dominfer log, whose poses are box centres already."""
        offsets = {f: o for f, o in self.cfg.box_offsets.items() if f in trajectories}
        if not offsets:
            return trajectories
        if SCENE_METADATA in self.metadata_records:
            self.warnings.append(
                place.warning(
                    f"the scene file puts the frames of {', '.join(sorted(offsets))} off their "
                    f"box centres, but this log has a {SCENE_METADATA!r} record: its poses are "
                    "box centres already, so they are used as they are (drop `origin` from the "
                    "scene file, or --scene itself, to silence this)"
                )
            )
            return trajectories
        moved = dict(trajectories)
        for frame, offset in offsets.items():
            track = trajectories[frame]
            shift = np.einsum("nij,j->ni", rotation_matrices(track.quaternion), np.asarray(offset))
            moved[frame] = PoseTrack(track.t_ns, track.position + shift, track.quaternion)
        return moved

    def _renamed(self, trajectories: dict[str, PoseTrack]) -> dict[str, PoseTrack]:
        """``trajectories`` with the gripper's frame called ``gripper``."""
        given = self.cfg.gripper_frame
        if given == GRIPPER_FRAME or given not in trajectories:
            return trajectories
        if GRIPPER_FRAME in trajectories:
            raise self.place.error(
                f"the log has both a frame {GRIPPER_FRAME!r} and the gripper frame {given!r}",
                hint="name the one that is the gripper with --gripper-frame NAME (in Python: "
                "ReaderConfig(gripper_frame=...))",
            )
        return {(GRIPPER_FRAME if f == given else f): tr for f, tr in trajectories.items()}

    def _joint_table(self) -> pl.DataFrame:
        joints = self.joints
        table = pl.DataFrame(
            {"t_ns": joints.t_ns, "joint": joints.joint, "position": joints.position},
            schema=JOINT_SCHEMA,
        )
        return table.sort("joint", "t_ns", maintain_order=True)

    def _property_table(self) -> pl.DataFrame:
        times, objects, properties, values = self.property_rows
        given = self.cfg.gripper_frame
        if given != GRIPPER_FRAME:
            objects = [GRIPPER_FRAME if o == given else o for o in objects]
        table = pl.DataFrame(
            {"t_ns": times, "object": objects, "property": properties, "value": values},
            schema=PROPERTY_SCHEMA,
        )
        return table.sort("object", "property", "t_ns", maintain_order=True)


def _fixed(poses: Mapping[str, Pose]) -> dict[str, PoseTrack]:
    """A static trajectory for each fixed pose."""
    return {
        frame: PoseTrack(
            np.array([ALWAYS], dtype=np.int64),
            np.array([position], dtype=np.float64),
            np.array([quaternion], dtype=np.float64),
        )
        for frame, (position, quaternion) in poses.items()
    }


def _frame_places(raw: RawTransforms, place: Place) -> dict[str, Place]:
    """For each frame, where its transforms came from: the file and its topics."""
    n_topics = len(raw.topic_names)
    pairs = np.flatnonzero(np.bincount(raw.child * n_topics + raw.topic))
    topics: dict[str, list[str]] = {}
    for child, topic in zip((pairs // n_topics).tolist(), (pairs % n_topics).tolist(), strict=True):
        topics.setdefault(raw.frame_names[child], []).append(raw.topic_names[topic])
    return {
        frame: place.at(topic=", ".join(sorted(names)), frame=frame)
        for frame, names in topics.items()
    }


def _pose_table(trajectories: Mapping[str, PoseTrack], first_ns: int) -> pl.DataFrame:
    """The pose table of ``trajectories``; a static pose is placed at the first moving pose's
    time, or at ``first_ns`` (the first transform's) when nothing moves."""
    moving = [int(tr.t_ns[0]) for tr in trajectories.values() if not tr.static]
    start = min(moving) if moving else first_ns
    frames = sorted(trajectories)
    parts = [trajectories[f] for f in frames]
    t_ns = np.concatenate([np.where(tr.t_ns == ALWAYS, start, tr.t_ns) for tr in parts])
    position = np.concatenate([tr.position for tr in parts])
    quaternion = np.concatenate([tr.quaternion for tr in parts])
    index = np.repeat(np.arange(len(frames)), [len(tr) for tr in parts])
    columns = {
        "t_ns": t_ns,
        "frame": pl.Series(frames, dtype=pl.String).gather(index),
        "x": position[:, 0],
        "y": position[:, 1],
        "z": position[:, 2],
        "qx": quaternion[:, 0],
        "qy": quaternion[:, 1],
        "qz": quaternion[:, 2],
        "qw": quaternion[:, 3],
    }
    return pl.DataFrame(columns, schema=POSE_SCHEMA)
