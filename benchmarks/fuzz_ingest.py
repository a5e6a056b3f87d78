"""Fuzz ingest: N mutated logs, each ingested in its own process with a time limit.

    .venv/bin/python benchmarks/fuzz_ingest.py N [--seed 0] [--jobs 2] [--timeout 30]
        [--memory-gib 4] [--keep DIR]

Builds a few small seed logs (a pick-and-stack scene: protobuf with zstd, labelled and not, JSON
with lz4, ROS 2, without chunks; ROS 1 bags uncompressed, bz2 and lz4 and a rosbag2 .db3 file,
written with rosbags' writers), then makes N mutants of them: byte flips, random bytes,
truncation, span deletion, duplication and insertion, splices of two logs, record lengths of
MCAP and bag records set large; and structured edits written as proper logs: NaN and infinite
poses, zero and unnormalized quaternions, time going back, duplicated messages, objects
vanishing, stamps decades off or beyond 2262, wrong message and schema encodings (a bag's
definition MD5), garbage payloads and descriptors, deeply nested and malformed JSON in the
scene, /properties and /actions, bad labels; rosbag2 folders whose metadata.yaml is mutated;
and empty, text and random files, and files of a container's magic bytes alone.

Each mutant is ingested (``dominfer.ingest.ingest``, then ``write_outputs``) in a fresh process
(forked, at most ``--jobs`` at a time) under a wall-clock limit and an address-space limit, and
ends as one of: **ok**; **typed error** (a ``DominferError``); **crash** (any other exception,
MemoryError included); **hang** (killed at the time limit); **signal** (the process died from a
signal). Prints the counts, per mutation too, and the first crashes with where they were raised;
``--keep DIR`` saves the inputs that crashed, hung or died. Exit status 1 if any did.
"""

from __future__ import annotations

import argparse
import json
import math
import multiprocessing
import os
import random
import resource
import shutil
import struct
import tempfile
import time
import traceback
from collections import Counter, defaultdict
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from multiprocessing.connection import Connection, wait
from pathlib import Path
from typing import Any

SECOND = 1_000_000_000
CENTURY = 100 * 365 * 86400 * SECOND
OUTCOMES = ("ok", "typed error", "crash", "hang", "signal")
Pose = tuple[tuple[float, float, float], tuple[float, float, float, float]]

# --- seed logs ---------------------------------------------------------------------------------


@dataclass
class Spec:
    """What a generated log holds, and how it is written."""

    ticks: list[tuple[int, dict[str, Pose]]]  # (time, frame → pose) per /tf message
    widths: list[tuple[int, float]]  # gripper width samples
    labels: list[tuple[str, tuple[str, ...], int, int]] = field(default_factory=list)
    fmt: str = "protobuf"  # protobuf | json | ros2 | ros1-bag | db3
    compression: str = "zstd"  # zstd | lz4 | none (MCAP); none | bz2 | lz4 (bags)
    chunked: bool = True
    chunk_size: int = 4096
    scene: dict[str, str] | None = None  # the dominfer.scene record; None: the default scene
    stamps: dict[int, int] = field(default_factory=dict)  # message index → stamp inside it
    log_times: dict[int, int] = field(default_factory=dict)  # message index → log time
    frame_stamp: dict[str, int] = field(default_factory=dict)  # frame → stamp offset (ns)
    encoding: str | None = None  # the /tf channel's message encoding, if not the format's
    schema_encoding: str | None = None
    schema_data: Callable[[bytes], bytes] | None = None  # edits the /tf schema's data
    payload: Callable[[int, bytes], bytes] | None = None  # edits message i's bytes
    properties_raw: list[bytes] = field(default_factory=list)  # extra /properties payloads
    actions_raw: list[bytes] = field(default_factory=list)  # extra /actions payloads
    duplicate: frozenset[int] = frozenset()  # messages written twice


OBJECTS = (
    ("table", "table", (0.9, 1.2, 0.05), True),
    ("block0", "block", (0.04, 0.04, 0.04), False),
    ("block1", "block", (0.05, 0.05, 0.05), False),
)


def scene_record() -> dict[str, str]:
    from dominfer.log_format import SceneInfo, SceneObject

    objects = tuple(SceneObject(n, t, s, fixture=f) for n, t, s, f in OBJECTS)
    return SceneInfo(objects, task="fuzz", seed=0).to_metadata()


def stacking(rate: float = 30.0, seconds: float = 2.5) -> Spec:
    """block0 picked from the table and stacked on block1, with the gripper."""
    ticks, widths = [], []
    n = round(rate * seconds)
    down = (1.0, 0.0, 0.0, 0.0)
    for k in range(n):
        t = round(k * SECOND / rate)
        s = k / (n - 1)  # 0 … 1
        if s < 0.3:  # reach over block0
            g = (0.4, -0.1 + 0.0, 0.3 - 0.7 * s)
            held = False
        elif s < 0.7:  # carry it over block1
            u = (s - 0.3) / 0.4
            g = (0.4, -0.1 + 0.3 * u, 0.09 + 0.1 * math.sin(math.pi * u))
            held = True
        else:  # release and rise
            g = (0.4, 0.2, 0.09 + 0.5 * (s - 0.7))
            held = False
        block0 = ((g[0], g[1], g[2] - 0.05), (0.0, 0.0, 0.0, 1.0)) if held else None
        if block0 is None:
            block0 = (((0.4, -0.1, 0.02), (0.0, 0.0, 0.0, 1.0)) if s < 0.5
                      else ((0.4, 0.2, 0.07), (0.0, 0.0, 0.0, 1.0)))  # fmt: skip
        ticks.append(
            (
                t,
                {
                    "table": ((0.6, 0.0, -0.025), (0.0, 0.0, 0.0, 1.0)),
                    "block0": block0,
                    "block1": ((0.4, 0.2, 0.025), (0.0, 0.0, 0.0, 1.0)),
                    "gripper": (g, down),
                },
            )
        )
        widths.append((t, 0.04 if held else 0.08))
    third = ticks[n // 3][0]
    labels = [("pick", ("block0",), 0, third), ("stack", ("block0", "block1"), third, ticks[-1][0])]
    return Spec(ticks, widths, labels)


def seeds() -> dict[str, Spec]:
    base = stacking()
    return {
        "protobuf-zstd": base,
        "protobuf-unlabelled": replace(base, labels=[]),
        "json-lz4": replace(base, fmt="json", compression="lz4"),
        "ros2": replace(base, fmt="ros2", compression="lz4", labels=[]),
        "protobuf-unchunked": replace(base, chunked=False, compression="none"),
        "ros1-bag": replace(base, fmt="ros1-bag", compression="none", chunk_size=2048),
        "ros1-bag-bz2": replace(base, fmt="ros1-bag", compression="bz2", labels=[]),
        "ros1-bag-lz4": replace(base, fmt="ros1-bag", compression="lz4", chunk_size=2048),
        "db3": replace(base, fmt="db3", compression="none"),
    }


SCENELESS = ("ros1-bag", "db3")
"""Formats without a scene record: their cases are read with the seeds' scene given."""


def write(spec: Spec, path: Path) -> None:
    """Write ``spec`` as a log at ``path``: MCAP, a ROS 1 bag or a rosbag2 .db3 file."""
    from mcap.writer import CompressionType, Writer

    if spec.fmt in SCENELESS:
        _write_ros(spec, path)
        return

    compression = {
        "zstd": CompressionType.ZSTD,
        "lz4": CompressionType.LZ4,
        "none": CompressionType.NONE,
    }[spec.compression]
    with path.open("wb") as f:
        if spec.fmt == "ros2":
            from mcap_ros2.writer import Writer as Ros2Writer

            ros = Ros2Writer(f, chunk_size=spec.chunk_size, compression=compression)
            ros.add_metadata("dominfer.scene", spec.scene or scene_record())
            _write_ros2(ros, spec)
            ros.finish()
            return
        writer = Writer(
            f, chunk_size=spec.chunk_size, compression=compression, use_chunking=spec.chunked
        )
        writer.start(profile="", library="fuzz")
        writer.add_metadata("dominfer.scene", spec.scene or scene_record())
        _write_foxglove(writer, spec)
        writer.finish()


def _stamp(spec: Spec, i: int, frame: str, t: int) -> int:
    return spec.stamps.get(i, t) + spec.frame_stamp.get(frame, 0)


def _write_foxglove(writer: Any, spec: Spec) -> None:
    from foxglove_schemas_protobuf.FrameTransforms_pb2 import FrameTransforms
    from mcap_protobuf.schema import build_file_descriptor_set

    if spec.fmt == "protobuf":
        data = build_file_descriptor_set(FrameTransforms).SerializeToString()
        encoding, message_encoding = "protobuf", "protobuf"
    else:
        data, encoding, message_encoding = b"{}", "jsonschema", "json"
    if spec.schema_data is not None:
        data = spec.schema_data(data)
    schema = writer.register_schema(
        "foxglove.FrameTransforms", spec.schema_encoding or encoding, data
    )
    tf = writer.register_channel("/tf", spec.encoding or message_encoding, schema)
    props_schema = writer.register_schema("dominfer.PropertySample", "jsonschema", b"{}")
    props = writer.register_channel("/properties", "json", props_schema)
    actions_schema = writer.register_schema("dominfer.ActionLabel", "jsonschema", b"{}")
    actions = writer.register_channel("/actions", "json", actions_schema)
    for i, (t, poses) in enumerate(spec.ticks):
        if spec.fmt == "protobuf":
            message = FrameTransforms()
            for frame, (p, q) in poses.items():
                x = message.transforms.add()
                stamp = _stamp(spec, i, frame, t)
                x.timestamp.seconds, x.timestamp.nanos = _split(stamp)
                x.parent_frame_id, x.child_frame_id = "world", frame
                x.translation.x, x.translation.y, x.translation.z = p
                x.rotation.x, x.rotation.y, x.rotation.z, x.rotation.w = q
            payload = message.SerializeToString()
        else:
            payload = json.dumps(
                {
                    "transforms": [
                        {
                            "timestamp": dict(
                                zip(("sec", "nsec"), _split(_stamp(spec, i, f, t)), strict=True)
                            ),
                            "parent_frame_id": "world",
                            "child_frame_id": f,
                            "translation": dict(zip("xyz", p, strict=True)),
                            "rotation": dict(zip("xyzw", q, strict=True)),
                        }
                        for f, (p, q) in poses.items()
                    ]
                }
            ).encode()
        if spec.payload is not None:
            payload = spec.payload(i, payload)
        log_time = spec.log_times.get(i, t)
        for _ in range(2 if i in spec.duplicate else 1):
            writer.add_message(tf, log_time, payload, log_time)
    for t, width in spec.widths:
        body = json.dumps({"t_ns": t, "values": {"gripper": {"width": width}}}).encode()
        writer.add_message(props, t, body, t)
    for raw in spec.properties_raw:
        writer.add_message(props, spec.ticks[-1][0], raw, spec.ticks[-1][0])
    for name, arguments, start, end in spec.labels:
        body = json.dumps(
            {"name": name, "arguments": list(arguments), "start_ns": start, "end_ns": end}
        ).encode()
        writer.add_message(actions, start, body, start)
    for raw in spec.actions_raw:
        writer.add_message(actions, 0, raw, 0)


def _write_ros2(writer: Any, spec: Spec) -> None:
    from dominfer.log_format import ROS2_TF_DEFINITION, ROS2_TF_MESSAGE

    schema = writer.register_msgdef(ROS2_TF_MESSAGE, ROS2_TF_DEFINITION)
    for i, (t, poses) in enumerate(spec.ticks):
        transforms = []
        for f, (p, q) in poses.items():
            sec, nanosec = _split(_stamp(spec, i, f, t))
            transforms.append(
                {
                    "header": {
                        "stamp": {"sec": max(-(2**31), min(sec, 2**31 - 1)), "nanosec": nanosec},
                        "frame_id": "world",
                    },
                    "child_frame_id": f,
                    "transform": {
                        "translation": dict(zip("xyz", p, strict=True)),
                        "rotation": dict(zip("xyzw", q, strict=True)),
                    },
                }
            )
        log_time = spec.log_times.get(i, t)
        for _ in range(2 if i in spec.duplicate else 1):
            writer.write_message("/tf", schema, {"transforms": transforms}, log_time, log_time)


def _split(t_ns: int) -> tuple[int, int]:
    return t_ns // SECOND, t_ns % SECOND


def _write_ros(spec: Spec, path: Path) -> None:
    """``spec`` as a ROS 1 bag or a rosbag2 .db3 file, by rosbags' writers; poses, properties and
    labels as ROS messages (TFMessage, and dominfer's JSON in std_msgs/String)."""
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    ros1 = spec.fmt == "ros1-bag"
    tf_type, text = "tf2_msgs/msg/TFMessage", "std_msgs/msg/String"
    store = get_typestore(Stores.ROS1_NOETIC if ros1 else Stores.ROS2_HUMBLE)
    if ros1:
        store.register(get_types_from_msg("geometry_msgs/TransformStamped[] transforms", tf_type))
    types = store.types
    serialize = store.serialize_ros1 if ros1 else store.serialize_cdr

    def tf_message(i: int, t: int, poses: dict[str, Pose]) -> bytes:
        items = []
        for f, (p, q) in poses.items():
            sec, nanosec = _split(_stamp(spec, i, f, t))
            stamp = types["builtin_interfaces/msg/Time"](sec, nanosec)
            header = (
                types["std_msgs/msg/Header"](i, stamp, "world")
                if ros1
                else types["std_msgs/msg/Header"](stamp, "world")
            )
            transform = types["geometry_msgs/msg/Transform"](
                types["geometry_msgs/msg/Vector3"](*p), types["geometry_msgs/msg/Quaternion"](*q)
            )
            items.append(types["geometry_msgs/msg/TransformStamped"](header, f, transform))
        return bytes(serialize(types[tf_type](items), tf_type))

    def string(body: bytes) -> bytes:
        return bytes(serialize(types[text](body.decode("utf-8", "replace")), text))

    messages: list[tuple[str, int, bytes]] = []
    for i, (t, poses) in enumerate(spec.ticks):
        payload = tf_message(i, t, poses)
        if spec.payload is not None:
            payload = spec.payload(i, payload)
        log_time = spec.log_times.get(i, t)
        messages += [("/tf", log_time, payload)] * (2 if i in spec.duplicate else 1)
    for t, width in spec.widths:
        body = json.dumps({"t_ns": t, "values": {"gripper": {"width": width}}}).encode()
        messages.append(("/properties", t, string(body)))
    end = spec.ticks[-1][0]
    messages += [("/properties", end, string(raw)) for raw in spec.properties_raw]
    for name, arguments, start, stop in spec.labels:
        body = json.dumps(
            {"name": name, "arguments": list(arguments), "start_ns": start, "end_ns": stop}
        ).encode()
        messages.append(("/actions", start, string(body)))
    messages += [("/actions", 0, string(raw)) for raw in spec.actions_raw]
    kinds = {"/tf": tf_type, "/properties": text, "/actions": text}
    if ros1:
        _write_bag(spec, path, store, kinds, messages)
    else:
        _write_db3(path, store, kinds, messages)


def _write_bag(
    spec: Spec, path: Path, store: Any, kinds: dict[str, str], messages: list[Any]
) -> None:
    from rosbags.rosbag1 import Writer

    path.unlink(missing_ok=True)
    writer = Writer(path)
    if spec.compression != "none":
        writer.set_compression(getattr(Writer.CompressionFormat, spec.compression.upper()))
    writer.chunk_threshold = spec.chunk_size
    with writer:
        connections = {}
        for topic, kind in kinds.items():
            definition, md5 = store.generate_msgdef(kind)
            if topic == "/tf" and spec.encoding is not None:  # "wrong encoding": another layout
                md5 = "0" * 32
            if topic == "/tf" and spec.schema_data is not None:
                definition = spec.schema_data(definition.encode()).decode("utf-8", "replace")
            connections[topic] = writer.add_connection(topic, kind, msgdef=definition, md5sum=md5)
        for topic, log_time, data in messages:
            writer.write(connections[topic], log_time, data)


def _write_db3(path: Path, store: Any, kinds: dict[str, str], messages: list[Any]) -> None:
    from rosbags.rosbag2 import Writer

    with tempfile.TemporaryDirectory() as tmp:
        with Writer(Path(tmp) / "bag", version=9) as writer:
            connections = {
                topic: writer.add_connection(topic, kind, typestore=store)
                for topic, kind in kinds.items()
            }
            for topic, log_time, data in messages:
                writer.write(connections[topic], log_time, data)
        (db3,) = (Path(tmp) / "bag").glob("*.db3")
        shutil.copy(db3, path)


# --- mutations ---------------------------------------------------------------------------------


Bytes = Callable[[random.Random, bytes, bytes], bytes]  # (rng, this seed, another seed) → bytes
Edit = Callable[[random.Random, Spec], Spec]


def _flip(rng: random.Random, data: bytes, _: bytes) -> bytes:
    out = bytearray(data)
    for _ in range(rng.choice((1, 1, 2, 4, 16))):
        out[rng.randrange(len(out))] ^= 1 << rng.randrange(8)
    return bytes(out)


def _random_bytes(rng: random.Random, data: bytes, _: bytes) -> bytes:
    out = bytearray(data)
    at = rng.randrange(len(out))
    for i in range(at, min(len(out), at + rng.choice((1, 4, 8, 32)))):
        out[i] = rng.choice((0, 0xFF, 0x7F, 0x80, rng.randrange(256)))
    return bytes(out)


def _truncate(rng: random.Random, data: bytes, _: bytes) -> bytes:
    return data[: rng.randrange(len(data))]


def _delete(rng: random.Random, data: bytes, _: bytes) -> bytes:
    at = rng.randrange(len(data))
    return data[:at] + data[at + rng.randrange(1, 600) :]


def _duplicate(rng: random.Random, data: bytes, _: bytes) -> bytes:
    at = rng.randrange(len(data))
    span = data[at : at + rng.randrange(1, 600)]
    to = rng.randrange(len(data))
    return data[:to] + span + data[to:]


def _insert(rng: random.Random, data: bytes, _: bytes) -> bytes:
    to = rng.randrange(len(data))
    return data[:to] + rng.randbytes(rng.randrange(1, 64)) + data[to:]


def _splice(rng: random.Random, data: bytes, other: bytes) -> bytes:
    return data[: rng.randrange(len(data))] + other[rng.randrange(len(other)) :]


def _length_field(rng: random.Random, data: bytes, _: bytes) -> bytes:
    """A record's 8-byte length (at a random record boundary) set to something large."""
    out = bytearray(data)
    pos, starts = 8, []
    while pos + 9 <= len(out):
        starts.append(pos)
        (length,) = struct.unpack_from("<Q", out, pos + 1)
        pos += 9 + length
    at = rng.choice(starts)
    value = rng.choice((2**63, 2**64 - 1, 2**40, len(data), 0))
    out[at + 1 : at + 9] = struct.pack("<Q", value)
    return bytes(out)


def _bag_length_field(rng: random.Random, data: bytes, _: bytes) -> bytes:
    """A bag record's 4-byte header or data length (at a random record boundary) set large."""
    if not data.startswith(b"#ROSBAG"):
        return _length_field(rng, data, data)
    out = bytearray(data)
    pos, fields = 13, []
    while pos + 8 <= len(out):
        (head,) = struct.unpack_from("<I", out, pos)
        if pos + 8 + head > len(out):
            break
        (length,) = struct.unpack_from("<I", out, pos + 4 + head)
        fields += [pos, pos + 4 + head]
        pos += 8 + head + length
    if not fields:
        return data
    at = rng.choice(fields)
    out[at : at + 4] = struct.pack("<I", rng.choice((2**32 - 1, 2**31, len(data), 0, 1)))
    return bytes(out)


BYTE_MUTATIONS: dict[str, Bytes] = {
    "flip bits": _flip,
    "random bytes": _random_bytes,
    "truncate": _truncate,
    "delete span": _delete,
    "duplicate span": _duplicate,
    "insert bytes": _insert,
    "splice": _splice,
    "record length": _length_field,
    "bag record length": _bag_length_field,
}


def _poses(spec: Spec, change: Callable[[random.Random, Pose], Pose], rng: random.Random) -> Spec:
    ticks = [(t, dict(p)) for t, p in spec.ticks]
    for _ in range(rng.choice((1, 3, 20))):
        _, poses = rng.choice(ticks)
        frame = rng.choice(sorted(poses))
        poses[frame] = change(rng, poses[frame])
    return replace(spec, ticks=ticks)


def _nan(rng: random.Random, spec: Spec) -> Spec:
    def change(rng: random.Random, pose: Pose) -> Pose:
        values = [*pose[0], *pose[1]]
        values[rng.randrange(7)] = rng.choice((math.nan, math.inf, -math.inf))
        return (values[0], values[1], values[2]), (values[3], values[4], values[5], values[6])

    return _poses(spec, change, rng)


def _zero_quaternion(rng: random.Random, spec: Spec) -> Spec:
    return _poses(spec, lambda rng, pose: (pose[0], (0.0, 0.0, 0.0, 0.0)), rng)


def _unnormalized(rng: random.Random, spec: Spec) -> Spec:
    def change(rng: random.Random, pose: Pose) -> Pose:
        f = rng.choice((1.00001, 1.01, 1.049, 1.06, 2.0, 1e6, 1e-6))
        x, y, z, w = pose[1]
        return pose[0], (x * f, y * f, z * f, w * f)

    return _poses(spec, change, rng)


def _time_back(rng: random.Random, spec: Spec) -> Spec:
    if len(spec.ticks) < 2:
        return spec
    i = rng.randrange(1, len(spec.ticks))
    back = spec.ticks[max(0, i - rng.randrange(1, 10))][0]
    which = rng.choice(("stamp", "log", "both"))
    stamps = dict(spec.stamps)
    log_times = dict(spec.log_times)
    if which in ("stamp", "both"):
        stamps[i] = back
    if which in ("log", "both"):
        log_times[i] = back
    return replace(spec, stamps=stamps, log_times=log_times)


def _duplicated(rng: random.Random, spec: Spec) -> Spec:
    picked = rng.sample(range(len(spec.ticks)), min(len(spec.ticks), rng.choice((1, 5, 30))))
    return replace(spec, duplicate=frozenset(picked))


def _vanish(rng: random.Random, spec: Spec) -> Spec:
    frame = rng.choice(("block0", "block1", "gripper", "table"))
    start = rng.randrange(len(spec.ticks))
    end = rng.choice((len(spec.ticks), start + rng.randrange(1, 40)))
    if rng.random() < 0.2:
        start, end = 0, len(spec.ticks)  # never seen at all
    ticks = [
        (t, {f: p for f, p in poses.items() if not (f == frame and start <= i < end)})
        for i, (t, poses) in enumerate(spec.ticks)
    ]
    return replace(spec, ticks=[(t, p) for t, p in ticks if p] or ticks[:1])


def _stamp_off(rng: random.Random, spec: Spec) -> Spec:
    frame = rng.choice(("block0", "block1", "gripper"))
    offset = rng.choice(
        (68 * 365 * 86400 * SECOND, -(10**9), 2**62, 2**63, 3600 * SECOND, 20 * 86400 * SECOND)
    )
    return replace(spec, frame_stamp={frame: offset})


def _log_time_huge(rng: random.Random, spec: Spec) -> Spec:
    i = rng.randrange(len(spec.ticks))
    return replace(spec, log_times={i: rng.choice((2**63, 2**64 - 1, 2**63 - 1))})


def _wrong_encoding(rng: random.Random, spec: Spec) -> Spec:
    choice = rng.randrange(4)
    if choice == 0:
        return replace(spec, encoding=rng.choice(("json", "cdr", "protobuf", "", "ros1")))
    if choice == 1:
        return replace(spec, schema_encoding=rng.choice(("jsonschema", "protobuf", "", "ros2msg")))
    if choice == 2:
        return replace(spec, fmt="json", encoding="protobuf", schema_encoding="protobuf")
    return replace(spec, compression=rng.choice(("lz4", "none")), chunk_size=rng.choice((1, 64)))


def _garbage_payload(rng: random.Random, spec: Spec) -> Spec:
    picked = set(rng.sample(range(len(spec.ticks)), min(len(spec.ticks), rng.choice((1, 3, 10)))))
    seed = rng.randrange(2**32)

    def payload(i: int, data: bytes) -> bytes:
        if i not in picked or not data:
            return data
        local = random.Random(seed + i)
        return BYTE_MUTATIONS[local.choice(sorted(BYTE_MUTATIONS))](local, data, data) or b"\x00"

    return replace(spec, payload=payload)


def _garbage_schema(rng: random.Random, spec: Spec) -> Spec:
    seed = rng.randrange(2**32)

    def schema(data: bytes) -> bytes:
        local = random.Random(seed)
        return BYTE_MUTATIONS[local.choice(sorted(BYTE_MUTATIONS))](local, data, data)

    return replace(spec, schema_data=schema)


def _deep(depth: int) -> str:
    return "[" * depth + "]" * depth


def _bad_json(rng: random.Random, spec: Spec) -> Spec:
    depth = rng.choice((50, 5_000, 200_000))
    samples = [
        _deep(depth).encode(),
        b'{"t_ns": 1, "values": ' + _deep(depth).encode() + b"}",
        b'{"t_ns": 1e400, "values": {}}',
        b'{"t_ns": 1, "values": {"gripper": {"width": NaN}}}',
        b'{"t_ns": 1, "values": {"gripper": {"width": 1' + b"0" * rng.choice((400, 5000)) + b"}}}",
        b'{"t_ns": 99999999999999999999999, "values": {"gripper": {"width": 0.1}}}',
        b'{"t_ns": -5, "values": {}}',
        b'{"t_ns": 1, "t_ns": 2, "values": {}}',
        b'{"t_ns": 1, "values": {"": {"width": 0.1}}}',
        b'{"t_ns": 1, "values": {"gripper": {"width": "wide"}}}',
        b"\xff\xfe not utf-8",
        b"",
        b'{"name": "pick", "arguments": ["block0"], "start_ns": 5, "end_ns": 1}',
        b'{"name": "pick", "arguments": "block0", "start_ns": 0, "end_ns": 1}',
        b'{"name": "pick", "arguments": ["ghost"], "start_ns": 0, "end_ns": 10}',
        b'{"name": "pick", "arguments": ["block0"], "start_ns": 0, "end_ns": 18446744073709551616}',
        b'{"name": "", "arguments": [], "start_ns": 0, "end_ns": 1}',
    ]
    where = rng.randrange(3)
    if where == 0:
        scene = scene_record()
        key = rng.choice(("objects", "extra", "format_version", "seed"))
        scene[key] = rng.choice(
            (_deep(depth), "{" * depth, "[1e400]", "99" * 3000, "", "[{}]", '[{"name": 1}]')
        )
        return replace(spec, scene=scene)
    raw = rng.sample(samples, rng.choice((1, 3)))
    if where == 1:
        return replace(spec, properties_raw=raw)
    return replace(spec, actions_raw=raw)


def _bad_labels(rng: random.Random, spec: Spec) -> Spec:
    end = spec.ticks[-1][0]
    labels = list(spec.labels) or [("pick", ("block0",), 0, end // 2)]
    i = rng.randrange(len(labels))
    name, arguments, start, stop = labels[i]
    labels[i] = rng.choice(
        (
            (name, arguments, stop, start + 1),
            (name, ("ghost",), start, stop),
            (
                name,
                arguments,
                start + 100 * 365 * 86400 * SECOND,
                stop + 100 * 365 * 86400 * SECOND,
            ),
            (name, arguments, start, start + 1),
            ("fly", arguments, start, stop),
            (name, (), start, stop),
        )
    )
    labels += rng.sample(labels, 1)  # a label repeated, overlapping itself
    return replace(spec, labels=labels)


def _few_samples(rng: random.Random, spec: Spec) -> Spec:
    keep = rng.choice((0, 1, 2))
    return replace(spec, ticks=spec.ticks[:keep] or spec.ticks[:1], widths=spec.widths[:keep])


EDITS: dict[str, Edit] = {
    "NaN poses": _nan,
    "zero quaternion": _zero_quaternion,
    "unnormalized quaternion": _unnormalized,
    "time going back": _time_back,
    "duplicated messages": _duplicated,
    "object vanishing": _vanish,
    "stamp decades off": _stamp_off,
    "log time beyond 2262": _log_time_huge,
    "wrong encoding": _wrong_encoding,
    "garbage payload": _garbage_payload,
    "garbage schema": _garbage_schema,
    "bad JSON": _bad_json,
    "bad labels": _bad_labels,
    "few samples": _few_samples,
}

OTHER_FILES: dict[str, Callable[[random.Random], bytes]] = {
    "empty file": lambda rng: b"",
    "text file": lambda rng: b"rosbag version 2.0\n" * rng.randrange(1, 50),
    "random file": lambda rng: rng.randbytes(rng.randrange(1, 4096)),
    "magic only": lambda rng: b"\x89MCAP0\r\n" * rng.choice((1, 2)),
    "bag magic only": lambda rng: b"#ROSBAG V2.0\n" + rng.randbytes(rng.choice((0, 4, 64))),
    "sqlite header only": lambda rng: b"SQLite format 3\x00" + bytes(rng.choice((0, 84, 4080))),
}


def _metadata_case(rng: random.Random, written: dict[str, bytes], folder: Path) -> Path:
    """A rosbag2 folder: the .db3 seed, and a metadata.yaml whose text is mutated."""
    folder.mkdir()
    (folder / "bag_0.db3").write_bytes(written["db3"])
    text = (
        "rosbag2_bagfile_information:\n"
        "  version: 9\n"
        "  storage_identifier: sqlite3\n"
        "  relative_file_paths:\n"
        "    - bag_0.db3\n"
        "  compression_format: ''\n"
        "  compression_mode: ''\n"
        "  custom_data:\n"
        + "".join(f"    dominfer.scene.{k}: {json.dumps(v)}\n" for k, v in scene_record().items())
    ).encode()
    for _ in range(rng.choice((1, 1, 2, 4))):
        kind = rng.choice(sorted(set(BYTE_MUTATIONS) - {"record length", "bag record length"}))
        text = BYTE_MUTATIONS[kind](rng, text, b"  - ../../etc/passwd\n  version: 99\n") or text
    (folder / "metadata.yaml").write_bytes(text)
    return folder


def make_case(
    i: int, seed: int, specs: dict[str, Spec], written: dict[str, bytes], folder: Path
) -> tuple[str, str, Path]:
    """Mutant ``i``: ``(kind, seed log, path)``."""
    rng = random.Random(seed * 1_000_003 + i)
    path = folder / f"case{i}.log"  # found by its content, whatever its name
    roll = rng.random()
    base = rng.choice(sorted(specs))
    if roll < 0.02:
        return "rosbag2 metadata", "db3", _metadata_case(rng, written, folder / f"case{i}")
    if roll < 0.05:
        kind = rng.choice(sorted(OTHER_FILES))
        path.write_bytes(OTHER_FILES[kind](rng))
        return kind, "-", path
    if roll < 0.55:
        kind = rng.choice(sorted(BYTE_MUTATIONS))
        other = written[rng.choice(sorted(written))]
        data = written[base]
        for _ in range(rng.choice((1, 1, 1, 2, 3))):
            data = BYTE_MUTATIONS[kind](rng, data, other) if data else data
        path.write_bytes(data)
        return kind, base, path
    kind = rng.choice(sorted(EDITS))
    try:
        spec = EDITS[kind](rng, specs[base])
        if rng.random() < 0.1:  # and a second edit
            spec = EDITS[rng.choice(sorted(EDITS))](rng, spec)
        write(spec, path)
    except Exception as exc:  # the edit could not be made or written: nothing for ingest to read
        path.write_bytes(written[base])
        return f"{kind} (not written: {type(exc).__name__})", base, path
    return kind, base, path


# --- running -----------------------------------------------------------------------------------


def run_case(path: Path, out: Path, memory: int, scene: bool, conn: Connection) -> None:
    """In the child: ingest ``path`` (with the seeds' scene given, if ``scene``), write its
    outputs, send back the outcome."""
    if memory:
        resource.setrlimit(resource.RLIMIT_AS, (memory, memory))
    from dominfer.errors import DominferError
    from dominfer.ingest import IngestConfig, ReaderConfig, ingest, write_outputs
    from dominfer.log_format import SceneInfo

    try:
        given = SceneInfo.from_metadata(scene_record()) if scene else None
        result = ingest(path, IngestConfig(reader=ReaderConfig(scene=given)))
        write_outputs(result, out)
        conn.send(("ok", ""))
    except DominferError as exc:
        conn.send(("typed error", type(exc).__name__))
    except BaseException as exc:
        frames = traceback.extract_tb(exc.__traceback__)
        where = f"{Path(frames[-1].filename).name}:{frames[-1].lineno}" if frames else "?"
        conn.send(("crash", f"{type(exc).__name__}: {str(exc)[:200]} (at {where})"))
    finally:
        conn.close()


@dataclass
class Running:
    index: int
    kind: str
    base: str
    path: Path
    process: Any
    conn: Connection
    started: float


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("count", type=int, help="how many mutants to run")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--jobs", type=int, default=2, help="processes at a time")
    parser.add_argument("--timeout", type=float, default=30.0, help="seconds per case")
    parser.add_argument("--memory-gib", type=float, default=4.0, help="address space per case")
    parser.add_argument("--keep", type=Path, help="save inputs that crashed, hung or died here")
    args = parser.parse_args()
    os.environ.setdefault("POLARS_MAX_THREADS", "1")  # the cases run side by side
    import dominfer.ingest  # noqa: F401  (imported once, before forking)

    context = multiprocessing.get_context("fork")
    memory = int(args.memory_gib * 2**30)
    counts: Counter[str] = Counter()
    by_kind: dict[str, Counter[str]] = defaultdict(Counter)
    failures: list[str] = []
    started = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="fuzz_ingest.") as tmp:
        folder = Path(tmp)
        specs = seeds()
        written = {}
        for name, spec in specs.items():
            write(spec, folder / f"{name}.log")
            written[name] = (folder / f"{name}.log").read_bytes()
        running: list[Running] = []
        next_case = 0
        shown = 0

        def finish(job: Running, outcome: str, detail: str) -> None:
            counts[outcome] += 1
            by_kind[job.kind][outcome] += 1
            if outcome in ("crash", "hang", "signal"):
                failures.append(f"case {job.index} ({job.kind} of {job.base}): {outcome} {detail}")
                if args.keep is not None:
                    args.keep.mkdir(parents=True, exist_ok=True)
                    kept = args.keep / f"{outcome}-{job.index}"
                    if job.path.is_dir():
                        shutil.copytree(job.path, kept)
                    else:
                        shutil.copy(job.path, kept)
            if job.path.is_dir():
                shutil.rmtree(job.path, ignore_errors=True)
            job.path.unlink(missing_ok=True)
            shutil.rmtree(folder / f"out{job.index}", ignore_errors=True)

        while next_case < args.count or running:
            while next_case < args.count and len(running) < args.jobs:
                kind, base, path = make_case(next_case, args.seed, specs, written, folder)
                receive, send = context.Pipe(duplex=False)
                out = folder / f"out{next_case}"
                # a ROS container's case is read with the scene; a rosbag2 folder carries its own
                scene = base in specs and specs[base].fmt in SCENELESS and not path.is_dir()
                process = context.Process(target=run_case, args=(path, out, memory, scene, send))
                process.start()
                send.close()
                running.append(
                    Running(next_case, kind, base, path, process, receive, time.perf_counter())
                )
                next_case += 1
            soonest = min(job.started + args.timeout for job in running)
            wait(
                [job.process.sentinel for job in running],
                timeout=max(0.0, soonest - time.perf_counter()),
            )
            for job in list(running):
                process = job.process
                if process.is_alive() and time.perf_counter() - job.started < args.timeout:
                    continue
                if process.is_alive():
                    process.kill()
                    process.join()
                    finish(job, "hang", f"(over {args.timeout:g} s)")
                else:
                    process.join()
                    if job.conn.poll():
                        outcome, detail = job.conn.recv()
                        finish(job, outcome, detail)
                    elif process.exitcode is not None and process.exitcode < 0:
                        finish(job, "signal", f"(signal {-process.exitcode})")
                    else:
                        finish(job, "crash", f"(exited {process.exitcode} without an outcome)")
                job.conn.close()
                running.remove(job)
            done = sum(counts.values())
            if done // 500 > shown:
                shown = done // 500
                print(f"  {done} cases, {time.perf_counter() - started:.0f} s", flush=True)
    elapsed = time.perf_counter() - started
    print(
        f"fuzz_ingest: {sum(counts.values())} cases (seed {args.seed}), {args.jobs} processes, "
        f"{args.timeout:g} s and {args.memory_gib:g} GiB per case, {elapsed:.0f} s"
    )
    for outcome in OUTCOMES:
        print(f"  {outcome:12s} {counts[outcome]:7d}")
    print("by mutation:")
    width = max(len(k) for k in by_kind) if by_kind else 10
    print(f"  {'':{width}s} " + " ".join(f"{o:>11s}" for o in OUTCOMES))
    for kind in sorted(by_kind):
        row = " ".join(f"{by_kind[kind][o]:11d}" for o in OUTCOMES)
        print(f"  {kind:{width}s} {row}")
    for line in failures[:20]:
        print(line)
    if len(failures) > 20:
        print(f"... and {len(failures) - 20} more")
    raise SystemExit(1 if failures else 0)


if __name__ == "__main__":
    main()
