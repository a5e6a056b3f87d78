"""Time of ``read_log`` on a long log next to the time the mcap library alone needs to decode it.

    .venv/bin/python benchmarks/bench_mcap_reader.py [--objects 10] [--minutes 10] [--rate 30]
        [--formats protobuf json ros2]

Builds one log per format with ``--objects`` objects and the gripper at ``--rate`` Hz for
``--minutes`` minutes (10 objects, 30 Hz, 10 minutes: 18,000 /tf messages of 11 transforms), then
prints, per format, the best of three ``read_log`` times, the best of three times of the mcap
library decoding every /tf message (mcap_protobuf / mcap_ros2 decoder factories, ``json.loads``
for JSON), and their ratio.
"""

from __future__ import annotations

import argparse
import json
import math
import tempfile
from pathlib import Path
from typing import Any

from mcap.reader import make_reader
from mcap.writer import CompressionType, Writer

from dominfer.ingest.read.mcap_reader import read_log
from dominfer.log_format import (
    ROS2_TF_DEFINITION,
    ROS2_TF_MESSAGE,
    SCENE_METADATA,
    SceneInfo,
    SceneObject,
)
from dominfer.sim.recorder import McapRecorder
from timing import best

SECOND = 1_000_000_000
Frame = dict[str, tuple[tuple[float, float, float], tuple[float, float, float, float]]]


def frames(n_objects: int, n_samples: int, rate_hz: float) -> list[tuple[int, Frame]]:
    """Object and gripper poses: objects slide and turn, the gripper sweeps above them."""
    out = []
    for k in range(n_samples):
        t = round(k * SECOND / rate_hz)
        poses: Frame = {}
        for i in range(n_objects):
            a = 0.01 * k + i
            poses[f"block{i}"] = (
                (0.4 + 0.02 * i, 0.3 * math.sin(a), 0.02),
                (0.0, 0.0, math.sin(a / 2), math.cos(a / 2)),
            )
        poses["gripper"] = ((0.5, 0.3 * math.cos(0.01 * k), 0.3), (1.0, 0.0, 0.0, 0.0))
        out.append((t, poses))
    return out


def write_protobuf(path: Path, scene: SceneInfo, samples: list[tuple[int, Frame]]) -> None:
    with McapRecorder(path, scene, compression="lz4") as rec:
        for t, poses in samples:
            rec.write_poses(t, poses)


def write_json(path: Path, scene: SceneInfo, samples: list[tuple[int, Frame]]) -> None:
    with path.open("wb") as f:
        writer = Writer(f, compression=CompressionType.LZ4)
        writer.start()
        writer.add_metadata(SCENE_METADATA, scene.to_metadata())
        schema = writer.register_schema("foxglove.FrameTransforms", "jsonschema", b"{}")
        channel = writer.register_channel("/tf", "json", schema)
        for t, poses in samples:
            stamp = {"sec": t // SECOND, "nsec": t % SECOND}
            message = {
                "transforms": [
                    {
                        "timestamp": stamp,
                        "parent_frame_id": "world",
                        "child_frame_id": name,
                        "translation": dict(zip("xyz", p, strict=True)),
                        "rotation": dict(zip("xyzw", q, strict=True)),
                    }
                    for name, (p, q) in poses.items()
                ]
            }
            writer.add_message(channel, t, json.dumps(message).encode(), t)
        writer.finish()


def write_ros2(path: Path, scene: SceneInfo, samples: list[tuple[int, Frame]]) -> None:
    from mcap_ros2.writer import Writer as Ros2Writer

    with path.open("wb") as f:
        writer = Ros2Writer(f, compression=CompressionType.LZ4)
        writer.add_metadata(SCENE_METADATA, scene.to_metadata())
        schema = writer.register_msgdef(ROS2_TF_MESSAGE, ROS2_TF_DEFINITION)
        for t, poses in samples:
            stamp = {"sec": t // SECOND, "nanosec": t % SECOND}
            transforms = [
                {
                    "header": {"stamp": stamp, "frame_id": "world"},
                    "child_frame_id": name,
                    "transform": {
                        "translation": dict(zip("xyz", p, strict=True)),
                        "rotation": dict(zip("xyzw", q, strict=True)),
                    },
                }
                for name, (p, q) in poses.items()
            ]
            writer.write_message("/tf", schema, {"transforms": transforms}, t, t)
        writer.finish()


def decode_alone(path: Path, fmt: str) -> int:
    """Decode every /tf message with the mcap library and its decoders; the message count."""
    count = 0
    with path.open("rb") as f:
        if fmt == "json":
            for _, _, message in make_reader(f).iter_messages(topics=["/tf"]):
                json.loads(message.data)
                count += 1
            return count
        if fmt == "protobuf":
            from mcap_protobuf.decoder import DecoderFactory as ProtobufFactory

            factory: Any = ProtobufFactory()
        else:
            from mcap_ros2.decoder import DecoderFactory as Ros2Factory

            factory = Ros2Factory()
        for _ in make_reader(f, decoder_factories=[factory]).iter_decoded_messages(topics=["/tf"]):
            count += 1
    return count


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--objects", type=int, default=10)
    parser.add_argument("--minutes", type=float, default=10.0)
    parser.add_argument("--rate", type=float, default=30.0)
    parser.add_argument("--formats", nargs="+", default=["protobuf", "json", "ros2"])
    args = parser.parse_args()
    n_samples = round(args.minutes * 60 * args.rate)
    scene = SceneInfo(
        tuple(SceneObject(f"block{i}", "block", (0.04, 0.04, 0.04)) for i in range(args.objects))
    )
    samples = frames(args.objects, n_samples, args.rate)
    writers = {"protobuf": write_protobuf, "json": write_json, "ros2": write_ros2}
    header = (
        f"{'format':8s} {'messages':>8s} {'MB':>6s} | "
        f"{'read_log s':>10s} {'mcap s':>7s} {'ratio':>5s}"
    )
    print(f"{args.objects} objects + gripper, {args.rate:g} Hz, {args.minutes:g} min")
    print(header)
    print("-" * len(header))
    with tempfile.TemporaryDirectory() as tmp:
        for fmt in args.formats:
            path = Path(tmp) / f"{fmt}.mcap"
            writers[fmt](path, scene, samples)
            log = read_log(path)
            rows = log.poses.height
            if rows != n_samples * (args.objects + 1) or log.warnings:
                raise SystemExit(f"{fmt}: read {rows} rows with warnings {log.warnings}")
            ours = best(lambda path=path: read_log(path), 3)
            alone = best(lambda path=path, fmt=fmt: decode_alone(path, fmt), 3)
            size = path.stat().st_size / 1e6
            ratio = ours / alone
            print(f"{fmt:8s} {n_samples:8d} {size:6.1f} | {ours:10.2f} {alone:7.2f} {ratio:5.2f}")


if __name__ == "__main__":
    main()
