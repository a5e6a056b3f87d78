"""Behaviour-cloning baselines per basic task and policy: training time, accuracy, and closed-loop
success on fresh problems of more objects than the demonstrations had.

    .venv/bin/python benchmarks/bench_bc.py [--dataset NAME[@V] --root DIR] [--tasks stacking ...]
        [--variants logical continuous hybrid] [--sizes 2 5 9] [--fresh 10] [--threads 1]

Without ``--dataset`` it first generates the paper's training set into a temporary root (30
demonstrations per basic task, 2–4 objects; about 20 minutes on two cores). For each task and
variant it trains one policy (``train_bc`` with its defaults: a fifth of the episodes held out,
early stopping), then runs it closed-loop in simulation (kinematic skills, 30 s and the default
step budget per problem) on ``--fresh`` problems of each size in ``--sizes``, seeds from 7000 (no
demonstration saw them). Prints per task and policy: training pairs, accuracy on them and on the
held-out pairs, training time and epochs, solved problems per size, and the failure reasons.
"""

from __future__ import annotations

import argparse
import collections
import tempfile
import time
from pathlib import Path

import torch

from dominfer.datasets.build import GenerateConfig, generate
from dominfer.logic.tasks import TASKS, sample_problem
from dominfer.models.bc import BCTrainConfig, Variant, train_bc
from dominfer.rollout.policy_run import RunConfig, run_policy

BASIC = [t.name for t in TASKS.values() if not t.composed]
FRESH_SEED = 7000


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--dataset", help="dataset NAME or NAME@VERSION (default: generate one)")
    parser.add_argument("--root", type=Path, default=Path("datasets"))
    parser.add_argument("--tasks", nargs="+", default=BASIC, choices=BASIC)
    parser.add_argument("--variants", nargs="+", default=[v.value for v in Variant])
    parser.add_argument("--sizes", type=int, nargs="+", default=[2, 5, 9])
    parser.add_argument("--fresh", type=int, default=10, help="fresh problems per size")
    parser.add_argument("--threads", type=int, default=1, help="torch CPU threads")
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    with tempfile.TemporaryDirectory() as tmp:
        root, ref = args.root, args.dataset
        if ref is None:
            root, ref = Path(tmp), "basic-train"
            started = time.perf_counter()
            generate(root, ref, GenerateConfig(tuple(BASIC), per_task=30, objects=(2, 3, 4)))
            print(f"generated {ref}: {time.perf_counter() - started:.0f} s")
        run(root, ref, args.tasks, [Variant(v) for v in args.variants], args.sizes, args.fresh)


def run(
    root: Path, ref: str, tasks: list[str], variants: list[Variant], sizes: list[int], fresh: int
) -> None:
    """Train and run every (task, variant); print one row each and the totals."""
    solved_head = " ".join(f"{f'n={n}':>5s}" for n in sizes)
    header = (
        f"{'task':15s} {'policy':13s} {'pairs':>5s} {'train':>6s} {'held':>6s} {'train s':>7s} "
        f"{'epochs':>6s}  {solved_head}  {'run s':>5s}"
    )
    print(
        f"dataset {ref}; kinematic skills; {fresh} fresh problems per size from seed {FRESH_SEED}"
    )
    print("train/held: next-action accuracy on the training and the held-out pairs; n=K: solved")
    print(header)
    print("-" * len(header))
    totals: collections.Counter[tuple[Variant, int]] = collections.Counter()
    for task in tasks:
        for variant in variants:
            result = train_bc(root, ref, BCTrainConfig(task, variant))
            solved = []
            reasons: collections.Counter[str] = collections.Counter()
            started = time.perf_counter()
            for n in sizes:
                ok = 0
                for seed in range(FRESH_SEED, FRESH_SEED + fresh):
                    outcome = run_policy(result.policy, sample_problem(task, n, seed), RunConfig())
                    ok += outcome.success
                    if not outcome.success:
                        reasons[f"n={n} {outcome.reason}"] += 1
                solved.append(ok)
                totals[variant, n] += ok
            held = result.validation_accuracy
            cells = " ".join(f"{k:>5d}" for k in solved)
            print(
                f"{task:15s} {'BC-' + variant.value:13s} {result.train_pairs:5d} "
                f"{result.train_accuracy:6.3f} {'-' if held is None else f'{held:.3f}':>6s} "
                f"{result.time_s:7.1f} {result.epochs:6d}  {cells}  "
                f"{time.perf_counter() - started:5.0f}",
                flush=True,
            )
            if reasons:
                listed = ", ".join(f"{r} x{c}" for r, c in sorted(reasons.items()))
                print(f"{'':16s}failures: {listed}", flush=True)
    print("-" * len(header))
    pad = " " * (len(header) - len(solved_head) - 7 - 29)
    for variant in variants:
        cells = " ".join(f"{totals[variant, n]:>5d}" for n in sizes)
        print(f"{'all tasks':15s} {'BC-' + variant.value:13s}{pad}{cells}  of {fresh * len(tasks)}")


if __name__ == "__main__":
    main()
