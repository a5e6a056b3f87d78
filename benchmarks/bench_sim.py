"""Demo wall time and skill-query time per task and object count, for both fidelities.

    .venv/bin/python benchmarks/bench_sim.py [--tasks stacking hanoi] [--objects 2 3 4]

Prints one row per task and object count: the plan length, the wall time of recording the whole
demo, the share of it spent planning skills (IK, collision checks, RRT-Connect), the mean time per
skill query, and the ratio of full to kinematic fidelity measured in the same run.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from dominfer.logic.tasks import TASKS
from dominfer.rollout.demonstrator import DemoConfig, record_demo
from dominfer.sim.world import Fidelity


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--tasks", nargs="+", default=sorted(TASKS))
    parser.add_argument("--objects", nargs="+", type=int, default=[2, 3, 4])
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    header = (
        f"{'task':16s} {'n':>2s} {'steps':>5s} | {'kin demo s':>10s} {'kin query ms':>12s} | "
        f"{'full demo s':>11s} {'full query ms':>13s} {'plan share':>10s} | {'full/kin':>8s}"
    )
    print(header)
    print("-" * len(header))
    with tempfile.TemporaryDirectory() as tmp:
        for name in args.tasks:
            for n in args.objects:
                row = {}
                for fidelity in (Fidelity.KINEMATIC, Fidelity.FULL):
                    started = time.perf_counter()
                    result = record_demo(
                        name,
                        n,
                        args.seed,
                        Path(tmp) / f"{name}.mcap",
                        DemoConfig(fidelity=fidelity),
                    )
                    wall = time.perf_counter() - started
                    planning = sum(r.planning_time_s for r in result.skill_results)
                    row[fidelity] = (
                        len(result.plan),
                        wall,
                        planning / result.queries,
                        planning / wall,
                    )
                steps, kin_wall, kin_query, _ = row[Fidelity.KINEMATIC]
                _, full_wall, full_query, share = row[Fidelity.FULL]
                print(
                    f"{name:16s} {n:2d} {steps:5d} | {kin_wall:10.2f} {kin_query * 1e3:12.1f} | "
                    f"{full_wall:11.2f} {full_query * 1e3:13.1f} {share:10.0%} | "
                    f"{full_wall / kin_wall:8.2f}"
                )


if __name__ == "__main__":
    main()
