"""Decoders of ROS 2 pose messages (CDR) into transform rows.

Accepted: ``tf2_msgs/msg/TFMessage`` (``/tf``, ``/tf_static``) and
``geometry_msgs/msg/PoseStamped``, message encoding ``cdr``, schema encoding ``ros2msg`` or
``ros2idl``. Both types are frozen in ROS 2, so their CDR layout is known from the type name and
is read directly (plain CDR, little- or big-endian, as ROS 2 writes it): the generic decoder of
``mcap_ros2`` builds a Python object per field and reads these messages several times slower.

A ``PoseStamped`` is the pose of one object, named by the reader (the topic's last path element
by default), in frame ``header.frame_id``. A stamp of zero means the message's log time. Errors
are bare :class:`~dominfer.errors.IngestError`; the reader adds file, topic and time.
"""

from __future__ import annotations

import struct
from collections.abc import Callable
from typing import Any

from dominfer.errors import IngestError
from dominfer.ingest.read.transforms import BatchDecoder, TransformColumns, each, stamp_ns

TF_MESSAGE = "tf2_msgs/msg/TFMessage"
POSE_STAMPED = "geometry_msgs/msg/PoseStamped"
SCHEMAS = (TF_MESSAGE, POSE_STAMPED)
"""The ROS 2 pose types the readers accept."""
NAMED_SCHEMAS = (POSE_STAMPED,)
"""Types whose messages do not name the object they pose: the reader names it."""

_ALIASES = {
    TF_MESSAGE: TF_MESSAGE,
    "tf2_msgs/TFMessage": TF_MESSAGE,
    POSE_STAMPED: POSE_STAMPED,
    "geometry_msgs/PoseStamped": POSE_STAMPED,
}
_BASE = 4  # the encapsulation header: 2 bytes of kind, 2 of options


def canonical(schema_name: str) -> str | None:
    """The accepted type ``schema_name`` names (with or without ``/msg/``), or None."""
    return _ALIASES.get(schema_name)


def decoder(
    message_encoding: str, schema: Any, topic: int, name: str, columns: TransformColumns
) -> BatchDecoder | None:
    """A decoder for messages of ``schema`` (an MCAP Schema record), or None if not accepted.

    ``topic`` is the topic's code in ``columns``; ``name`` the object a ``PoseStamped`` poses.
    """
    if message_encoding != "cdr" or schema is None:
        return None
    kind = canonical(schema.name)
    if kind is None or schema.encoding not in ("ros2msg", "ros2idl"):
        return None
    read = (
        _tf_message(topic, columns) if kind == TF_MESSAGE else _pose_stamped(topic, name, columns)
    )

    def decode(data: bytes, log_time: int) -> None:
        try:
            read(data, log_time)
        except (struct.error, UnicodeDecodeError) as exc:
            raise IngestError(f"message is not a CDR {kind} ({exc})") from None

    return each(decode)


class _Layout:
    """The fixed-size pieces of the two messages, in one byte order."""

    def __init__(self, order: str) -> None:
        self.u32 = struct.Struct(order + "I")
        self.stamp = struct.Struct(order + "iII")  # sec, nanosec, then frame_id's length
        self.pose = struct.Struct(order + "7d")


_LAYOUTS = {b"\x00\x00": _Layout(">"), b"\x00\x01": _Layout("<")}  # CDR_BE, CDR_LE


def _layout(data: bytes) -> _Layout:
    layout = _LAYOUTS.get(data[:2])
    if layout is None:
        raise IngestError(
            f"CDR encapsulation {data[:2].hex()} is not plain CDR (0000 or 0001); "
            "XCDR2 and other encapsulations are not read"
        )
    return layout


# CDR aligns a field of n bytes to a multiple of n counted from the end of the 4-byte
# encapsulation header: 4-byte fields sit at 4-aligned offsets, 8-byte ones at offsets ≡ 4 mod 8.


def _tf_message(topic: int, columns: TransformColumns) -> Callable[[bytes, int], None]:
    topics, times = columns.topic.append, columns.t_ns.append
    parents, children = columns.parents.append, columns.children.append
    values, code = columns.values.extend, columns.frame_code

    def read(data: bytes, log_time: int) -> None:
        layout = _layout(data)
        stamp, u32, pose = layout.stamp.unpack_from, layout.u32.unpack_from, layout.pose.unpack_from
        (count,) = u32(data, _BASE)
        pos = _BASE + 4
        for _ in range(count):
            pos = (pos + 3) & ~3
            sec, nanosec, n = stamp(data, pos)
            pos += 12
            parent = str(data[pos : pos + n - 1], "utf-8")
            pos = (pos + n + 3) & ~3
            (n,) = u32(data, pos)
            pos += 4
            child = str(data[pos : pos + n - 1], "utf-8")
            pos += n
            pos += (4 - pos) % 8
            if not parent or not child:
                raise IngestError(
                    f"a transform has header.frame_id {parent!r} and child_frame_id {child!r}: "
                    "both must be non-empty frame names"
                )
            t, found = stamp_ns(sec, nanosec, log_time), pose(data, pos)
            topics(topic)
            times(t)
            parents(code(parent))
            children(code(child))
            values(found)
            pos += 56

    return read


def _pose_stamped(topic: int, name: str, columns: TransformColumns) -> Callable[[bytes, int], None]:
    def read(data: bytes, log_time: int) -> None:
        layout = _layout(data)
        sec, nanosec, n = layout.stamp.unpack_from(data, _BASE)
        pos = _BASE + 12
        parent = str(data[pos : pos + n - 1], "utf-8")
        if not parent:
            raise IngestError(
                "header.frame_id is empty: a pose must say which frame it is given in "
                "(set header.frame_id when recording)"
            )
        pos += n
        pos += (4 - pos) % 8
        t = stamp_ns(sec, nanosec, log_time)
        columns.add(topic, t, parent, name, layout.pose.unpack_from(data, pos))

    return read
