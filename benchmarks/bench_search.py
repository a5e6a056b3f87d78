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

The search's overhead: a generate-and-test search cannot cost less than checking its answer once,
so each method's final domain is also validated once more on the same Q_v, with a cache of its
own (``check``: the queries that one validation requests), and ``req/check`` is the whole
search's requested queries over that; the last lines give ours' per task and over all tasks.
"""

from __future__ import annotations

import argparse
import tempfile
from collections.abc import Sequence
from dataclasses import replace
from pathlib import Path

from dominfer.inference.pipeline import InferConfig, infer
from dominfer.inference.search import SEARCHES
from dominfer.ingest import ingest
from dominfer.logic.domain import Domain
from dominfer.logic.task_problem import TaskProblem
from dominfer.logic.tasks import TASKS
from dominfer.logic.vocabulary import Vocabulary
from dominfer.planning.tamp import TampValidator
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
        f"{'iss/ours':>8s} {'check':>6s} {'req/check':>9s}"
    )
    print(f"prior: {args.prior}, demos per task: {args.demos}")
    print(header)
    print("-" * len(header))
    overhead: list[tuple[str, int, int]] = []  # ours: task, requested, one check's
    with tempfile.TemporaryDirectory() as tmp:
        for name in args.tasks:
            demos = [
                ingest(record_demo(name, 3, seed, Path(tmp) / f"{name}-{seed}.mcap").path)
                for seed in range(args.demos)
            ]
            ours: tuple[int, int] | None = None
            for method in args.methods:
                config = InferConfig(search=method, prior=args.prior, validation=args.validation)
                found = infer(demos, config, vocabulary=vocabulary)
                r = found.search
                requested = r.queries + r.cached_queries
                check = _one_check(found.problems, vocabulary, config, r.domain)
                if method == "ours":
                    ours = (requested, r.queries)
                    overhead.append((name, requested, check))
                ratios = (
                    f"{requested / ours[0]:8.2f} {r.queries / ours[1]:8.2f}"
                    if ours and ours[0] and ours[1]
                    else f"{'-':>8s} {'-':>8s}"
                )
                per_check = f"{requested / check:9.2f}" if check else f"{'-':>9s}"
                print(
                    f"{name:15s} {method:14s} {'yes' if r.success else 'no':>6s} "
                    f"{len(r.omega):4d} {len(r.trace):5d} {requested:7d} {r.queries:7d} "
                    f"{r.cached_queries:7d} {r.task_planner_calls:8d} {r.time_s:7.1f} {ratios} "
                    f"{check:6d} {per_check}",
                    flush=True,
                )
    if overhead:
        print("\nours: requested queries of the search / of one validation of its final domain")
        for name, requested, check in overhead:
            print(f"  {name:15s} {requested:5d} / {check:4d} = {requested / max(check, 1):5.2f}x")
        total, checks = sum(o[1] for o in overhead), sum(o[2] for o in overhead)
        print(f"  {'all':15s} {total:5d} / {checks:4d} = {total / max(checks, 1):5.2f}x")


def _one_check(
    problems: Sequence[TaskProblem], vocabulary: Vocabulary, config: InferConfig, domain: Domain
) -> int:
    """The motion-planner queries one validation of ``domain`` on ``problems`` requests, with a
    fresh cache (so that only repeats within this one validation are answered from it)."""
    tamp = replace(config.tamp, seed=config.seed)
    with TampValidator(problems, vocabulary, tamp) as validator:
        outcome = validator.validate(domain)
    return outcome.queries + outcome.cached_queries


if __name__ == "__main__":
    main()
