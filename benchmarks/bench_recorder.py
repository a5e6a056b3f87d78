"""Write time, file size and message rate of McapRecorder for a long simulated rollout.

    python benchmarks/bench_recorder.py [--objects 10] [--hz 30] [--minutes 10]
                                        [--compression zstd|lz4|none] [--keep PATH] [--no-robot]

Each sample writes one ``/tf`` message (every object and the gripper) and one ``/properties``
message (gripper width, one temperature per object); an action label is written every 5 s. The
arm, as the demonstrator records it (``--no-robot`` leaves it out), adds its description once
(``/robot_description`` and its meshes as attachments) and, at each sample, one
``/joint_states`` message and one ``/tf`` message of its 9 moving links. Poses and joint
positions are computed before the clock starts (the links' transforms from the joint positions
are part of the recorder's work, as in the demonstrator), so the time is the recorder's alone:
building the protobuf and CDR messages, JSON encoding, chunk compression and the atomic move
onto the target. The file is then read back once with the mcap library to check the message
count and time the read.
"""

from __future__ import annotations

import argparse
import math
import tempfile
import time
from pathlib import Path

from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory

from dominfer.log_format import (
    GRIPPER_FRAME,
    GRIPPER_WIDTH,
    WORLD_FRAME,
    ActionLabel,
    JointState,
    Pose,
    PropertySample,
    SceneInfo,
    SceneObject,
)
from dominfer.sim.ik import ARM_JOINT_NAMES, FINGER_JOINT_NAMES, HOME
from dominfer.sim.recorder import McapRecorder, best_compression
from dominfer.sim.robot_description import link_transforms, panda_description, panda_joints

ACTION_PERIOD_NS = 5_000_000_000


def make_scene(n_objects: int) -> SceneInfo:
    """``n_objects`` blocks; no fixtures, so every object moves."""
    objects = tuple(SceneObject(f"block{i}", "block", (0.04, 0.04, 0.04)) for i in range(n_objects))
    return SceneInfo(objects, task="stacking", seed=0)


def make_poses(names: list[str], n_samples: int) -> list[dict[str, Pose]]:
    """A smooth, different trajectory per frame."""
    out = []
    for i in range(n_samples):
        sample: dict[str, Pose] = {}
        for k, name in enumerate(names):
            a = 0.01 * i + k
            sample[name] = (
                (0.4 + 0.1 * math.cos(a), 0.1 * math.sin(a), 0.02 + 0.001 * k),
                (0.0, 0.0, math.sin(a / 2), math.cos(a / 2)),
            )
        out.append(sample)
    return out


def make_joints(n_samples: int) -> list[tuple[float, ...]]:
    """Arm and finger positions that move smoothly about the home configuration."""
    out = []
    for i in range(n_samples):
        arm = tuple(q + 0.3 * math.sin(0.01 * i + k) for k, q in enumerate(HOME))
        out.append((*arm, 0.02 + 0.02 * math.sin(0.01 * i), 0.02 + 0.02 * math.sin(0.01 * i)))
    return out


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark and print its figures."""
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--objects", type=int, default=10)
    parser.add_argument("--hz", type=float, default=30.0)
    parser.add_argument("--minutes", type=float, default=10.0)
    parser.add_argument("--compression", choices=["zstd", "lz4", "none"], default=None)
    parser.add_argument("--keep", type=Path, default=None, help="write here and keep the file")
    parser.add_argument("--no-robot", dest="robot", action="store_false", help="no arm")
    args = parser.parse_args(argv)

    scene = make_scene(args.objects)
    frames = [*scene.names, GRIPPER_FRAME]
    n_samples = round(args.minutes * 60 * args.hz)
    period_ns = round(1e9 / args.hz)
    poses = make_poses(frames, n_samples)
    properties = [
        PropertySample(
            i * period_ns,
            {
                GRIPPER_FRAME: {GRIPPER_WIDTH: 0.04 + 0.04 * math.sin(0.01 * i)},
                **{name: {"temperature": 20.0 + 0.001 * i} for name in scene.names},
            },
        )
        for i in range(n_samples)
    ]
    compression = args.compression or best_compression()
    names = (*ARM_JOINT_NAMES, *FINGER_JOINT_NAMES)
    joints = make_joints(n_samples) if args.robot else []
    description = panda_description()  # made once per process, before the clock
    moving = tuple(j for j in panda_joints() if j.moving)
    fixed = tuple(j for j in panda_joints() if not j.moving)
    base = ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0))

    with tempfile.TemporaryDirectory() as tmp:
        path = args.keep or Path(tmp) / "bench.mcap"
        next_label_ns = ACTION_PERIOD_NS
        start = time.perf_counter()
        with McapRecorder(path, scene, compression=compression) as rec:
            if args.robot:
                rec.write_robot_description(description, 0)
                static = [(WORLD_FRAME, "panda_link0", base), *link_transforms(fixed, {})]
                rec.write_link_transforms(0, static, static=True)
            for i in range(n_samples):
                t = i * period_ns
                if args.robot:
                    rec.write_joint_state(JointState(t, names, joints[i]))
                    positions = dict(zip(names, joints[i], strict=True))
                    rec.write_link_transforms(t, link_transforms(moving, positions))
                if t >= next_label_ns:
                    block = scene.names[(t // ACTION_PERIOD_NS) % len(scene.names)]
                    rec.write_action(
                        ActionLabel("pick", (block,), next_label_ns - ACTION_PERIOD_NS, t)
                    )
                    next_label_ns += ACTION_PERIOD_NS
                rec.write_poses(t, poses[i])
                rec.write_properties(properties[i])
        write_s = time.perf_counter() - start
        size = path.stat().st_size

        start = time.perf_counter()
        with path.open("rb") as f:
            read = sum(
                1 for _ in make_reader(f, decoder_factories=[DecoderFactory()]).iter_messages()
            )
        read_s = time.perf_counter() - start

    if read != rec.message_count:
        raise SystemExit(f"wrote {rec.message_count} messages but read back {read}")
    seconds = n_samples / args.hz
    print(
        f"{args.objects} objects + gripper{' + arm' if args.robot else ''}, {args.hz:g} Hz, "
        f"{seconds / 60:g} min ({n_samples} samples), compression {compression}"
    )
    print(f"messages          {rec.message_count:>12,}  {dict(rec.counts)}")
    print(f"write time        {write_s:>12.2f} s   ({seconds / write_s:.0f}x real time)")
    print(f"messages/s        {rec.message_count / write_s:>12,.0f}")
    print(f"transforms/s      {n_samples * len(frames) / write_s:>12,.0f}")
    print(f"file size         {size / 2**20:>12.2f} MiB ({size / n_samples:.0f} B per sample)")
    print(f"read back (raw)   {read_s:>12.2f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
