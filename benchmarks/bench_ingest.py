"""Ingest time of a long log next to the time the mcap library alone needs to read and decode it,
and of the same log as a ROS 1 bag and a rosbag2 .db3 bag next to rosbags' own read and decode.

    .venv/bin/python benchmarks/bench_ingest.py [--objects 10] [--minutes 10] [--rate 30]

Builds a dominfer log (protobuf FrameTransforms on /tf, properties on /properties) with
``--objects`` cubes walking over the table and the gripper, at ``--rate`` Hz for ``--minutes``
minutes, then prints the best of three times of: the mcap library decoding every message (the
baseline), ``read_log``, the predicate series (every classifier of the vocabulary, flicker filter),
the atom intervals, and the whole ingest; each as a ratio to the baseline, measured in this run,
beside the ratio issue 18 measured before ingest was made fast (same definitions). Wall time is
the measure; the CPU time of the process is printed too, since on a shared machine it varies less.
Goal (issue 18): the whole ingest within 1.5 times the baseline.

The same poses and properties are then written with rosbags' writers as a ROS 1 bag
(``tf2_msgs/TFMessage`` on /tf, the properties' JSON in ``std_msgs/String``) and as a rosbag2
folder of SQLite storage (the same in CDR), and each is timed against rosbags reading and
deserializing every message of it (``AnyReader`` and ``typestore.deserialize_ros1`` /
``deserialize_cdr``, the baseline of a user of rosbags), in the same run. Goal (issue 25): the
whole ingest of each within 1.5 times its baseline.
"""

from __future__ import annotations

import argparse
import math
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import polars as pl
from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory

from dominfer.ingest import IngestConfig, IngestedLog, ReaderConfig, evaluate, ingest, read_log
from dominfer.log_format import PropertySample, SceneInfo, SceneObject
from dominfer.sim.recorder import McapRecorder
from timing import best

SECOND = 1_000_000_000
TF_TYPE, TEXT_TYPE = "tf2_msgs/msg/TFMessage", "std_msgs/msg/String"
BEFORE = {"read_log": 2.3, "evaluate": 1.9, "ingest": 4.3}  # × baseline, issue 18
GOAL = 1.5  # the whole ingest, × baseline


def build(path: Path, objects: int, minutes: float, rate: float) -> int:
    """Write the benchmark log; the number of pose samples."""
    names = [f"block{i}" for i in range(objects)]
    scene = SceneInfo(
        (
            SceneObject("table", "table", (0.9, 1.2, 0.05), fixture=True),
            *(SceneObject(n, "block", (0.04, 0.04, 0.04)) for n in names),
        ),
        task="benchmark",
        seed=0,
    )
    samples = int(minutes * 60 * rate)
    with McapRecorder(path, scene) as rec:
        for k in range(samples):
            t = round(k * SECOND / rate)
            s = k / rate
            poses = {"table": ((0.6, 0.0, -0.025), (0.0, 0.0, 0.0, 1.0))}
            for i, n in enumerate(names):
                lift = 0.05 * max(0.0, math.sin(0.5 * s + i))  # each cube rises and lands
                poses[n] = (
                    (0.4 + 0.02 * i, -0.3 + 0.06 * i + 0.02 * math.sin(0.1 * s), 0.02 + lift),
                    (0.0, 0.0, 0.0, 1.0),
                )
            poses["gripper"] = ((0.4, 0.0, 0.3), (1.0, 0.0, 0.0, 0.0))
            rec.write_poses(t, poses)
            rec.write_properties(PropertySample(t, {"gripper": {"width": 0.08}}))
    return samples


def write_bags(log: IngestedLog, folder: Path) -> tuple[Path, Path]:
    """The poses and properties of ``log`` as a ROS 1 bag and a rosbag2 SQLite folder, written
    with rosbags' writers, one TFMessage per time and one String per property sample."""
    from rosbags.rosbag1 import Writer as Writer1
    from rosbags.rosbag2 import Writer as Writer2

    ticks: dict[int, list[tuple[Any, ...]]] = {}
    for row in log.poses.sort("t_ns", "frame").iter_rows():
        ticks.setdefault(row[0], []).append(row[1:])
    widths = log.properties.filter(pl.col("property") == "width").sort("t_ns")
    samples = [
        (t, PropertySample(t, {"gripper": {"width": w}}).to_json().decode())
        for t, w in widths.select("t_ns", "value").iter_rows()
    ]
    bag, rosbag2 = folder / "bench.bag", folder / "bench-rosbag2"
    for ros1 in (True, False):
        store = _store(ros1)
        types = store.types
        serialize = store.serialize_ros1 if ros1 else store.serialize_cdr
        time, header = types["builtin_interfaces/msg/Time"], types["std_msgs/msg/Header"]
        transform = types["geometry_msgs/msg/Transform"]
        vector, quaternion = (
            types["geometry_msgs/msg/Vector3"],
            types["geometry_msgs/msg/Quaternion"],
        )
        stamped = types["geometry_msgs/msg/TransformStamped"]
        writer = Writer1(bag) if ros1 else Writer2(rosbag2, version=9)
        with writer:
            tf = writer.add_connection("/tf", TF_TYPE, typestore=store)
            text = writer.add_connection("/properties", TEXT_TYPE, typestore=store)
            for seq, (t, rows) in enumerate(ticks.items()):
                stamp = time(t // SECOND, t % SECOND)
                head = header(seq, stamp, "world") if ros1 else header(stamp, "world")
                msg = types[TF_TYPE](
                    [
                        stamped(head, f, transform(vector(x, y, z), quaternion(qx, qy, qz, qw)))
                        for f, x, y, z, qx, qy, qz, qw in rows
                    ]
                )
                writer.write(tf, t, serialize(msg, TF_TYPE))
            for t, body in samples:
                writer.write(text, t, serialize(types[TEXT_TYPE](body), TEXT_TYPE))
    return bag, rosbag2


def _store(ros1: bool) -> Any:
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    if not ros1:
        return get_typestore(Stores.ROS2_HUMBLE)
    store = get_typestore(Stores.ROS1_NOETIC)  # which lacks tf2_msgs
    store.register(get_types_from_msg("geometry_msgs/TransformStamped[] transforms", TF_TYPE))
    return store


def rosbags_decode_all(path: Path) -> None:
    """The ROS baseline: rosbags reading and deserializing every message of the bag."""
    from rosbags.highlevel import AnyReader

    with AnyReader([path]) as reader:
        for connection, _, raw in reader.messages():
            reader.deserialize(raw, connection.msgtype)


def decode_all(path: Path) -> None:
    """The baseline: the mcap library reading and decoding every message."""
    with path.open("rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for _ in reader.iter_decoded_messages(topics=["/tf"]):
            pass
        for _ in reader.iter_messages(topics=["/properties"]):
            pass


def cpu(fn: Callable[[], object], repeats: int = 3) -> float:
    """The shortest CPU time of this process, in seconds, of ``repeats`` calls of ``fn``."""
    times = []
    for _ in range(repeats):
        started = time.process_time()
        fn()
        times.append(time.process_time() - started)
    return min(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--objects", type=int, default=10)
    parser.add_argument("--minutes", type=float, default=10.0)
    parser.add_argument("--rate", type=float, default=30.0)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "bench.mcap"
        started = time.perf_counter()
        samples = build(path, args.objects, args.minutes, args.rate)
        print(
            f"log: {args.objects} objects + gripper, {args.rate:g} Hz, {args.minutes:g} min, "
            f"{samples} samples, {path.stat().st_size / 2**20:.1f} MiB "
            f"(written in {time.perf_counter() - started:.1f} s)"
        )
        log = read_log(path)
        series = evaluate(log)
        steps: list[tuple[str, str, Callable[[], object]]] = [
            ("baseline", "mcap library: read + decode (baseline)", lambda: decode_all(path)),
            ("read_log", "read_log: pose and property tables", lambda: read_log(path)),
            ("evaluate", "evaluate: predicate series", lambda: evaluate(log)),
            ("intervals", "intervals: atoms.parquet table", lambda: series.intervals()),
            ("ingest", "ingest: the whole pipeline", lambda: ingest(path)),
        ]
        rows = [(key, name, best(fn), cpu(fn)) for key, name, fn in steps]
        started = time.perf_counter()
        bag, rosbag2 = write_bags(log, Path(tmp))
        print(
            f"ROS bags of the same log: {bag.stat().st_size / 2**20:.1f} MiB ROS 1 bag, "
            f"{sum(f.stat().st_size for f in rosbag2.iterdir()) / 2**20:.1f} MiB rosbag2 .db3 "
            f"(written with rosbags in {time.perf_counter() - started:.1f} s)"
        )
        ros = [
            (name, path, ros_rows(path, log.scene))
            for name, path in (("ROS 1 bag", bag), ("rosbag2 .db3", rosbag2))
        ]
    base, base_cpu = rows[0][2], rows[0][3]
    print(
        f"{'step':40s} {'best of 3 s':>11s} {'× baseline':>10s} {'issue 18':>8s} "
        f"{'CPU s':>6s} {'× CPU':>6s}"
    )
    for key, name, seconds, used in rows:
        before = f"{BEFORE[key]:.1f}" if key in BEFORE else "-" if key != "baseline" else "1.0"
        print(
            f"{name:40s} {seconds:11.2f} {seconds / base:10.2f} {before:>8s} "
            f"{used:6.2f} {used / base_cpu:6.2f}"
        )
    whole = rows[-1][2] / base
    verdict = "met" if whole <= GOAL else "not met"
    print(f"goal: the whole ingest ≤ {GOAL}× the baseline: {whole:.2f}× ({verdict})")
    print(f"atoms evaluated: {len(series.atoms)}, ticks: {len(series.ticks)}")
    print()
    for container, _, timed in ros:
        base, base_cpu = timed[0][1], timed[0][2]
        print(
            f"{container:40s} {'best of 3 s':>11s} {'× baseline':>10s} {'CPU s':>6s} {'× CPU':>6s}"
        )
        for name, seconds, used in timed:
            print(
                f"{name:40s} {seconds:11.2f} {seconds / base:10.2f} {used:6.2f} "
                f"{used / base_cpu:6.2f}"
            )
    for container, _, timed in ros:
        whole = timed[-1][1] / timed[0][1]
        verdict = "met" if whole <= GOAL else "not met"
        print(
            f"goal: the whole ingest of the {container} ≤ {GOAL}× rosbags' read + deserialize: "
            f"{whole:.2f}× ({verdict})"
        )


def ros_rows(path: Path, scene: SceneInfo) -> list[tuple[str, float, float]]:
    """Best wall and CPU times of rosbags' read + deserialize of ``path``, read_log and ingest."""
    config = ReaderConfig(scene=scene)  # a bag holds no scene
    steps: list[tuple[str, Callable[[], object]]] = [
        ("rosbags: read + deserialize (baseline)", lambda: rosbags_decode_all(path)),
        ("read_log: pose and property tables", lambda: read_log(path, config)),
        ("ingest: the whole pipeline", lambda: ingest(path, IngestConfig(reader=config))),
    ]
    return [(name, best(fn), cpu(fn)) for name, fn in steps]


if __name__ == "__main__":
    main()
