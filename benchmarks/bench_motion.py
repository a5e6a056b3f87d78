"""IK, collision-check and motion-planner figures for the Panda in random tabletop scenes.

    python benchmarks/bench_motion.py [--scenes 5] [--boxes 6] [--queries 5] [--seed 0]
                                      [--planners rrtconnect,bitstar]

Each scene is a table under the robot with ``--boxes`` random boxes on it in front of the robot
and one random wall-like slab. Per scene it measures IK (``solve_ik``, 20 restarts, no collision
filter) to random top-down poses above the table and ``in_collision`` on random configurations,
then gives every planner the same motion queries, each planner with a generator seeded alike:

- free: ``plan_to_pose`` from home to a top-down pose 10 cm above a random box, as a skill moves;
  the straight segment to the pose is often free, and then no planner searches;
- blocked: ``plan_path`` between two collision-free configurations whose straight segment
  collides, so that every planner must search.

Planners: those of ``dominfer.sim.motion.PLANNERS`` (``rrtconnect`` stops at its first path,
``bitstar`` improves its path for its default 1 s), each followed by OMPL's simplifier; commit
faa90ee last compared them with the hand-written RRT-Connect they replaced. Path length is the
joint-space (Euclidean, radians) length of the returned path. Medians are over all queries of all
scenes; times are single-threaded PyBullet DIRECT on this CPU. Random boxes may overlap the slab,
so some pose queries fail, rightly, with goal_in_collision.
"""

from __future__ import annotations

import argparse
import statistics
import time
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pybullet as p

from dominfer.sim.motion import (
    PLANNERS,
    CollisionChecker,
    PandaArm,
    grasp_down_quaternion,
    plan_path,
    plan_to_pose,
    solve_ik,
)

# A planner as the benchmark calls it: (query kind, checker, query, seed) -> a motion result.
Planner = Callable[[str, CollisionChecker, tuple[Any, ...], int], Any]


def _planner(name: str) -> Planner:
    def run(kind: str, checker: CollisionChecker, query: tuple[Any, ...], seed: int) -> Any:
        rng = np.random.default_rng(seed)
        if kind == "free":
            return plan_to_pose(checker, *query, rng=rng, planner=name)
        return plan_path(checker, *query, rng=rng, planner=name)

    return run


PLANNER_FNS: dict[str, Planner] = {name: _planner(name) for name in PLANNERS}


@dataclass
class _Figures:
    """What one planner did on one kind of query, over all scenes."""

    times: list[float] = field(default_factory=list)
    lengths: list[float] = field(default_factory=list)
    checks: list[int] = field(default_factory=list)
    searched: int = 0  # queries on which the planner searched (the straight segment collided)
    failures: Counter[str] = field(default_factory=Counter)

    def add(self, result: Any) -> None:
        self.times.append(result.stats.time_s)
        self.checks.append(result.stats.collision_checks)
        self.searched += result.stats.iterations > 0
        if result.path is None:
            self.failures[result.failure.value] += 1
        else:
            steps = np.linalg.norm(np.diff(result.path, axis=0), axis=1)
            self.lengths.append(float(steps.sum()))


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


def _blocked_pair(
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
    parser.add_argument("--queries", type=int, default=5, help="queries of each kind per scene")
    parser.add_argument("--configs", type=int, default=500, help="collision checks per scene")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument(
        "--planners",
        default=",".join(PLANNER_FNS),
        help=f"comma-separated, of {', '.join(PLANNER_FNS)}",
    )
    args = parser.parse_args(argv)
    if min(args.scenes, args.queries, args.configs) < 1 or args.boxes < 0:
        parser.error("--scenes, --queries and --configs must be positive, --boxes >= 0")
    planners = [name.strip() for name in args.planners.split(",") if name.strip()]
    unknown = [name for name in planners if name not in PLANNER_FNS]
    if unknown or not planners:
        parser.error(f"unknown planners {unknown} (known: {', '.join(PLANNER_FNS)})")

    rng = np.random.default_rng(args.seed)
    ik_s: list[float] = []
    ik_ok = 0
    check_s: list[float] = []
    self_check_s: list[float] = []
    figures = {(name, kind): _Figures() for name in planners for kind in ("free", "blocked")}
    asked = Counter[str]()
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
                pick = int(rng.integers(len(tops)))
                centre = p.getBasePositionAndOrientation(obstacles[1 + pick], client)[0]
                target = [centre[0], centre[1], tops[pick] + 0.1]
                queries = [("free", (target, grasp_down_quaternion()))]
                pair = _blocked_pair(checker, rng)
                if pair is not None:
                    queries.append(("blocked", pair))
                for kind, query in queries:
                    asked[kind] += 1
                    seed = int(rng.integers(2**32))
                    for name in planners:
                        arm.set_configuration(arm.home)
                        figures[name, kind].add(PLANNER_FNS[name](kind, checker, query, seed))
        finally:
            p.disconnect(client)

    def med(values: list[float] | list[int]) -> float:
        return statistics.median(values) if values else float("nan")

    n = args.scenes * args.queries
    print(f"Panda, {args.scenes} scenes of {args.boxes + 2} obstacles, seed {args.seed}; medians")
    print(f"{'IK, 20 restarts':<28} {med(ik_s) * 1e3:>8.2f} ms  solved {ik_ok}/{n}")
    print(f"{'collision check, scene':<28} {med(check_s) * 1e6:>8.0f} us  per configuration")
    print(
        f"{'collision check, self only':<28} {med(self_check_s) * 1e6:>8.0f} us  per configuration"
    )
    print()
    print(
        f"{'query':<8} {'planner':<11} {'time':>8} {'length':>8} {'checks':>7} "
        f"{'searched':>8} {'solved':>7}  failures"
    )
    for kind in ("free", "blocked"):
        for name in planners:
            f = figures[name, kind]
            print(
                f"{kind:<8} {name:<11} {med(f.times) * 1e3:>5.0f} ms {med(f.lengths):>5.2f} rad "
                f"{med(f.checks):>7.0f} {f.searched:>8} {len(f.lengths):>3}/{asked[kind]:<3}  "
                f"{dict(f.failures) or ''}"
            )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
