"""How well and how fast ``dominfer learn`` recovers classical domains from few or many traces.

    .venv/bin/python benchmarks/bench_learn.py [--domains blocksworld hanoi] [--traces 1 3 5 10]
        [--length 30] [--negatives needed] [--keep-implied] [--fresh 2]
    .venv/bin/python benchmarks/bench_learn.py --timing [--domain blocksworld] [--repeat 3]

**Quality** (the default): for each test domain of ``tests/inference/classical.py`` and each
number of traces (random walks of ``--length`` steps on small problems, one Fast Downward plan
per five traces: :func:`~tests.inference.classical.mixed_traces`), the four-part score of the
learned domain against the true one, as action-model learners are compared: precision and recall
of positive preconditions, negative preconditions, add and delete effects, averaged over the
actions that were demonstrated (``unseen``: those that were not, which are not scored), and their
average; then ``fresh``: of ``--fresh`` larger fresh problems, how many the learned domain solves
with a plan valid in the true domain. The last rows average the domains per number of traces.

**Timing** (``--timing``): learning from 1 walk of 25 steps (the baseline), from more walks of that
length, and from 1 walk of more steps, each the best of ``--repeat`` runs; the steps learned from,
the time and its ratio to the baseline, and reading the trajectory files back (parse time) for the
largest case, to set against learning itself.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from collections.abc import Iterable
from functools import partial
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # the test domains live in tests/

from tests.inference.classical import BY_NAME, DOMAINS, Classical, mixed_traces, random_walk

from dominfer.errors import DominferError
from dominfer.inference.learn import PARTS, DomainScore, compare, learn_from_trajectories
from dominfer.inference.operators import NEGATIVE_RULES, LearnConfig
from dominfer.logic import Domain
from dominfer.logic.trajectory_file import read_trajectory, write_trajectory
from dominfer.planning import PlannerConfig, solve
from timing import best

SHORT = {
    "preconditions": "pre",
    "negative_preconditions": "not-pre",
    "add_effects": "add",
    "delete_effects": "del",
}


def fresh_solved(classical: Classical, learned: Domain, count: int) -> int:
    """How many of ``count`` larger fresh problems the learned domain solves validly."""
    truth = classical.domain()
    solved = 0
    for seed in range(count):
        problem = classical.large(seed)
        result = solve(learned, problem, PlannerConfig(timeout_s=60))
        if result.plan is None:
            continue
        try:
            result.plan.replay(truth, problem)
        except DominferError:
            continue
        solved += 1
    return solved


def quality(args: argparse.Namespace) -> None:
    config = LearnConfig(negatives=args.negatives, drop_implied=not args.keep_implied)
    print(
        f"random walks of {args.length} steps and one plan per five traces; "
        f"--negatives {config.negatives}, implied preconditions "
        f"{'dropped' if config.drop_implied else 'kept'}; P/R averaged over demonstrated actions"
    )
    parts = " ".join(f"{SHORT[p]:>9s}" for p in PARTS)
    header = f"{'domain':15s} {'traces':>6s} {'steps':>5s} {parts} {'all':>9s} unseen fresh"
    print(header)
    print(f"{'':28s}" + " ".join(f"{'P    R':>9s}" for _ in range(len(PARTS) + 1)))
    print("-" * len(header))
    totals: dict[int, list[DomainScore]] = {n: [] for n in args.traces}
    for name in args.domains:
        classical = BY_NAME[name]
        truth = classical.domain()
        for count in args.traces:
            traces = mixed_traces(classical, count, args.length)
            result = learn_from_trajectories(truth, traces, config=config)
            score = compare(result.domain, truth, result.unseen)
            totals[count].append(score)
            cells = " ".join(
                f"{score.part(p).precision:4.2f} {score.part(p).recall:4.2f}" for p in PARTS
            )
            fresh = fresh_solved(classical, result.domain, args.fresh)
            print(
                f"{name:15s} {count:6d} {result.transitions:5d} {cells} "
                f"{score.precision:4.2f} {score.recall:4.2f} {len(score.unobserved):6d} "
                f"{fresh:>2d}/{args.fresh}",
                flush=True,
            )
    print("-" * len(header))
    for count, scores in totals.items():
        cells = " ".join(
            f"{_mean(s.part(p).precision for s in scores):4.2f} "
            f"{_mean(s.part(p).recall for s in scores):4.2f}"
            for p in PARTS
        )
        precision, recall = _mean(s.precision for s in scores), _mean(s.recall for s in scores)
        print(f"{'mean':15s} {count:6d} {'':5s} {cells} {precision:4.2f} {recall:4.2f}")


def _mean(values: Iterable[float]) -> float:
    xs = list(values)
    return sum(xs) / len(xs) if xs else float("nan")


def timing(args: argparse.Namespace) -> None:
    classical = BY_NAME[args.domain]
    domain = classical.domain()
    counts, lengths = (1, 2, 4, 8, 16, 32), (25, 50, 100, 200, 400, 800)
    walks = {
        (n, length): [random_walk(domain, classical.small(s), length, s) for s in range(n)]
        for n, length in [*((n, 25) for n in counts), *((1, x) for x in lengths)]
    }
    learn_from_trajectories(domain, walks[(32, 25)])  # warm up: imports, caches
    base = best(lambda: learn_from_trajectories(domain, walks[(1, 25)]), args.repeat)
    print(f"domain: {args.domain}, best of {args.repeat}")
    header = f"{'trajectories':>12s} {'length':>6s} {'steps':>6s} {'learn ms':>9s} {'ratio':>6s}"
    print(header)
    print("-" * len(header))
    for key in sorted(walks, key=lambda k: (k[1] != 25, k[0], k[1])):
        traces = walks[key]
        t = best(partial(learn_from_trajectories, domain, traces), args.repeat)
        steps = sum(len(x) for x in traces)
        print(f"{key[0]:12d} {key[1]:6d} {steps:6d} {t * 1e3:9.2f} {t / base:6.2f}", flush=True)
    largest = walks[(32, 25)]
    with tempfile.TemporaryDirectory() as tmp:
        paths = [Path(tmp) / f"t{i}.traj" for i in range(len(largest))]
        for path, trace in zip(paths, largest, strict=True):
            write_trajectory(path, trace)
        t = best(lambda: [read_trajectory(p, domain) for p in paths], args.repeat)
    print(f"reading the {len(paths)} files of 25 steps back: {t * 1e3:.2f} ms")


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    names = [d.name for d in DOMAINS]
    parser.add_argument("--domains", nargs="+", default=names, choices=names)
    parser.add_argument("--traces", type=int, nargs="+", default=[1, 3, 5, 10])
    parser.add_argument("--length", type=int, default=30, help="steps per random walk")
    parser.add_argument("--negatives", default="needed", choices=NEGATIVE_RULES)
    parser.add_argument("--keep-implied", action="store_true")
    parser.add_argument("--fresh", type=int, default=2, help="larger fresh problems per row")
    parser.add_argument("--timing", action="store_true", help="time learning instead")
    parser.add_argument("--domain", default="blocksworld", choices=names, help="for --timing")
    parser.add_argument("--repeat", type=int, default=3, help="for --timing")
    args = parser.parse_args()
    if args.timing:
        timing(args)
    else:
        quality(args)


if __name__ == "__main__":
    main()
