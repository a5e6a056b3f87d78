"""The learned prior: training time, leave-one-task-out scores, calibration, and the search with
``gat`` against ``uniform`` and ``oracle``.

    .venv/bin/python benchmarks/bench_estimator.py --root DATASETS [--train basic-train@1.0.0]
        [--composed composed-test@1.0.0] [--models out/bench-estimator] [--tasks …]
        [--kind elements|paper] [--priors gat uniform oracle] [--no-search] [--validation 3]
        [--sizes 2 5 9] [--fresh 3] [--plugin examples/fruit_bowl/fruit_bowl …]

``--kind`` chooses the estimators (``EstimatorConfig.kind``): ``elements``, dominfer's, which
score each element from its own features with shared weights, or ``paper``, Huang et al.'s,
with one output per element of the vocabulary.

1. **Training time**: the estimators trained on every problem of ``--train`` (the nine basic
   tasks' 270 problems), on ``--threads`` torch threads (1: the graphs are too small to split).
2. **Leave one task out**: for each basic task, a model trained on the other eight, scored on
   the held-out task's problems; for each composed task (``--composed``, never trained on) and
   each task of a ``--plugin`` (its types, predicates and actions never seen either), the
   model trained on all nine. Per task: mean average precision of the scores against the labels,
   the share of problems whose ω_top is exactly their label set, Brier and ECE at T = 1 and at
   the model's temperature (out of task: the temperatures were fitted on other tasks).
3. **Calibration** of the all-nine model on its validation split (in distribution).
4. **The search** per task, as ``bench_tasks.py`` runs it: one demo with 3 objects (seed 0),
   ``--validation`` problems, ``ours`` with each prior (``gat`` with the task's
   leave-one-task-out model), then the found domain on ``--fresh`` problems of each size in
   ``--sizes`` (seeds from 7000). Candidates, motion-planner queries issued and requested, the
   search's wall time, fresh problems solved.

Trained models are kept in ``--models`` (one folder per held-out task, ``all`` for all nine)
and reused when their card names the same dataset fingerprint and config; ``--retrain`` trains
them again.
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path
from typing import Any

from dominfer.datasets.dataset import Dataset
from dominfer.datasets.training import load_training_view
from dominfer.inference.pipeline import InferConfig, infer
from dominfer.ingest import ingest
from dominfer.logic.plugin_loading import load_plugins
from dominfer.logic.tasks import TASKS
from dominfer.logic.vocabulary import Vocabulary
from dominfer.models.checkpoint import card_kind, read_card
from dominfer.models.estimator import KINDS, EstimatorConfig
from dominfer.models.evaluation import TaskScores, evaluate_by_task
from dominfer.models.trained import (
    ELEMENTS,
    ElementEstimatorSpec,
    EstimatorSpec,
    TrainedEstimator,
    load_estimator,
)
from dominfer.models.training import TrainConfig, train_on_dataset
from dominfer.planning.execute import TampConfig
from dominfer.planning.tamp import TampValidator
from dominfer.rollout.demonstrator import DemoConfig, record_demo
from fresh import fresh_problems, solved_per_size

BASIC = [t.name for t in TASKS.values() if not t.composed]
COMPOSED = [t.name for t in TASKS.values() if t.composed]


def _model(
    args: argparse.Namespace, name: str, holdout: list[str], vocabulary: Vocabulary
) -> tuple[TrainedEstimator, tuple[float, float] | None]:
    """The model trained without ``holdout``, from ``--models`` if it is there; its training
    time (wall, CPU) when trained now."""
    folder = Path(args.models) / name
    config = TrainConfig(seed=args.seed, threads=args.threads, model=_estimators(args.kind))
    fingerprint = Dataset.open(args.root, args.train).manifest.fingerprint
    wanted = ELEMENTS if args.kind == "elements" else "gat-relevance"
    if folder.is_dir() and not args.retrain and card_kind(folder) == wanted:
        card = read_card(folder, ElementEstimatorSpec if args.kind == "elements" else EstimatorSpec)
        if (
            card.dataset is not None
            and card.dataset.fingerprint == fingerprint
            and card.training.get("config") == json.loads(json.dumps(config.to_dict()))
            and card.training.get("holdout_tasks") == sorted(holdout)
        ):
            return load_estimator(folder, vocabulary), None
    started, cpu = time.perf_counter(), time.process_time()
    result = train_on_dataset(args.root, args.train, config, holdout_tasks=holdout)
    took = (time.perf_counter() - started, time.process_time() - cpu)
    result.estimator.save(folder)
    return result.estimator, took


def _estimators(kind: str) -> EstimatorConfig:
    return EstimatorConfig.paper() if kind == "paper" else EstimatorConfig()


def _row(task: str, s: TaskScores) -> str:
    p, a = s.predicates, s.actions
    return (
        f"{task:15s} {s.problems:4d} {s.average_precision:6.3f} {s.omega_exact:7.2f}   "
        f"{p.before.brier:.3f}/{p.after.brier:.3f}  {p.before.ece:.3f}/{p.after.ece:.3f}   "
        f"{a.before.brier:.3f}/{a.after.brier:.3f}  {a.before.ece:.3f}/{a.after.ece:.3f}"
    )


def main() -> None:
    # the plugins load first: their tasks are choices, their elements the vocabulary's
    first = argparse.ArgumentParser(add_help=False)
    first.add_argument("--plugin", action="append", default=[])
    plugins = first.parse_known_args()[0].plugin
    names = {p.name for p in (load_plugins(plugins) if plugins else ())}
    extra = [name for name, t in TASKS.items() if t.plugin in names]
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument(
        "--plugin", action="append", default=[], help="a plugin to load (repeatable)"
    )
    parser.add_argument("--root", default="datasets", help="folder of the datasets")
    parser.add_argument("--train", default="basic-train@1.0.0")
    parser.add_argument("--composed", default="composed-test@1.0.0", help="'' to skip")
    parser.add_argument("--models", default="out/bench-estimator")
    parser.add_argument("--retrain", action="store_true")
    parser.add_argument("--kind", default="elements", choices=KINDS, help="the estimators")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--threads", type=int, default=1, help="torch threads of training")
    parser.add_argument(
        "--tasks", nargs="+", default=BASIC + COMPOSED + extra, choices=sorted(TASKS)
    )
    parser.add_argument("--priors", nargs="+", default=["gat", "uniform", "oracle"])
    parser.add_argument("--no-search", action="store_true")
    parser.add_argument("--validation", type=int, default=3)
    parser.add_argument("--sizes", type=int, nargs="+", default=[2, 5, 9])
    parser.add_argument("--fresh", type=int, default=3, help="fresh problems per size")
    args = parser.parse_args()
    vocabulary = Vocabulary.default()

    # 1. training time on the full training set
    everything, took = _model(args, "all", [], vocabulary)
    card = everything.card
    print(
        f"training set {card.dataset}: {card.training['train_problems']} problems trained on, "
        f"{card.training['val_problems']} validated on, {args.threads} torch thread(s)"
    )
    if took is None:
        print(
            f"  trained earlier: {card.training['time_s']:.1f} s of training, "
            f"{card.training['epochs_run']} epochs (--retrain to time it again)"
        )
    else:
        print(
            f"  trained now: {took[0]:.1f} s wall, {took[1]:.1f} s CPU (on a busy machine the "
            f"difference is waiting), {card.training['epochs_run']} epochs, best "
            f"{card.training['best_epoch']}"
        )

    # 2. leave one task out
    form = _estimators(args.kind).form
    graphs: list[Any] = []
    if not args.plugin:  # with a plugin, the vocabulary is not the one that labelled them
        graphs += load_training_view(args.root, args.train, "all", vocabulary, form)
        if args.composed:
            graphs += load_training_view(args.root, args.composed, "all", vocabulary, form)
    models: dict[str, Path] = {}
    header = (
        f"{'held-out task':15s} {'n':>4s} {'AP':>6s} {'ω exact':>7s}   "
        f"{'pred Brier':>11s}  {'pred ECE':>11s}   {'act Brier':>11s}  {'act ECE':>11s}"
    )
    print("\nleave one task out (scores before/after the model's temperature)")
    print(header)
    print("-" * len(header))
    for task in args.tasks:
        if task not in BASIC:
            model, folder = everything, Path(args.models) / "all"
        else:
            model, _ = _model(args, f"without-{task}", [task], vocabulary)
            folder = Path(args.models) / f"without-{task}"
        models[task] = folder
        held = [g for g in graphs if g.task == task]
        if not held:
            print(f"{task:15s}    0  (no labelled problems in the datasets)")
            continue
        print(_row(task, evaluate_by_task(model, held)[task]), flush=True)

    # 3. calibration in distribution
    print(
        f"\ncalibration of the all-nine model on its validation split "
        f"({card.training['val_problems']} problems)"
    )
    for kind in ("predicates", "actions"):
        cal = card.metrics["calibration"][kind]
        b, a = cal["before"], cal["after"]
        print(
            f"  {kind:10s} T = {a['temperature']:.3g}: Brier {b['brier']:.4f} → "
            f"{a['brier']:.4f}, ECE {b['ece']:.4f} → {a['ece']:.4f}"
        )

    if args.no_search:
        return
    # 4. the search with each prior
    sizes = " ".join(f"{n:>2d}" for n in args.sizes)
    header = (
        f"{'task':15s} {'prior':8s} {'Q_v':>4s} {'|ωtop|':>6s} {'|ω|':>4s} {'cands':>5s} "
        f"{'issued':>6s} {'request':>7s} {'search s':>8s}  fresh solved per size ({sizes})"
    )
    print(f"\nsearch: ours, 1 demo, {args.validation} validation problems, kinematic skills")
    print(header)
    print("-" * len(header))
    config = TampConfig()
    patient = TampConfig(timeout_s=600.0)
    with tempfile.TemporaryDirectory() as tmp:
        for name in args.tasks:
            log = record_demo(name, 3, 0, Path(tmp) / f"{name}.mcap", DemoConfig()).path
            demos = [ingest(log)]
            fresh = fresh_problems(name, args.sizes, args.fresh)
            with TampValidator(fresh, vocabulary, patient) as judge:
                for prior in args.priors:
                    started = time.perf_counter()
                    found = infer(
                        demos,
                        InferConfig(
                            prior=prior,
                            model=models[name] if prior == "gat" else None,
                            validation=args.validation,
                            tamp=config,
                        ),
                        vocabulary=vocabulary,
                    )
                    search_s = time.perf_counter() - started
                    r = found.search
                    outcome = judge.validate(r.domain)
                    per_size = [
                        f"{k:>2d}" for k in solved_per_size(outcome, args.sizes, args.fresh)
                    ]
                    print(
                        f"{name:15s} {prior:8s} {'yes' if r.success else 'no':>4s} "
                        f"{len(found.report.omega_top):6d} {len(r.omega):4d} {len(r.trace):5d} "
                        f"{r.queries:6d} {r.queries + r.cached_queries:7d} {search_s:8.1f}  "
                        f"{' '.join(per_size)}",
                        flush=True,
                    )
                    print(f"{'':15s} ω = {r.omega}", flush=True)


if __name__ == "__main__":
    main()
