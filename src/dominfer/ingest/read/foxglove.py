"""Decoders of Foxglove pose messages, in protobuf and in JSON, into transform rows.

Accepted schemas: ``foxglove.FrameTransforms``, ``foxglove.FrameTransform``,
``foxglove.PoseInFrame`` and ``foxglove.PosesInFrame``, with message encoding ``protobuf``
(schema encoding ``protobuf``: the file's own descriptors are used) or ``json`` (schema
encoding ``jsonschema``). JSON messages use Foxglove's field names: ``timestamp {sec, nsec}``,
``parent_frame_id``, ``child_frame_id``, ``translation {x, y, z}``, ``rotation {x, y, z, w}``
(the older nesting under ``transform`` is read too); ``PoseInFrame`` has ``timestamp``,
``frame_id`` and ``pose {position, orientation}``, ``PosesInFrame`` the same with ``poses``.

A ``PoseInFrame`` is the pose of one object, named by the reader (the topic's last path element
by default), in frame ``frame_id``; the i-th pose of a ``PosesInFrame`` is object ``names[i]``,
or ``name_i`` when one name is given. A timestamp of zero means the message's log time.

Each decoder appends to a :class:`~dominfer.ingest.read.transforms.TransformColumns`; a message that
is not what its schema says is a :class:`~dominfer.ingest.read.transforms.MessageError` wrapping a
bare :class:`~dominfer.errors.IngestError` (the reader adds file, topic and time). Protobuf
``FrameTransforms``, the messages of dominfer's own logs, are decoded many at once
(:mod:`dominfer.ingest.read.protobuf_frames`); the others one by one.
"""

from __future__ import annotations

import importlib
import json
from collections.abc import Callable
from typing import Any

from dominfer.errors import IngestError
from dominfer.ingest.read.protobuf_frames import FrameTransformsDecoder, Row, has_foxglove_layout
from dominfer.ingest.read.transforms import (
    BatchDecoder,
    Decoder,
    Pose7,
    TransformColumns,
    each,
    nth_name,
    stamp_ns,
)

FRAME_TRANSFORMS = "foxglove.FrameTransforms"
FRAME_TRANSFORM = "foxglove.FrameTransform"
POSE_IN_FRAME = "foxglove.PoseInFrame"
POSES_IN_FRAME = "foxglove.PosesInFrame"
SCHEMAS = (FRAME_TRANSFORMS, FRAME_TRANSFORM, POSE_IN_FRAME, POSES_IN_FRAME)
"""The Foxglove pose schemas the readers accept."""

NAMED_SCHEMAS = (POSE_IN_FRAME, POSES_IN_FRAME)
"""Schemas whose messages do not name the object they pose: the reader names it."""


def names_object(schema_name: str) -> bool:
    """Whether messages of ``schema_name`` pose an object the reader must name."""
    return schema_name in NAMED_SCHEMAS


def decoder(
    message_encoding: str,
    schema: Any,
    topic: int,
    names: str | tuple[str, ...],
    columns: TransformColumns,
) -> BatchDecoder | None:
    """A decoder for messages of ``schema`` (an MCAP Schema record), or None if not accepted.

    ``topic`` is the topic's code in ``columns``; ``names`` the object name(s) of a
    ``PoseInFrame`` / ``PosesInFrame`` topic.
    """
    if schema is None or schema.name not in SCHEMAS:
        return None
    if message_encoding == "protobuf" and schema.encoding == "protobuf":
        parse = _protobuf_parser(schema)
        if schema.name == FRAME_TRANSFORMS and has_foxglove_layout(schema):
            return FrameTransformsDecoder(topic, columns, _pb_rows(parse))
        make = _PROTOBUF[schema.name]
    elif message_encoding == "json" and schema.encoding in ("jsonschema", ""):
        parse = _parse_json
        make = _JSON[schema.name]
    else:
        return None
    return each(make(parse, topic, names, columns))


def _protobuf_parser(schema: Any) -> Callable[[bytes], Any]:
    """Parses messages with the classes built from the file's own descriptors."""
    from mcap_protobuf.decoder import DecoderFactory

    # imported by name so that the type checker needs no protobuf stubs
    decode_error: type[Exception] = importlib.import_module("google.protobuf.message").DecodeError

    try:
        parse = DecoderFactory().decoder_for("protobuf", schema)
    except Exception as exc:  # the descriptor set is the file's, and may be anything
        raise IngestError(f"schema {schema.name!r} does not load: {exc}") from None
    if parse is None:  # pragma: no cover - the encodings were checked above
        raise IngestError(f"schema {schema.name!r} is not a protobuf schema")

    def checked(data: bytes) -> Any:
        try:
            return parse(data)
        except decode_error as exc:
            raise IngestError(f"message does not parse as {schema.name}: {exc}") from None

    return checked


# --- protobuf ----------------------------------------------------------------------------------


def _pb_frame_transforms(
    parse: Callable[[bytes], Any], topic: int, names: object, columns: TransformColumns
) -> Decoder:
    rows = _pb_rows(parse)

    def decode(data: bytes, log_time: int) -> None:
        for t, parent, child, pose in rows(data, log_time):
            columns.add(topic, t, parent, child, pose)

    return decode


def _pb_rows(parse: Callable[[bytes], Any]) -> Callable[[bytes, int], list[Row]]:
    """The transforms of one FrameTransforms message, as rows."""

    def rows(data: bytes, log_time: int) -> list[Row]:
        out = []
        for tf in parse(data).transforms:
            parent, child = tf.parent_frame_id, tf.child_frame_id
            if not parent or not child:
                raise IngestError(_no_frame_id(parent, child))
            stamp, tr, rot = tf.timestamp, tf.translation, tf.rotation
            t = stamp_ns(stamp.seconds, stamp.nanos, log_time)
            out.append((t, parent, child, (tr.x, tr.y, tr.z, rot.x, rot.y, rot.z, rot.w)))
        return out

    return rows


def _pb_frame_transform(
    parse: Callable[[bytes], Any], topic: int, names: object, columns: TransformColumns
) -> Decoder:
    add = columns.add

    def decode(data: bytes, log_time: int) -> None:
        _pb_transform(parse(data), topic, log_time, add)

    return decode


def _pb_transform(tf: Any, topic: int, log_time: int, add: Callable[..., None]) -> None:
    parent, child = tf.parent_frame_id, tf.child_frame_id
    if not parent or not child:
        raise IngestError(_no_frame_id(parent, child))
    stamp = tf.timestamp
    tr, rot = tf.translation, tf.rotation
    add(
        topic,
        stamp_ns(stamp.seconds, stamp.nanos, log_time),
        parent,
        child,
        (tr.x, tr.y, tr.z, rot.x, rot.y, rot.z, rot.w),
    )


def _pb_pose_in_frame(
    parse: Callable[[bytes], Any],
    topic: int,
    names: str | tuple[str, ...],
    columns: TransformColumns,
) -> Decoder:
    add = columns.add
    name = names if isinstance(names, str) else names[0]

    def decode(data: bytes, log_time: int) -> None:
        msg = parse(data)
        parent = _frame_id(msg.frame_id)
        stamp = msg.timestamp
        p, q = msg.pose.position, msg.pose.orientation
        add(
            topic,
            stamp_ns(stamp.seconds, stamp.nanos, log_time),
            parent,
            name,
            (p.x, p.y, p.z, q.x, q.y, q.z, q.w),
        )

    return decode


def _pb_poses_in_frame(
    parse: Callable[[bytes], Any],
    topic: int,
    names: str | tuple[str, ...],
    columns: TransformColumns,
) -> Decoder:
    add = columns.add

    def decode(data: bytes, log_time: int) -> None:
        msg = parse(data)
        parent = _frame_id(msg.frame_id)
        stamp = msg.timestamp
        t = stamp_ns(stamp.seconds, stamp.nanos, log_time)
        for i, pose in enumerate(msg.poses):
            p, q = pose.position, pose.orientation
            add(topic, t, parent, nth_name(names, i), (p.x, p.y, p.z, q.x, q.y, q.z, q.w))

    return decode


# --- JSON --------------------------------------------------------------------------------------


def _parse_json(data: bytes) -> Any:
    try:
        return json.loads(data)
    except (UnicodeDecodeError, ValueError) as exc:
        shown = bytes(data[:60])
        raise IngestError(f"message is not valid JSON ({exc}): {shown!r}") from None
    except RecursionError:
        raise IngestError("message is JSON nested too deeply to read") from None


def _js_frame_transforms(
    parse: Callable[[bytes], Any], topic: int, names: object, columns: TransformColumns
) -> Decoder:
    add = columns.add

    def decode(data: bytes, log_time: int) -> None:
        transforms = _get(_object(parse(data), "message"), "transforms")
        if not isinstance(transforms, list):
            raise IngestError(f"'transforms' must be a JSON list, got {_shown(transforms)}")
        for i, tf in enumerate(transforms):
            _js_transform(_object(tf, f"transforms[{i}]"), topic, log_time, add)

    return decode


def _js_frame_transform(
    parse: Callable[[bytes], Any], topic: int, names: object, columns: TransformColumns
) -> Decoder:
    add = columns.add

    def decode(data: bytes, log_time: int) -> None:
        _js_transform(_object(parse(data), "message"), topic, log_time, add)

    return decode


def _js_transform(tf: dict[str, Any], topic: int, log_time: int, add: Callable[..., None]) -> None:
    parent, child = tf.get("parent_frame_id"), tf.get("child_frame_id")
    if not isinstance(parent, str) or not isinstance(child, str) or not parent or not child:
        raise IngestError(_no_frame_id(parent, child))
    body = (
        tf
        if "translation" in tf or "transform" not in tf
        else _object(tf["transform"], "transform")
    )
    t = _js_time(tf.get("timestamp"), log_time)
    add(topic, t, parent, child, _js_vector(body, "translation") + _js_quaternion(body, "rotation"))


def _js_pose_in_frame(
    parse: Callable[[bytes], Any],
    topic: int,
    names: str | tuple[str, ...],
    columns: TransformColumns,
) -> Decoder:
    add = columns.add
    name = names if isinstance(names, str) else names[0]

    def decode(data: bytes, log_time: int) -> None:
        msg = _object(parse(data), "message")
        parent = _frame_id(msg.get("frame_id"))
        pose = _object(_get(msg, "pose"), "pose")
        t = _js_time(msg.get("timestamp"), log_time)
        add(topic, t, parent, name, _js_pose(pose))

    return decode


def _js_poses_in_frame(
    parse: Callable[[bytes], Any],
    topic: int,
    names: str | tuple[str, ...],
    columns: TransformColumns,
) -> Decoder:
    add = columns.add

    def decode(data: bytes, log_time: int) -> None:
        msg = _object(parse(data), "message")
        parent = _frame_id(msg.get("frame_id"))
        poses = _get(msg, "poses")
        if not isinstance(poses, list):
            raise IngestError(f"'poses' must be a JSON list, got {_shown(poses)}")
        t = _js_time(msg.get("timestamp"), log_time)
        for i, pose in enumerate(poses):
            add(topic, t, parent, nth_name(names, i), _js_pose(_object(pose, f"poses[{i}]")))

    return decode


def _js_pose(pose: dict[str, Any]) -> Pose7:
    return _js_vector(pose, "position") + _js_quaternion(pose, "orientation")


def _js_time(stamp: object, log_time: int) -> int:
    """A Foxglove JSON time ``{sec, nsec}`` in nanoseconds; absent or zero: ``log_time``."""
    if stamp is None:
        return log_time
    stamp = _object(stamp, "timestamp")
    sec, nsec = stamp.get("sec", 0), stamp.get("nsec", 0)
    for key, value in (("sec", sec), ("nsec", nsec)):
        if type(value) is not int:
            raise IngestError(f"timestamp.{key} must be an integer, got {_shown(value)}")
    return stamp_ns(sec, nsec, log_time)


def _js_vector(obj: dict[str, Any], key: str) -> tuple[float, float, float]:
    v = _object(_get(obj, key), key)
    return (_number(v, key, "x"), _number(v, key, "y"), _number(v, key, "z"))


def _js_quaternion(obj: dict[str, Any], key: str) -> tuple[float, float, float, float]:
    q = _object(_get(obj, key), key)
    return (_number(q, key, "x"), _number(q, key, "y"), _number(q, key, "z"), _number(q, key, "w"))


def _number(obj: dict[str, Any], key: str, axis: str) -> float:
    value = obj.get(axis)
    kind = type(value)
    if kind is float or kind is int:
        return float(value)  # type: ignore[arg-type]
    raise IngestError(f"{key}.{axis} must be a number, got {_shown(value)}")


def _get(obj: dict[str, Any], key: str) -> Any:
    try:
        return obj[key]
    except KeyError:
        known = ", ".join(sorted(map(str, obj))) or "none"
        raise IngestError(f"message has no {key!r} (its keys: {_shown(known)})") from None


def _object(value: object, what: str) -> dict[str, Any]:
    if not isinstance(value, dict):
        raise IngestError(f"{what} must be a JSON object, got {_shown(value)}")
    return value


# --- shared ------------------------------------------------------------------------------------


def _frame_id(value: object) -> str:
    if not isinstance(value, str) or not value:
        raise IngestError(
            f"frame_id is {_shown(value)}: a pose must say which frame it is given in "
            "(set frame_id when recording)"
        )
    return value


def _no_frame_id(parent: object, child: object) -> str:
    return (
        f"a transform has parent_frame_id {_shown(parent)} and child_frame_id {_shown(child)}: "
        "both must be "
        "non-empty frame names"
    )


def _shown(value: object, limit: int = 80) -> str:
    """``repr(value)`` for an error message, cut to about ``limit`` characters."""
    try:
        text = repr(value)
    except RecursionError:
        text = f"<{type(value).__name__} nested too deeply to show>"
    return text if len(text) <= limit else text[: limit - 3] + "..."


_Maker = Callable[[Callable[[bytes], Any], int, "str | tuple[str, ...]", TransformColumns], Decoder]

_PROTOBUF: dict[str, _Maker] = {
    FRAME_TRANSFORMS: _pb_frame_transforms,
    FRAME_TRANSFORM: _pb_frame_transform,
    POSE_IN_FRAME: _pb_pose_in_frame,
    POSES_IN_FRAME: _pb_poses_in_frame,
}
_JSON: dict[str, _Maker] = {
    FRAME_TRANSFORMS: _js_frame_transforms,
    FRAME_TRANSFORM: _js_frame_transform,
    POSE_IN_FRAME: _js_pose_in_frame,
    POSES_IN_FRAME: _js_poses_in_frame,
}
