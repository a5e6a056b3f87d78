"""The cost of the domain search: our Algorithm 1 next to the three blind baselines.

    .venv/bin/python benchmarks/bench_search.py [--tasks stacking hanoi] [--prior oracle]
        [--methods ours rib contraction hill-climbing] [--validation 3] [--demos 1]

For each task: one labelled demo with 3 objects (or ``--demos`` of them, seeds 0, 1, …),
3 validation problems with 3 objects; then each
search method, with its own query cache, in the same run. Prints, per task and method, whether
Q_v was solved, |ω|, candidates tried, motion-planner queries requested by the TAMP checks, of
them issued to the motion planners and answered from the cache of identical queries, task-planner
(Fast Downward) calls and wall time, and each method's requested and issued queries as ratios to
ours. With the cache, issued queries tend to the distinct (action, state) pairs that the plans of
the correct domains visit, which every successful method visits too; requested queries are what a
search without the cache would pay, the measure of the paper.
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

from dominfer.inference.pipeline import InferConfig, infer
from dominfer.inference.search import SEARCHES
from dominfer.ingest import ingest
from dominfer.logic.tasks import TASKS
from dominfer.logic.vocabulary import Vocabulary
from dominfer.rollout.demonstrator import record_demo

BASIC = [t.name for t in TASKS.values() if not t.composed]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--tasks", nargs="+", default=BASIC)
    parser.add_argument("--methods", nargs="+", default=list(SEARCHES))
    parser.add_argument("--prior", default="oracle")
    parser.add_argument("--validation", type=int, default=3)
    parser.add_argument("--demos", type=int, default=1)
    args = parser.parse_args()
    vocabulary = Vocabulary.default()
    header = (
        f"{'task':15s} {'method':14s} {'solved':>6s} {'|ω|':>4s} {'cands':>5s} {'request':>7s} "
        f"{'issued':>7s} {'cached':>7s} {'FD calls':>8s} {'time s':>7s} {'req/ours':>8s} "
        f"{'iss/ours':>8s}"
    )
    print(f"prior: {args.prior}, demos per task: {args.demos}")
    print(header)
    print("-" * len(header))
    with tempfile.TemporaryDirectory() as tmp:
        for name in args.tasks:
            demos = [
                ingest(record_demo(name, 3, seed, Path(tmp) / f"{name}-{seed}.mcap").path)
                for seed in range(args.demos)
            ]
            ours: tuple[int, int] | None = None
            for method in args.methods:
                config = InferConfig(search=method, prior=args.prior, validation=args.validation)
                r = infer(demos, config, vocabulary=vocabulary).search
                requested = r.queries + r.cached_queries
                if method == "ours":
                    ours = (requested, r.queries)
                ratios = (
                    f"{requested / ours[0]:8.2f} {r.queries / ours[1]:8.2f}"
                    if ours and ours[0] and ours[1]
                    else f"{'-':>8s} {'-':>8s}"
                )
                print(
                    f"{name:15s} {method:14s} {'yes' if r.success else 'no':>6s} "
                    f"{len(r.omega):4d} {len(r.trace):5d} {requested:7d} {r.queries:7d} "
                    f"{r.cached_queries:7d} {r.task_planner_calls:8d} {r.time_s:7.1f} {ratios}",
                    flush=True,
                )


if __name__ == "__main__":
    main()
