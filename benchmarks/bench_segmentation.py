"""Precision and recall of segmenting generated human demonstrations, per task and noise level,
and per occlusion.

    .venv/bin/python benchmarks/bench_segmentation.py [--logs 20] [--tasks stacking hanoi ...]
        [--objects 2 3 4] [--levels 0/0/0 2/2/0.05 3/3/0.1 5/5/0.2]
        [--occlusions 1/0/0 0/3/1 1/6/2] [--occlusion-level 2/2/0.05] [--workers 2]

For every task, ``--logs`` problems (seeds 0, 1, …, object counts cycling through ``--objects``)
are placed once by the kinematic skills (:func:`dominfer.rollout.human.place_objects`) and
written as human demonstrations (:func:`dominfer.rollout.human.record_human_demo`: hand-like
moves, no gripper, camera-frame poses) at each noise level ``MM/DEG/DROP`` (position noise in
mm, rotation noise in degrees, share of frames lost in runs), then ingested without labels with
their scene files. A found action is right when it is the true one (name and objects) in the
true order: matches are the longest common subsequence of the found and the true actions;
precision = matches / found, recall = matches / true, summed over the logs of a cell. ``exact``
is the share of logs segmented into exactly the true actions; ``conf`` the mean confidence of
the found actions. The issue's bar: ≥ 0.95 up to 3 mm / 3° and 10 % drops; the last two default
levels go past the grid of 5 mm / 5° to show how it degrades.

The occlusion cells ``CARRIED/RESTING/OBJECTS`` write the same problems at ``--occlusion-level``
with the tracker losing objects for longer (:class:`~dominfer.rollout.human.TrackerConfig`):
the middle ``CARRIED`` share of every carry hidden by the hand (1: from 0.3 s before the object
leaves its place to 0.3 s after it lands, seen only where it rests), and ``OBJECTS`` resting
objects each hidden behind another object's carry for ``RESTING`` seconds. ``inferred`` counts
the found actions that were inferred from an object's changed rest, never seen, ``unk`` the share
of found actions with an unknown atom around them. The bar: ≥ 0.95 with every carry hidden
(``1/0/0``) and with one resting object hidden for 3 s (``0/3/1``); the others show how it
degrades with longer hiding and more objects.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path

from dominfer.logic.tasks import TASKS
from dominfer.rollout.human_plan import human_tasks

DEFAULT_TASKS = tuple(t for t in human_tasks() if not TASKS[t].composed)
"""The basic tasks a human demonstration is generated for: stacking, unstacking, sorting, Hanoi
and the kitchen tasks."""
DEFAULT_OCCLUSIONS = ("1/0/0", "0/3/1", "1/3/1", "0.7/6/2", "1/6/2", "1/10/2", "1/10/3")
"""Occlusion cells: hidden share of each carry / seconds a resting object is hidden / how many."""
DEFAULT_LEVELS = (
    "0/0/0",
    "1/1/0.05",
    "2/2/0.05",
    "3/3/0.1",
    "4/4/0.15",
    "5/5/0.2",
    "8/8/0.3",
    "12/12/0.4",
)


@dataclass(frozen=True)
class Outcome:
    """One log's segmentation against its truth."""

    task: str
    level: str
    truth: int
    found: int
    matched: int
    confidence: float
    seconds: float
    occlusion: str | None = None
    inferred: int = 0
    unknown: int = 0


def lcs(a: Sequence[object], b: Sequence[object]) -> int:
    """The length of the longest common subsequence of ``a`` and ``b``."""
    row = [0] * (len(b) + 1)
    for x in a:
        previous = 0
        for j, y in enumerate(b, 1):
            current = row[j]
            row[j] = previous + 1 if x == y else max(row[j], row[j - 1])
            previous = current
    return row[-1]


def run_problem(
    task: str,
    n: int,
    seed: int,
    levels: Sequence[str],
    occlusions: Sequence[str] = (),
    occlusion_level: str = "2/2/0.05",
) -> list[Outcome]:
    """Place one problem, write it at every level and every occlusion, segment each log."""
    from dominfer.ingest import IngestConfig, ingest
    from dominfer.ingest.scene.scene_file import read_scene, reader_config
    from dominfer.rollout.human import HumanConfig, TrackerConfig, place_objects, record_human_demo

    placements = place_objects(task, n, seed)
    cells = [(level, None) for level in levels]
    cells += [(occlusion_level, occlusion) for occlusion in occlusions]
    out = []
    with tempfile.TemporaryDirectory() as tmp:
        for level, occlusion in cells:
            mm, deg, drop = (float(v) for v in level.split("/"))
            carried, resting, objects = (
                (0.0, 0.0, 0) if occlusion is None else _occlusion(occlusion)
            )
            tracker = TrackerConfig(
                noise_mm=mm,
                noise_deg=deg,
                drop_rate=drop,
                hide_carried=carried,
                hide_resting_s=resting,
                hidden_resting=objects,
            )
            path = Path(tmp) / f"{task}-{n}-{seed}.mcap"
            demo = record_human_demo(
                task, n, seed, path, HumanConfig(tracker=tracker), placements=placements
            )
            started = time.perf_counter()
            reader = reader_config(read_scene(demo.scene_file))
            result = ingest(demo.path, IngestConfig(reader=reader, ignore_labels=True))
            seconds = time.perf_counter() - started
            steps = result.trajectory.steps
            found = result.trajectory.actions
            out.append(
                Outcome(
                    task,
                    level,
                    len(demo.actions),
                    len(found),
                    lcs(demo.actions, found),
                    sum(s.confidence for s in steps),
                    seconds,
                    occlusion,
                    sum(s.source == "inferred" for s in steps),
                    sum(bool(s.pre_unknown or s.post_unknown) for s in steps),
                )
            )
    return out


def _occlusion(cell: str) -> tuple[float, float, int]:
    """``CARRIED/RESTING/OBJECTS`` as numbers."""
    carried, resting, objects = cell.split("/")
    return float(carried), float(resting), int(objects)


def _row(cell: Sequence[Outcome]) -> tuple[int, int, int, str]:
    """true, found, and the precision … conf columns of a table row."""
    truth = sum(o.truth for o in cell)
    found = sum(o.found for o in cell)
    matched = sum(o.matched for o in cell)
    exact = sum(o.matched == o.truth == o.found for o in cell) / len(cell)
    conf = sum(o.confidence for o in cell) / max(found, 1)
    text = (
        f"{matched / max(found, 1):.3f} | {matched / max(truth, 1):.3f} | {exact:.2f} | {conf:.2f}"
    )
    return len(cell), truth, found, text


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--logs", type=int, default=20, help="logs per task and noise level")
    parser.add_argument("--tasks", nargs="+", default=list(DEFAULT_TASKS))
    parser.add_argument("--objects", nargs="+", type=int, default=[2, 3, 4])
    parser.add_argument("--levels", nargs="*", default=list(DEFAULT_LEVELS))
    parser.add_argument("--occlusions", nargs="*", default=list(DEFAULT_OCCLUSIONS))
    parser.add_argument("--occlusion-level", default="2/2/0.05")
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args()
    jobs = [
        (
            task,
            args.objects[seed % len(args.objects)],
            seed,
            args.levels,
            args.occlusions,
            args.occlusion_level,
        )
        for task in args.tasks
        for seed in range(args.logs)
    ]
    started = time.perf_counter()
    outcomes: list[Outcome] = []
    with ProcessPoolExecutor(max_workers=args.workers) as pool:
        for found in pool.map(run_problem, *zip(*jobs, strict=True)):
            outcomes.extend(found)
    print(
        f"segmentation of generated human demos: {args.logs} logs per cell, objects "
        f"{args.objects}, levels MM/DEG/DROP ({time.perf_counter() - started:.0f} s)"
    )
    if args.levels:
        print()
        print(
            "| task | noise mm/deg/drop | logs | true | found | precision | recall | exact | conf |"
        )
        print("|---|---|---|---|---|---|---|---|---|")
    for task in args.tasks:
        for level in args.levels:
            cell = [o for o in outcomes if (o.task, o.level, o.occlusion) == (task, level, None)]
            logs, truth, found, text = _row(cell)
            print(f"| {task} | {level} | {logs} | {truth} | {found} | {text} |")
    if args.occlusions:
        print()
        print(
            f"occlusions at {args.occlusion_level}: CARRIED share of each carry hidden / "
            "RESTING seconds a resting object is hidden / OBJECTS so hidden"
        )
        print()
        print(
            "| task | occlusion | logs | true | found | precision | recall | exact | conf | "
            "inferred | unk |"
        )
        print("|---|---|---|---|---|---|---|---|---|---|---|")
    for task in args.tasks:
        for occlusion in args.occlusions:
            cell = [o for o in outcomes if (o.task, o.occlusion) == (task, occlusion)]
            logs, truth, found, text = _row(cell)
            inferred = sum(o.inferred for o in cell)
            unknown = sum(o.unknown for o in cell) / max(found, 1)
            print(
                f"| {task} | {occlusion} | {logs} | {truth} | {found} | {text} | {inferred} | "
                f"{unknown:.2f} |"
            )
    seconds = [o.seconds for o in outcomes]
    print()
    print(f"ingest time per log: median {sorted(seconds)[len(seconds) // 2]:.2f} s")


if __name__ == "__main__":
    main()
