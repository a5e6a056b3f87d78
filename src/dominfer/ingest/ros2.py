"""Decoders of ROS 2 pose messages (CDR) into transform rows.

Accepted: ``tf2_msgs/msg/TFMessage`` (``/tf``, ``/tf_static``) and
``geometry_msgs/msg/PoseStamped``, message encoding ``cdr``, schema encoding ``ros2msg`` or
``ros2idl``. Both types are frozen in ROS 2, so their CDR layout is known from the type name and
is read directly (plain CDR, little- or big-endian, as ROS 2 writes it): the generic decoder of
``mcap_ros2`` builds a Python object per field and reads these messages about twenty times
slower.

A ``PoseStamped`` is the pose of one object, named by the reader (the topic's last path element
by default), in frame ``header.frame_id``. A stamp of zero means the message's log time. Errors
are bare :class:`~dominfer.errors.IngestError`; the reader adds file, topic and time.
"""

from __future__ import annotations

import struct
from collections.abc import Callable
from typing import Any

from dominfer.errors import IngestError
from dominfer.ingest.transforms import TransformColumns

Decoder = Callable[[bytes, int], None]
"""Decodes one message (its bytes and log time) and appends its transforms."""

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
_NS = 1_000_000_000
_BASE = 4  # CDR alignment counts from the end of the 4-byte encapsulation header
_ENDIAN = {b"\x00\x00": ">", b"\x00\x01": "<"}  # CDR_BE, CDR_LE


def canonical(schema_name: str) -> str | None:
    """The accepted type ``schema_name`` names (with or without ``/msg/``), or None."""
    return _ALIASES.get(schema_name)


def decoder(
    message_encoding: str, schema: Any, topic: int, name: str, columns: TransformColumns
) -> Decoder | None:
    """A decoder for messages of ``schema`` (an MCAP Schema record), or None if not accepted.

    ``topic`` is the topic's code in ``columns``; ``name`` the object a ``PoseStamped`` poses.
    """
    if message_encoding != "cdr" or schema is None:
        return None
    kind = canonical(schema.name)
    if kind is None or schema.encoding not in ("ros2msg", "ros2idl"):
        return None
    add = columns.add
    if kind == TF_MESSAGE:

        def decode_tf(data: bytes, log_time: int) -> None:
            try:
                _tf_message(data, topic, log_time, add)
            except (struct.error, UnicodeDecodeError) as exc:
                raise IngestError(f"message is not a CDR {TF_MESSAGE} ({exc})") from None

        return decode_tf

    def decode_pose(data: bytes, log_time: int) -> None:
        try:
            _pose_stamped(data, topic, name, log_time, add)
        except (struct.error, UnicodeDecodeError) as exc:
            raise IngestError(f"message is not a CDR {POSE_STAMPED} ({exc})") from None

    return decode_pose


def _endian(data: bytes) -> str:
    kind = _ENDIAN.get(bytes(data[:2]))
    if kind is None:
        raise IngestError(
            f"CDR encapsulation {bytes(data[:2]).hex()} is not plain CDR (0000 or 0001); "
            "XCDR2 and other encapsulations are not read"
        )
    return kind


def _align(pos: int, size: int) -> int:
    return _BASE + (pos - _BASE + size - 1) // size * size


def _string(data: bytes, pos: int, fmt: str) -> tuple[str, int]:
    """A CDR string at ``pos`` (4-aligned): its text and the position after it."""
    pos = _align(pos, 4)
    (length,) = struct.unpack_from(fmt, data, pos)
    pos += 4
    end = pos + length
    if end > len(data):
        raise struct.error(f"string of {length} bytes runs past the end of the message")
    text = bytes(data[pos : end - 1]).decode("utf-8") if length else ""
    return text, end


def _header(data: bytes, pos: int, e: str) -> tuple[int, str, int]:
    """A std_msgs/Header at ``pos``: stamp (ns), frame_id, and the position after it."""
    pos = _align(pos, 4)
    sec, nanosec = struct.unpack_from(e + "iI", data, pos)
    frame, pos = _string(data, pos + 8, e + "I")
    return sec * _NS + nanosec, frame, pos


def _tf_message(data: bytes, topic: int, log_time: int, add: Callable[..., None]) -> None:
    e = _endian(data)
    (count,) = struct.unpack_from(e + "I", data, _BASE)
    pose_format = e + "7d"
    pos = _BASE + 4
    for _ in range(count):
        t, parent, pos = _header(data, pos, e)
        child, pos = _string(data, pos, e + "I")
        if not parent or not child:
            raise IngestError(
                f"a transform has header.frame_id {parent!r} and child_frame_id {child!r}: "
                "both must be non-empty frame names"
            )
        pos = _align(pos, 8)
        add(topic, t or log_time, parent, child, struct.unpack_from(pose_format, data, pos))
        pos += 56


def _pose_stamped(
    data: bytes, topic: int, name: str, log_time: int, add: Callable[..., None]
) -> None:
    e = _endian(data)
    t, parent, pos = _header(data, _BASE, e)
    if not parent:
        raise IngestError(
            "header.frame_id is empty: a pose must say which frame it is given in "
            "(set header.frame_id when recording)"
        )
    pos = _align(pos, 8)
    add(topic, t or log_time, parent, name, struct.unpack_from(e + "7d", data, pos))
