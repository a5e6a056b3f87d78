"""IK, collision-check and RRT-Connect times for the Panda in random tabletop scenes.

    python benchmarks/bench_motion.py [--scenes 5] [--boxes 6] [--queries 5] [--seed 0]

Each scene is a table under the robot with ``--boxes`` random boxes on it in front of the robot
and one random wall-like slab. Per scene it measures: IK (``solve_ik``, 20 restarts, no collision
filter) to random top-down poses above the table; ``in_collision`` on random configurations; and
``plan_to_pose`` from home to a top-down pose 10 cm above a random box, and ``plan_path`` between
two collision-free configurations whose straight segment collides (so RRT-Connect must search).
Medians are over all queries of all scenes; times are single-threaded PyBullet DIRECT on this CPU.
Random boxes may overlap the slab, so some pose queries fail, rightly, with goal_in_collision.
"""

from __future__ import annotations

import argparse
import statistics
import time
from collections import Counter

import numpy as np
import pybullet as p

from dominfer.sim.motion import (
    CollisionChecker,
    PandaArm,
    grasp_down_quaternion,
    plan_path,
    plan_to_pose,
    solve_ik,
)


def _box(client: int, half: list[float], centre: list[float]) -> int:
    """A static box."""
    shape = p.createCollisionShape(p.GEOM_BOX, halfExtents=half, physicsClientId=client)
    return int(p.createMultiBody(0.0, shape, basePosition=centre, physicsClientId=client))


def _scene(client: int, rng: np.random.Generator, boxes: int) -> tuple[list[int], list[float]]:
    """A table, random boxes on it and a slab; the obstacle ids and the boxes' top heights."""
    bodies = [_box(client, [0.6, 0.8, 0.02], [0.3, 0.0, -0.02])]
    tops = []
    for _ in range(boxes):
        half = rng.uniform(0.02, 0.05, size=3).tolist()
        centre = [rng.uniform(0.35, 0.7), rng.uniform(-0.4, 0.4), half[2]]
        bodies.append(_box(client, half, centre))
        tops.append(2 * half[2])
    slab_half = [0.02, rng.uniform(0.1, 0.2), rng.uniform(0.1, 0.2)]
    bodies.append(_box(client, slab_half, [rng.uniform(0.4, 0.6), 0.0, slab_half[2]]))
    return bodies, tops


def _free_pair(
    checker: CollisionChecker, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray] | None:
    """Two collision-free top-down configurations whose straight segment collides."""
    arm = checker.arm
    for _ in range(50):
        ends = []
        for side in (1.0, -1.0):
            target = [rng.uniform(0.35, 0.65), side * rng.uniform(0.1, 0.4), rng.uniform(0.1, 0.3)]
            ends.append(solve_ik(arm, target, grasp_down_quaternion(), rng=rng, checker=checker))
        q_a, q_b = ends
        if q_a is not None and q_b is not None and not checker.segment_free(q_a, q_b):
            return q_a, q_b
    return None


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark and print the figures."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenes", type=int, default=5)
    parser.add_argument("--boxes", type=int, default=6, help="random boxes per scene")
    parser.add_argument("--queries", type=int, default=5, help="planning queries per scene")
    parser.add_argument("--configs", type=int, default=500, help="collision checks per scene")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    if min(args.scenes, args.queries, args.configs) < 1 or args.boxes < 0:
        parser.error("--scenes, --queries and --configs must be positive, --boxes >= 0")

    rng = np.random.default_rng(args.seed)
    ik_s: list[float] = []
    ik_ok = 0
    check_s: list[float] = []
    self_check_s: list[float] = []
    pose_s: list[float] = []
    pose_stats: list[tuple[int, int]] = []
    pose_ok = 0
    pose_failures: Counter[str] = Counter()
    path_s: list[float] = []
    path_stats: list[tuple[int, int]] = []
    path_ok = 0
    for _ in range(args.scenes):
        client = p.connect(p.DIRECT)
        try:
            arm = PandaArm.load(client)
            obstacles, tops = _scene(client, rng, args.boxes)
            checker = CollisionChecker(arm, obstacles)
            bare = CollisionChecker(arm)

            for _ in range(args.queries):
                target = [rng.uniform(0.3, 0.7), rng.uniform(-0.4, 0.4), rng.uniform(0.05, 0.4)]
                quat = grasp_down_quaternion(rng.uniform(-np.pi / 2, np.pi / 2))
                start = time.perf_counter()
                ik_ok += solve_ik(arm, target, quat, rng=rng) is not None
                ik_s.append(time.perf_counter() - start)

            configs = [arm.sample_configuration(rng) for _ in range(args.configs)]
            for which, times in ((checker, check_s), (bare, self_check_s)):
                start = time.perf_counter()
                for q in configs:
                    which.in_collision(q)
                times.append((time.perf_counter() - start) / len(configs))

            for _ in range(args.queries):
                arm.set_configuration(arm.home)
                pick = int(rng.integers(len(tops)))
                centre = p.getBasePositionAndOrientation(obstacles[1 + pick], client)[0]
                target = [centre[0], centre[1], tops[pick] + 0.1]
                result = plan_to_pose(checker, target, grasp_down_quaternion(), rng=rng)
                pose_ok += result.ok
                if result.failure is not None:
                    pose_failures[result.failure.value] += 1
                pose_s.append(result.stats.time_s)
                pose_stats.append((result.stats.iterations, result.stats.collision_checks))

                pair = _free_pair(checker, rng)
                if pair is None:
                    continue
                result = plan_path(checker, *pair, rng=rng)
                path_ok += result.ok
                path_s.append(result.stats.time_s)
                path_stats.append((result.stats.iterations, result.stats.collision_checks))
        finally:
            p.disconnect(client)

    def med(values: list[float]) -> float:
        return statistics.median(values) if values else float("nan")

    def med_int(pairs: list[tuple[int, int]], k: int) -> float:
        return statistics.median(x[k] for x in pairs) if pairs else float("nan")

    n = args.scenes * args.queries
    rows = [
        ("IK, 20 restarts", f"{med(ik_s) * 1e3:.2f} ms", f"solved {ik_ok}/{n}"),
        ("collision check, scene", f"{med(check_s) * 1e6:.0f} us", "per configuration"),
        ("collision check, self only", f"{med(self_check_s) * 1e6:.0f} us", "per configuration"),
        (
            "plan_to_pose, home to a box",
            f"{med(pose_s) * 1e3:.0f} ms",
            f"{med_int(pose_stats, 0):.0f} iterations, {med_int(pose_stats, 1):.0f} checks, "
            f"solved {pose_ok}/{n} {dict(pose_failures) or ''}",
        ),
        (
            "plan_path, straight line blocked",
            f"{med(path_s) * 1e3:.0f} ms",
            f"{med_int(path_stats, 0):.0f} iterations, {med_int(path_stats, 1):.0f} checks, "
            f"solved {path_ok}/{len(path_s)}",
        ),
    ]
    print(f"Panda, {args.scenes} scenes of {args.boxes + 2} obstacles, seed {args.seed}; medians")
    for name, value, note in rows:
        print(f"{name:<34} {value:>9}  {note}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
