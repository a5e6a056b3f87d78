"""Decoders of ROS messages, ROS 1 and ROS 2, into transform rows, joint states and text.

Accepted types, by their ROS 1 or ROS 2 name (``tf2_msgs/TFMessage`` or
``tf2_msgs/msg/TFMessage``):

- ``tf2_msgs/TFMessage`` (ROS 1's ``tf/tfMessage`` too): transforms, each the pose of
  ``child_frame_id`` in ``header.frame_id``; ``geometry_msgs/TransformStamped``: one such;
- ``geometry_msgs/PoseStamped`` and ``PoseWithCovarianceStamped`` (the covariance is not kept):
  the pose of one object, named by the reader (the topic's last path element by default), in
  ``header.frame_id``; ``geometry_msgs/PoseArray``: poses of objects named by the reader in
  order (``name_i`` when one name is given);
- ``sensor_msgs/JointState``: joint positions, by joint name;
- ``std_msgs/String``: text (dominfer's JSON of ``/properties`` and ``/actions``).

Message encodings: ``ros1`` (ROS 1's serialization, as in ROS 1 bags and ROS 1 MCAP files:
little-endian, packed, strings and arrays prefixed by a ``uint32`` length; schema encoding
``ros1msg``), ``cdr`` (ROS 2's plain CDR, little- or big-endian, as rosbag2 stores it; schema
encoding ``ros2msg`` or ``ros2idl``) and, for ``JointState`` only, ``json`` (rosbridge's field
names). These types are frozen in both ROS versions, so their layout is known from the type
name and is read here directly with :mod:`struct`: a generic deserializer (``rosbags``,
``mcap_ros1``, ``mcap_ros2``) builds a Python object per field and reads them several times
slower. A ROS 1 bag names each connection's layout by its MD5 sum; one that is not the standard
definition's is not read as that type (:func:`definition_problem`).

A stamp of zero means the message's log time. Errors are bare
:class:`~dominfer.errors.IngestError` (wrapped in a
:class:`~dominfer.ingest.transforms.MessageError` by the batch decoders); the reader adds file,
topic and time.
"""

from __future__ import annotations

import json
import struct
from collections.abc import Callable
from typing import Any, Literal

from dominfer.errors import IngestError
from dominfer.ingest.read.mcap_records import Messages
from dominfer.ingest.read.transforms import (
    BatchDecoder,
    MessageError,
    Pose7,
    TransformColumns,
    each,
    nth_name,
    stamp_ns,
)

TF_MESSAGE = "tf2_msgs/msg/TFMessage"
TRANSFORM_STAMPED = "geometry_msgs/msg/TransformStamped"
POSE_STAMPED = "geometry_msgs/msg/PoseStamped"
POSE_WITH_COVARIANCE = "geometry_msgs/msg/PoseWithCovarianceStamped"
POSE_ARRAY = "geometry_msgs/msg/PoseArray"
JOINT_STATE = "sensor_msgs/msg/JointState"
STRING = "std_msgs/msg/String"

POSE_TYPES = (TF_MESSAGE, TRANSFORM_STAMPED, POSE_STAMPED, POSE_WITH_COVARIANCE, POSE_ARRAY)
"""The ROS pose types the readers accept (their ROS 2 names)."""
SCHEMAS = POSE_TYPES
"""The ROS pose types, as the reader lists what it accepts."""
NAMED_TYPES = (POSE_STAMPED, POSE_WITH_COVARIANCE, POSE_ARRAY)
"""Pose types whose messages do not name the object they pose: the reader names it."""

ROS1_MD5 = {
    TF_MESSAGE: "94810edda583a504dfda3829e70d7eec",
    TRANSFORM_STAMPED: "b5764a33bfeb3588febc2682852579b0",
    POSE_STAMPED: "d3812c3cbc69362b77dc0b19b345f8f5",
    POSE_WITH_COVARIANCE: "953b798c0f514ff060a53a3498ce6246",
    POSE_ARRAY: "916c28c5764443f268b296bb671b9d97",
    JOINT_STATE: "3066dcd76a6cfaef579bd0f34173e9fd",
    STRING: "992ce8a1687cec8c8bd883ec73ca41d1",
}
"""The MD5 sum ROS 1 gives each accepted type's standard definition (the layout read here)."""

Encoding = Literal["ros1", "cdr", "json"]

_ALIASES = {
    **{name: name for name in (*POSE_TYPES, JOINT_STATE, STRING)},
    **{name.replace("/msg/", "/"): name for name in (*POSE_TYPES, JOINT_STATE, STRING)},
    "tf/tfMessage": TF_MESSAGE,  # ROS 1's tf, before tf2: the same definition
}
_ENCODINGS: dict[str, Encoding] = {"ros1": "ros1", "cdr": "cdr", "json": "json"}
_SCHEMA_ENCODINGS = {"ros1": ("ros1msg", ""), "cdr": ("ros2msg", "ros2idl", "")}


def canonical(type_name: str) -> str | None:
    """The accepted type ``type_name`` names (ROS 1 or ROS 2 spelling), as its ROS 2 name, or
    None."""
    return _ALIASES.get(type_name)


def names_object(type_name: str) -> bool:
    """Whether messages of ``type_name`` pose an object the reader must name."""
    return canonical(type_name) in NAMED_TYPES


def encoding_of(message_encoding: str, schema_encoding: str | None) -> Encoding | None:
    """Which of this module's serializations messages of ``message_encoding`` with a schema of
    ``schema_encoding`` (None: no schema) are in, or None if none."""
    encoding = _ENCODINGS.get(message_encoding)
    known = _SCHEMA_ENCODINGS.get(message_encoding)
    if encoding is None or known is None or schema_encoding is None or schema_encoding in known:
        return encoding  # JSON messages come with any JSON schema, or none
    return None


def definition_problem(kind: str, encoding: str, md5: str | None) -> str | None:
    """What is wrong with a ROS 1 connection of ``kind`` whose definition has MD5 sum ``md5``
    (None or ``*``: not given), or None when it is the standard definition read here."""
    if encoding != "ros1" or md5 in (None, "", "*") or md5 == ROS1_MD5.get(kind):
        return None
    return (
        f"its definition (MD5 {md5}) is not the standard {kind.replace('/msg/', '/')} "
        f"(MD5 {ROS1_MD5[kind]}) this reader knows the layout of"
    )


# --- the pieces of a message -------------------------------------------------------------------


_U32 = {"<": struct.Struct("<I"), ">": struct.Struct(">I")}
_TIME = {"<": struct.Struct("<iI"), ">": struct.Struct(">iI")}
_POSE = {"<": struct.Struct("<7d"), ">": struct.Struct(">7d")}
_ROS1_HEAD = struct.Struct("<IIII")  # seq, stamp sec, stamp nsec, frame_id's length
_ROS1_TIME = struct.Struct("<II")


class _Reader:
    """Reads the pieces of one serialization from a message's bytes, every read checked.

    ROS 1 is packed; CDR aligns a field of n bytes to a multiple of n counted from the end of
    the 4-byte encapsulation header, and its strings end with a NUL counted in their length.
    """

    def __init__(self, cdr: bool, order: str) -> None:
        self.cdr = cdr
        self.base = 4 if cdr else 0
        self.u32_at = _U32[order].unpack_from
        self.pose_at = _POSE[order].unpack_from
        self.time_at = _TIME[order].unpack_from if cdr else _ROS1_TIME.unpack_from
        self.order = order

    def align(self, pos: int, size: int) -> int:
        if not self.cdr:
            return pos
        return pos + (-(pos - 4)) % size

    def u32(self, data: bytes, pos: int) -> tuple[int, int]:
        pos = self.align(pos, 4)
        (value,) = self.u32_at(data, pos)
        return value, pos + 4

    def raw_string(self, data: bytes, pos: int) -> tuple[bytes, int]:
        n, pos = self.u32(data, pos)
        end = pos + n
        if end > len(data):
            raise struct.error(f"a string of {n} bytes runs past the end of the message")
        text = data[pos : end - 1] if self.cdr and n else data[pos:end]
        return text, end

    def string(self, data: bytes, pos: int) -> tuple[str, int]:
        raw, pos = self.raw_string(data, pos)
        return str(raw, "utf-8"), pos

    def header(self, data: bytes, pos: int) -> tuple[int, int, str, int]:
        """``(sec, nanosec, frame_id, position after)`` of a std_msgs/Header at ``pos``."""
        if not self.cdr:
            pos += 4  # ROS 1's seq
        pos = self.align(pos, 4)
        sec, nanosec = self.time_at(data, pos)
        frame_id, pos = self.string(data, pos + 8)
        return sec, nanosec, frame_id, pos

    def pose(self, data: bytes, pos: int) -> tuple[Pose7, int]:
        pos = self.align(pos, 8)
        return self.pose_at(data, pos), pos + 56

    def skip_doubles(self, data: bytes, pos: int) -> int:
        """The position after a float64[] at ``pos``."""
        n, pos = self.u32(data, pos)
        if n:
            pos = self.align(pos, 8)
        end = pos + 8 * n
        if end > len(data):
            raise struct.error(f"an array of {n} doubles runs past the end of the message")
        return end

    def doubles(self, data: bytes, pos: int) -> tuple[tuple[float, ...], int]:
        n, pos = self.u32(data, pos)
        if n:
            pos = self.align(pos, 8)
        if pos + 8 * n > len(data):
            raise struct.error(f"an array of {n} doubles runs past the end of the message")
        return struct.unpack_from(f"{self.order}{n}d", data, pos), pos + 8 * n

    def end(self, data: bytes, pos: int, kind: str) -> None:
        """IngestError unless a ROS 1 message ends at ``pos`` (CDR may pad its end)."""
        if not self.cdr and pos != len(data):
            raise IngestError(
                f"the message holds {len(data)} bytes, the {kind} read from it {pos}: it is not "
                "the standard definition"
            )


_ROS1 = _Reader(cdr=False, order="<")
_CDR = {b"\x00\x00": _Reader(cdr=True, order=">"), b"\x00\x01": _Reader(cdr=True, order="<")}


def _cdr(data: bytes) -> _Reader:
    reader = _CDR.get(data[:2])
    if reader is None:
        raise IngestError(
            f"CDR encapsulation {data[:2].hex()} is not plain CDR (0000 or 0001); "
            "XCDR2 and other encapsulations are not read"
        )
    return reader


def _reader_of(encoding: Encoding) -> Callable[[bytes], _Reader]:
    return _cdr if encoding == "cdr" else (lambda data: _ROS1)


def _frame(frame_id: str, what: str = "header.frame_id") -> str:
    if not frame_id:
        raise IngestError(
            f"{what} is empty: a pose must say which frame it is given in "
            "(set header.frame_id when recording)"
        )
    return frame_id


# --- poses -------------------------------------------------------------------------------------


def pose_decoder(
    message_encoding: str,
    schema: Any,
    topic: int,
    names: str | tuple[str, ...],
    columns: TransformColumns,
) -> BatchDecoder | None:
    """A decoder for pose messages of ``schema`` (an MCAP Schema record: name, encoding) in
    ``message_encoding``, or None if it is not an accepted ROS pose type in ``ros1`` or ``cdr``.

    ``topic`` is the topic's code in ``columns``; ``names`` the object name(s) of a
    ``PoseStamped``, ``PoseWithCovarianceStamped`` or ``PoseArray`` topic.
    """
    if schema is None:
        return None
    kind = canonical(schema.name)
    encoding = encoding_of(message_encoding, schema.encoding)
    if kind is None or kind not in POSE_TYPES or encoding is None or encoding == "json":
        return None
    if kind == TF_MESSAGE:
        read = _ros1_tf(topic, columns) if encoding == "ros1" else _cdr_tf(topic, columns)
    else:
        read = _POSE_READERS[kind](_reader_of(encoding), topic, names, columns)
    what = f"{'ROS 1' if encoding == 'ros1' else 'CDR'} {kind.replace('/msg/', '/')}"

    def decode(data: bytes, log_time: int) -> None:
        try:
            read(data, log_time)
        except (struct.error, UnicodeDecodeError) as exc:
            raise IngestError(f"message is not a {what} ({exc})") from None

    return each(decode)


def _no_frames(parent: str, child: str) -> IngestError:
    return IngestError(
        f"a transform has header.frame_id {parent!r} and child_frame_id {child!r}: both must be "
        "non-empty frame names"
    )


def _ros1_tf(topic: int, columns: TransformColumns) -> Callable[[bytes, int], None]:
    """TFMessage in ROS 1: the hot path of a bag's /tf, one struct call per piece."""
    topics, times = columns.topic.append, columns.t_ns.append
    parents, children = columns.parents.append, columns.children.append
    values = columns.values.extend
    codes: dict[bytes, int] = {}
    u32, head, pose = _U32["<"].unpack_from, _ROS1_HEAD.unpack_from, _POSE["<"].unpack_from

    def code(name: bytes) -> int:
        found = codes.get(name)
        if found is None:
            found = codes[name] = columns.frame_code(str(name, "utf-8"))
        return found

    def read(data: bytes, log_time: int) -> None:
        (count,) = u32(data, 0)
        pos = 4
        for _ in range(count):
            _, sec, nsec, n = head(data, pos)
            pos += 16
            parent = data[pos : pos + n]
            pos += n
            (n,) = u32(data, pos)
            child = data[pos + 4 : pos + 4 + n]
            pos += 4 + n
            found = pose(data, pos)  # past the end of a message cut short: struct.error
            pos += 56
            if not parent or not child:
                raise _no_frames(str(parent, "utf-8"), str(child, "utf-8"))
            topics(topic)
            times(stamp_ns(sec, nsec, log_time))
            parents(code(parent))
            children(code(child))
            values(found)
        _ROS1.end(data, pos, "TFMessage")

    return read


def _cdr_tf(topic: int, columns: TransformColumns) -> Callable[[bytes, int], None]:
    """TFMessage in CDR: the hot path of a ROS 2 bag's /tf."""
    topics, times = columns.topic.append, columns.t_ns.append
    parents, children = columns.parents.append, columns.children.append
    values = columns.values.extend
    codes: dict[bytes, int] = {}

    def code(name: bytes) -> int:
        found = codes.get(name)
        if found is None:
            found = codes[name] = columns.frame_code(str(name, "utf-8"))
        return found

    def read(data: bytes, log_time: int) -> None:
        layout = _cdr(data)
        stamp, u32, pose = layout.time_at, layout.u32_at, layout.pose_at
        (count,) = u32(data, 4)
        pos = 8
        for _ in range(count):
            pos = (pos + 3) & ~3
            sec, nanosec = stamp(data, pos)
            (n,) = u32(data, pos + 8)
            pos += 12
            parent = data[pos : pos + n - 1]
            pos = (pos + n + 3) & ~3
            (n,) = u32(data, pos)
            pos += 4
            child = data[pos : pos + n - 1]
            pos += n
            pos += (4 - pos) % 8
            found = pose(data, pos)  # past the end of a message cut short: struct.error
            pos += 56
            if not parent or not child:
                raise _no_frames(str(parent, "utf-8"), str(child, "utf-8"))
            topics(topic)
            times(stamp_ns(sec, nanosec, log_time))
            parents(code(parent))
            children(code(child))
            values(found)

    return read


_Read = Callable[[bytes, int], None]


def _transform_stamped(
    reader_of: Callable[[bytes], _Reader],
    topic: int,
    names: str | tuple[str, ...],
    columns: TransformColumns,
) -> _Read:
    def read(data: bytes, log_time: int) -> None:
        r = reader_of(data)
        sec, nsec, parent, pos = r.header(data, r.base)
        child, pos = r.string(data, pos)
        if not parent or not child:
            raise _no_frames(parent, child)
        pose, pos = r.pose(data, pos)
        r.end(data, pos, "TransformStamped")
        columns.add(topic, stamp_ns(sec, nsec, log_time), parent, child, pose)

    return read


def _pose_stamped(
    reader_of: Callable[[bytes], _Reader],
    topic: int,
    names: str | tuple[str, ...],
    columns: TransformColumns,
) -> _Read:
    name = names if isinstance(names, str) else names[0]

    def read(data: bytes, log_time: int) -> None:
        r = reader_of(data)
        sec, nsec, parent, pos = r.header(data, r.base)
        pose, pos = r.pose(data, pos)
        r.end(data, pos, "PoseStamped")
        columns.add(topic, stamp_ns(sec, nsec, log_time), _frame(parent), name, pose)

    return read


def _pose_with_covariance(
    reader_of: Callable[[bytes], _Reader],
    topic: int,
    names: str | tuple[str, ...],
    columns: TransformColumns,
) -> _Read:
    name = names if isinstance(names, str) else names[0]

    def read(data: bytes, log_time: int) -> None:
        r = reader_of(data)
        sec, nsec, parent, pos = r.header(data, r.base)
        pose, pos = r.pose(data, pos)
        pos += 36 * 8  # the covariance, float64[36], right after the pose
        if pos > len(data):
            raise struct.error("the covariance runs past the end of the message")
        r.end(data, pos, "PoseWithCovarianceStamped")
        columns.add(topic, stamp_ns(sec, nsec, log_time), _frame(parent), name, pose)

    return read


def _pose_array(
    reader_of: Callable[[bytes], _Reader],
    topic: int,
    names: str | tuple[str, ...],
    columns: TransformColumns,
) -> _Read:
    def read(data: bytes, log_time: int) -> None:
        r = reader_of(data)
        sec, nsec, parent, pos = r.header(data, r.base)
        parent = _frame(parent)
        count, pos = r.u32(data, pos)
        t = stamp_ns(sec, nsec, log_time)
        for i in range(count):
            pose, pos = r.pose(data, pos)
            columns.add(topic, t, parent, nth_name(names, i), pose)
        r.end(data, pos, "PoseArray")

    return read


_POSE_READERS: dict[
    str, Callable[[Callable[[bytes], _Reader], int, str | tuple[str, ...], TransformColumns], _Read]
] = {
    TRANSFORM_STAMPED: _transform_stamped,
    POSE_STAMPED: _pose_stamped,
    POSE_WITH_COVARIANCE: _pose_with_covariance,
    POSE_ARRAY: _pose_array,
}


# --- joint states ------------------------------------------------------------------------------


class JointColumns:
    """Joint positions as decoded, one row per joint per message, in the order read."""

    def __init__(self) -> None:
        self.t_ns: list[int] = []
        self.joint: list[str] = []
        self.position: list[float] = []

    def __len__(self) -> int:
        return len(self.t_ns)

    def add(self, t_ns: int, names: list[str], positions: tuple[float, ...] | list[float]) -> None:
        """The ``positions`` of joints ``names`` at ``t_ns``; a message without positions (only
        velocities or efforts) adds none."""
        if not positions:
            return
        if len(positions) != len(names):
            raise IngestError(
                f"the message names {len(names)} joint(s) and gives {len(positions)} position(s)"
            )
        self.t_ns.extend([t_ns] * len(names))
        self.joint.extend(names)
        self.position.extend(positions)


def joint_decoder(message_encoding: str, schema: Any, joints: JointColumns) -> BatchDecoder | None:
    """A decoder for ``sensor_msgs/JointState`` messages of ``schema`` in ``message_encoding``
    (``ros1``, ``cdr`` or ``json``), or None if they are not that."""
    if schema is None or canonical(schema.name) != JOINT_STATE:
        return None
    encoding = encoding_of(message_encoding, schema.encoding)
    if encoding is None:
        return None
    if encoding == "json":
        read = _json_joint_state(joints)
    else:
        reader_of = _reader_of(encoding)

        def read(data: bytes, log_time: int) -> None:
            r = reader_of(data)
            sec, nsec, _, pos = r.header(data, r.base)
            count, pos = r.u32(data, pos)
            names = []
            for _ in range(count):
                name, pos = r.string(data, pos)
                names.append(name)
            positions, pos = r.doubles(data, pos)
            pos = r.skip_doubles(data, r.skip_doubles(data, pos))  # velocity, effort
            r.end(data, pos, "JointState")
            joints.add(stamp_ns(sec, nsec, log_time), names, positions)

    what = {"ros1": "ROS 1", "cdr": "CDR", "json": "JSON"}[encoding]

    def decode(data: bytes, log_time: int) -> None:
        try:
            read(data, log_time)
        except (struct.error, UnicodeDecodeError) as exc:
            raise IngestError(f"message is not a {what} sensor_msgs/JointState ({exc})") from None

    return each(decode)


def _json_joint_state(joints: JointColumns) -> _Read:
    def read(data: bytes, log_time: int) -> None:
        try:
            msg = json.loads(data)
        except (UnicodeDecodeError, ValueError, RecursionError) as exc:
            raise IngestError(f"message is not valid JSON ({exc})") from None
        if not isinstance(msg, dict):
            raise IngestError("a JointState message must be a JSON object")
        header = msg.get("header", {})
        stamp = header.get("stamp", {}) if isinstance(header, dict) else None
        if not isinstance(stamp, dict):
            raise IngestError("header.stamp must be a JSON object")
        sec, nsec = stamp.get("sec", 0), stamp.get("nanosec", stamp.get("nsec", 0))
        names, positions = msg.get("name", []), msg.get("position", [])
        if type(sec) is not int or type(nsec) is not int:
            raise IngestError("header.stamp's sec and nanosec must be integers")
        if not isinstance(names, list) or not all(isinstance(n, str) for n in names):
            raise IngestError("'name' must be a list of joint names")
        if not isinstance(positions, list) or not all(type(p) in (int, float) for p in positions):
            raise IngestError("'position' must be a list of numbers")
        joints.add(stamp_ns(sec, nsec, log_time), names, [float(p) for p in positions])

    return read


# --- text --------------------------------------------------------------------------------------


def is_string(message_encoding: str, schema: Any) -> bool:
    """Whether messages of ``schema`` in ``message_encoding`` are ROS ``std_msgs/String``."""
    return (
        schema is not None
        and canonical(schema.name) == STRING
        and encoding_of(message_encoding, schema.encoding) in ("ros1", "cdr")
    )


def string_payloads(batch: Messages, message_encoding: str) -> Messages:
    """``batch`` of ``std_msgs/String`` messages as the batch of their texts' bytes (the same
    buffer, each message's bounds moved onto its ``data`` field); MessageError names the first
    that is not such a message."""
    cdr = message_encoding == "cdr"
    start, end = batch.start.copy(), batch.end.copy()
    data = batch.data
    for i, (first, last) in enumerate(zip(batch.start.tolist(), batch.end.tolist(), strict=True)):
        try:
            r = _cdr(data[first : first + 2]) if cdr else _ROS1
            pos = first + r.base
            (n,) = r.u32_at(data, pos)
            pos += 4
            stop = pos + n - (1 if cdr and n else 0)
            if pos + n > last or (not cdr and pos + n != last):
                raise IngestError(
                    f"its string of {n} bytes does not fit the message's {last - first}"
                )
        except (IngestError, struct.error) as exc:
            error = exc if isinstance(exc, IngestError) else IngestError(str(exc))
            raise MessageError(i, IngestError(f"not a std_msgs/String: {error}")) from None
        start[i], end[i] = pos, stop
    return Messages(data, batch.channel, batch.log_time, start, end)
