"""How well and how fast ``dominfer learn`` recovers classical domains from few or many traces,
fully or partially observed, beside OffLAM on the same traces.

    .venv/bin/python benchmarks/bench_learn.py [--suite classical|amlgym] [--domains …]
        [--traces 1 3 5 10] [--hidden 0 10 30 50] [--offlam] [--length 30] [--negatives needed]
        [--chances uniform|purposeful] [--keep-implied] [--fresh 2]
    .venv/bin/python benchmarks/bench_learn.py --timing [--domain blocksworld] [--repeat 3]

**Quality** (the default): for each domain and each number of traces, the four-part score of the
learned domain against the true one, as action-model learners are compared: precision and recall
of positive preconditions, negative preconditions, add and delete effects, averaged over the
actions that were demonstrated (``unseen``: those that were not, which are not scored), and their
average; then ``fresh``: of ``--fresh`` test problems, how many the learned domain solves with a
plan valid in the true domain. The last rows average the domains per number of traces (and
share hidden).

- ``--suite classical`` (the default): the test domains of ``tests/inference/classical.py``, with
  random walks of ``--length`` steps on small problems and one Fast Downward plan per five
  traces (:func:`~tests.inference.classical.mixed_traces`); test problems are larger fresh ones.
  Learned with ``--chances uniform`` unless told otherwise: the traces are mostly random walks.
- ``--suite amlgym``: every domain of AMLGym's benchmarks that dominfer reads, learned from its
  first N learning trajectories (plans with a share of random steps) and tested on its solving
  problems; learned with ``--chances purposeful``, the model of such traces. Needs AMLGym
  (the ``bench`` extra and two packages more: ``amlgym_suite.INSTALL``).

**Partial observability** (``--hidden 10 30 50``): a share of the literals of every state (of all
groundings of the domain's predicates over the trace's objects, true and false) is hidden at
random, seeded by domain, trace and share, and dominfer learns from what is left. With
``--offlam`` (needs AMLGym), OffLAM learns from the same traces and its row follows dominfer's.

**Timing** (``--timing``): learning from 1 walk of 25 steps (the baseline), from more walks of that
length, and from 1 walk of more steps, each the best of ``--repeat`` runs; the steps learned from,
the time and its ratio to the baseline, and reading the trajectory files back (parse time) for the
largest case, to set against learning itself.
"""

from __future__ import annotations

import argparse
import random
import sys
import tempfile
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from functools import partial
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # the test domains live in tests/

from tests.inference.classical import BY_NAME, DOMAINS, mixed_traces, random_walk

from amlgym_suite import AmlgymDomain
from dominfer.errors import DominferError
from dominfer.inference.learn import PARTS, DomainScore, compare, learn_from_trajectories
from dominfer.inference.necessity import CHANCE_MODELS
from dominfer.inference.operators import NEGATIVE_RULES, LearnConfig
from dominfer.logic import Domain, Problem
from dominfer.logic.pddl_io import domain_to_pddl
from dominfer.logic.trajectory_file import (
    SymbolicTrajectory,
    groundings,
    read_trajectory,
    write_trajectory,
)
from dominfer.planning import PlannerConfig, solve
from timing import best

SHORT = {
    "preconditions": "pre",
    "negative_preconditions": "not-pre",
    "add_effects": "add",
    "delete_effects": "del",
}


@dataclass(frozen=True)
class Case:
    """A domain of a suite: the truth, its traces and its test problems."""

    name: str
    truth: Domain
    traces: Callable[[int], list[SymbolicTrajectory]]  # count → the first ``count`` traces
    test: Callable[[int], Problem]  # index → a test problem
    tests: int  # test problems there are
    amlgym: AmlgymDomain | None = None


def classical_cases(names: Sequence[str], length: int) -> list[Case]:
    """The test domains of ``tests/inference/classical.py``."""
    return [
        Case(
            name,
            BY_NAME[name].domain(),
            partial(mixed_traces, BY_NAME[name], length=length),
            BY_NAME[name].large,
            1_000,
        )
        for name in names
    ]


def amlgym_cases(names: Sequence[str]) -> list[Case]:
    """AMLGym's domains (those of ``names``, or all that load)."""
    from amlgym_suite import loadable

    chosen = [d for d in loadable() if not names or d.name in names]
    return [Case(d.name, d.domain, d.trajectories, d.problem, len(d.problems), d) for d in chosen]


def hide(trace: SymbolicTrajectory, domain: Domain, share: float, seed: str) -> SymbolicTrajectory:
    """``trace`` with ``share`` of the literals of every state (every grounding of the domain's
    predicates over its objects, true or false) hidden at random: unknown."""
    if share <= 0:
        return trace
    rng = random.Random(seed)
    every = sorted(groundings(domain, trace.objects))
    unknown = [frozenset(rng.sample(every, round(share * len(every)))) for _ in trace.states]
    states = [s - u for s, u in zip(trace.states, unknown, strict=True)]
    return SymbolicTrajectory(trace.objects, states, trace.actions, unknown)


def solved(case: Case, learned: Domain, count: int) -> int:
    """How many of the first ``count`` test problems the learned domain solves validly."""
    done = 0
    for index in range(min(count, case.tests)):
        problem = case.test(index)
        result = solve(learned, problem, PlannerConfig(timeout_s=60))
        if result.plan is None:
            continue
        try:
            result.plan.replay(case.truth, problem)
        except DominferError:
            continue
        done += 1
    return done


def _cells(score: DomainScore) -> str:
    parts = " ".join(f"{score.part(p).precision:4.2f} {score.part(p).recall:4.2f}" for p in PARTS)
    return f"{parts} {score.precision:4.2f} {score.recall:4.2f}"


def quality(args: argparse.Namespace) -> None:
    chances = args.chances or ("purposeful" if args.suite == "amlgym" else "uniform")
    config = LearnConfig(
        negatives=args.negatives, drop_implied=not args.keep_implied, chances=chances
    )
    if args.suite == "amlgym":
        cases = amlgym_cases(args.domains)
        source = "AMLGym's learning trajectories"
    else:
        cases = classical_cases(args.domains or [d.name for d in DOMAINS], args.length)
        source = f"random walks of {args.length} steps and one plan per five traces"
    if args.offlam:
        from amlgym_suite import benchmarks_root

        benchmarks_root()  # fail now, with the install line, not after the first domain
    print(
        f"{args.suite}: {source}; --negatives {config.negatives}, --chances {config.chances}, "
        f"implied preconditions {'dropped' if config.drop_implied else 'kept'}; "
        "P/R averaged over demonstrated actions"
    )
    parts = " ".join(f"{SHORT[p]:>9s}" for p in PARTS)
    header = (
        f"{'domain':13s} {'learner':8s} {'traces':>6s} {'hid%':>4s} {'steps':>5s} {parts} "
        f"{'all':>9s} unseen fresh"
    )
    print(header)
    print(f"{'':40s}" + " ".join(f"{'P    R':>9s}" for _ in range(len(PARTS) + 1)))
    print("-" * len(header))
    totals: dict[tuple[str, int, int], list[DomainScore]] = {}
    for case in cases:
        for count in args.traces:
            complete = case.traces(count)
            for hidden in args.hidden:
                traces = [
                    hide(t, case.truth, hidden / 100, f"{case.name}-{i}-{hidden}")
                    for i, t in enumerate(complete)
                ]
                result = learn_from_trajectories(case.truth, traces, config=config)
                rows = [("dominfer", result.domain)]
                if args.offlam:
                    from amlgym_suite import offlam

                    truth = case.amlgym or _written(case)
                    rows.append(("OffLAM", offlam(truth, traces)))
                for learner, learned in rows:
                    key = f"{case.name:13s} {learner:8s} {count:6d} {hidden:4d}"
                    if learned is None:
                        print(f"{key} {result.transitions:5d}  (failed)", flush=True)
                        continue
                    score = compare(learned, case.truth, result.unseen)
                    totals.setdefault((learner, count, hidden), []).append(score)
                    fresh = solved(case, learned, args.fresh)
                    print(
                        f"{key} {result.transitions:5d} {_cells(score)} "
                        f"{len(score.unobserved):6d} {fresh:>2d}/{min(args.fresh, case.tests)}",
                        flush=True,
                    )
    print("-" * len(header))
    for (learner, count, hidden), scores in sorted(totals.items(), key=lambda kv: kv[0][1:]):
        cells = " ".join(
            f"{_mean(s.part(p).precision for s in scores):4.2f} "
            f"{_mean(s.part(p).recall for s in scores):4.2f}"
            for p in PARTS
        )
        precision, recall = _mean(s.precision for s in scores), _mean(s.recall for s in scores)
        print(
            f"{'mean':13s} {learner:8s} {count:6d} {hidden:4d} {'':5s} {cells} "
            f"{precision:4.2f} {recall:4.2f}"
        )


def _written(case: Case) -> AmlgymDomain:
    """A classical test domain written as a PDDL file, for OffLAM (kept for the run)."""
    folder = Path(tempfile.mkdtemp(prefix="bench-learn-"))
    path = folder / f"{case.name}.pddl"
    path.write_text(domain_to_pddl(case.truth), encoding="utf-8")
    return AmlgymDomain(case.name, path, case.truth, (), ())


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
    parser.add_argument("--suite", default="classical", choices=["classical", "amlgym"])
    parser.add_argument("--domains", nargs="+", default=[], help="default: every one")
    parser.add_argument("--traces", type=int, nargs="+", default=[1, 3, 5, 10])
    parser.add_argument(
        "--hidden", type=int, nargs="+", default=[0], help="percent of literals hidden per state"
    )
    parser.add_argument("--offlam", action="store_true", help="run OffLAM beside (AMLGym)")
    parser.add_argument("--length", type=int, default=30, help="steps per random walk")
    parser.add_argument("--negatives", default="needed", choices=NEGATIVE_RULES)
    parser.add_argument("--chances", choices=CHANCE_MODELS, help="default: by suite")
    parser.add_argument("--keep-implied", action="store_true")
    parser.add_argument("--fresh", type=int, default=2, help="test problems solved per row")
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
