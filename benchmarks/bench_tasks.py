"""Inference end to end, per task and prior: does one demonstration give a domain that solves
fresh, bigger problems in simulation, and what does it cost?

    .venv/bin/python benchmarks/bench_tasks.py [--tasks stacking hanoi] [--priors uniform oracle]
        [--demos 1] [--validation 3] [--validation-objects 3] [--sizes 2 5 9] [--fresh 10]

For each task: ``--demos`` labelled demos with 3 objects (seeds 0, 1, …), ``--validation``
problems with ``--validation-objects`` objects, ``ours`` with each prior; then the found domain
is run on ``--fresh`` problems of each size in ``--sizes`` (seeds from 7000, never seen by the
search). Prints per task and prior: whether Q_v was solved, ω, candidates, motion-planner queries
issued and requested, the search's wall time, fresh problems solved per size, and the reasons of
the failures. Kinematic skills; ``--full`` for full fidelity.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from dominfer.inference.pipeline import InferConfig, infer
from dominfer.ingest import ingest
from dominfer.logic.tasks import TASKS
from dominfer.logic.vocabulary import Vocabulary
from dominfer.planning.execute import TampConfig
from dominfer.planning.tamp import TampValidator
from dominfer.rollout.demonstrator import DemoConfig, record_demo
from dominfer.sim.world import Fidelity
from fresh import fresh_problems, solved_per_size

BASIC = [t.name for t in TASKS.values() if not t.composed]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--tasks", nargs="+", default=BASIC, choices=sorted(TASKS))
    parser.add_argument("--priors", nargs="+", default=["uniform", "oracle"])
    parser.add_argument("--demos", type=int, default=1)
    parser.add_argument("--validation", type=int, default=3)
    parser.add_argument("--validation-objects", type=int, nargs="+", default=[3])
    parser.add_argument("--sizes", type=int, nargs="+", default=[2, 5, 9])
    parser.add_argument("--fresh", type=int, default=10, help="fresh problems per size")
    parser.add_argument("--full", action="store_true", help="full-fidelity skills")
    args = parser.parse_args()
    fidelity = Fidelity.FULL if args.full else Fidelity.KINEMATIC
    vocabulary = Vocabulary.default()
    sizes = " ".join(f"{n:>3d}" for n in args.sizes)
    header = (
        f"{'task':15s} {'prior':8s} {'Q_v':>4s} {'|ω|':>4s} {'cands':>5s} {'issued':>6s} "
        f"{'request':>7s} {'search s':>8s}  fresh solved per size ({sizes})"
    )
    print(f"{fidelity.value} skills, {args.demos} demo(s), {args.validation} validation problems")
    print(header)
    print("-" * len(header))
    config = TampConfig(fidelity=fidelity)
    patient = TampConfig(fidelity=fidelity, timeout_s=600.0)
    with tempfile.TemporaryDirectory() as tmp:
        for name in args.tasks:
            demos = [
                ingest(
                    record_demo(
                        name,
                        3,
                        seed,
                        Path(tmp) / f"{name}-{seed}.mcap",
                        DemoConfig(fidelity=fidelity),
                    ).path
                )
                for seed in range(args.demos)
            ]
            fresh = fresh_problems(name, args.sizes, args.fresh)
            with TampValidator(fresh, vocabulary, patient) as judge:
                for prior in args.priors:
                    started = time.perf_counter()
                    inferred = infer(
                        demos,
                        InferConfig(
                            prior=prior,
                            validation=args.validation,
                            objects=tuple(args.validation_objects),
                            tamp=config,
                        ),
                        vocabulary=vocabulary,
                    )
                    r = inferred.search
                    took = time.perf_counter() - started
                    outcome = judge.validate(r.domain)
                    per_size = [
                        f"{k:>3d}" for k in solved_per_size(outcome, args.sizes, args.fresh)
                    ]
                    reasons = sorted({p.describe() for p in outcome.problems if not p.success})
                    print(
                        f"{name:15s} {prior:8s} {'yes' if r.success else 'no':>4s} "
                        f"{len(r.omega):4d} {len(r.trace):5d} {r.queries:6d} "
                        f"{r.queries + r.cached_queries:7d} {took:8.1f}  {' '.join(per_size)}"
                        + (f"  failures: {'; '.join(reasons)[:200]}" if reasons else ""),
                        flush=True,
                    )
                    print(f"{'':15s} ω = {r.omega}", flush=True)


if __name__ == "__main__":
    main()
