"""The paper's experiments: planning success, search cost and the size of Q_v.

``run_eval(EvalConfig, out)`` lays out the jobs of one experiment (:func:`experiment_jobs`),
runs the preparations and then the cases in parallel on one executor (:mod:`dominfer.executor`),
skipping every case ``out`` already holds, and returns the results table. The presets:
``quick`` finishes within minutes on 2 cores; ``paper`` is the full protocol (10 fresh problems
per object count 2…9 per basic task, 3…9 for the composed tasks).
"""

from __future__ import annotations

import json
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import polars as pl

from dominfer.atomic import atomic_write_text
from dominfer.errors import EvalError
from dominfer.eval.cases import (
    METHODS,
    Case,
    Preparation,
    fresh_seed,
    method,
    prepare,
    run_case,
)
from dominfer.eval.prepared import PreparationRecord, is_prepared
from dominfer.eval.results import ResultRow, ResultStore
from dominfer.executor import Executor, ExecutorConfig, parallel_map
from dominfer.logic.tasks import MAX_OBJECTS
from dominfer.sim.fidelity import Fidelity

EXPERIMENTS = ("success", "search-cost", "validation-size")
SEARCH_METHODS = ("ours", "rib", "contraction", "hill-climbing")


@dataclass(frozen=True)
class EvalConfig:
    """What one experiment runs."""

    experiment: str  # "success", "search-cost" or "validation-size"
    tasks: tuple[str, ...]
    # success: methods of METHODS; search-cost: search methods; validation-size: one method
    methods: tuple[str, ...]
    objects: tuple[int, ...] = (2, 3, 4, 5, 6, 7, 8, 9)  # fresh problems' movable objects
    problems: int = 10  # fresh problems per object count
    limit_s: float = 30.0  # per fresh problem, the paper's limit
    seeds: tuple[int, ...] = (0,)  # search-cost: seeds of every search (rib's random orders)
    rib_seeds: tuple[int, ...] = (0, 1, 2)  # search-cost: rib runs with each of these
    sizes: tuple[int, ...] = (1, 2, 3, 5)  # validation-size: |Q_v| values
    validation: int = 3  # |Q_v| of the success experiment's inferences
    prior: str = "uniform"  # search-cost: the prior of every search
    fidelity: Fidelity = Fidelity.KINEMATIC  # of the demonstrations, the searches and the cases
    dataset: str = ""  # the behaviour-cloning policies' training set, ROOT:NAME@VERSION
    # where the preparations and cases run (never part of what they measure)
    executor: ExecutorConfig = field(default_factory=lambda: ExecutorConfig("local", 2))
    composed_from: int = 3  # composed tasks are evaluated from this many objects up

    def __post_init__(self) -> None:
        if self.experiment not in EXPERIMENTS:
            raise EvalError(
                f"unknown experiment {self.experiment!r}", hint=f"known: {', '.join(EXPERIMENTS)}"
            )
        from dominfer.logic.tasks import task

        for name in self.tasks:
            task(name)  # raises, listing the known tasks
        known = SEARCH_METHODS if self.experiment == "search-cost" else tuple(METHODS)
        for name in self.methods:
            if name not in known:
                raise EvalError(f"unknown method {name!r}", hint=f"known: {', '.join(known)}")
        if not self.tasks or not self.methods or self.problems < 1:
            raise EvalError("need at least one task, one method and one problem")
        bad = [n for n in self.objects if not 2 <= n <= MAX_OBJECTS]
        if bad:
            raise EvalError(f"object counts {bad} outside 2…{MAX_OBJECTS}")
        if not self.limit_s > 0:
            raise EvalError(f"limit_s must be positive, got {self.limit_s}")


_BASIC = (
    "stacking",
    "unstacking",
    "sorting",
    "washing",
    "grilling",
    "cooking",
    "table_cleaning",
    "painting",
    "hanoi",
)
_COMPOSED = ("unpack_and_cook", "cook_and_plate", "labeling")

PRESETS: dict[str, dict[str, EvalConfig]] = {
    "quick": {
        "success": EvalConfig(
            "success",
            ("stacking", "sorting", "washing", "hanoi", "labeling"),
            ("ours-uniform",),
            objects=(2, 4, 6),
            problems=2,
        ),
        "search-cost": EvalConfig(
            "search-cost", ("stacking", "hanoi"), SEARCH_METHODS, rib_seeds=(0, 1)
        ),
        "validation-size": EvalConfig(
            "validation-size",
            ("stacking", "washing"),
            ("ours-uniform",),
            objects=(2, 5),
            problems=2,
            sizes=(1, 2, 3),
        ),
    },
    "paper": {
        "success": EvalConfig(
            "success",
            _BASIC + _COMPOSED,
            ("ours-gat", "ours-uniform", "bc-logical", "bc-continuous", "bc-hybrid"),
        ),
        "search-cost": EvalConfig(
            "search-cost", _BASIC + _COMPOSED, SEARCH_METHODS, rib_seeds=(0, 1, 2, 3, 4)
        ),
        "validation-size": EvalConfig(
            "validation-size", _BASIC, ("ours-uniform",), objects=(2, 5, 9), problems=3
        ),
    },
}


def preset(name: str, experiment: str) -> EvalConfig:
    """The preset ``name`` ("quick" or "paper") of ``experiment``."""
    try:
        return PRESETS[name][experiment]
    except KeyError:
        raise EvalError(
            f"no preset {name!r} for {experiment!r}", hint=f"presets: {', '.join(PRESETS)}"
        ) from None


@dataclass(frozen=True)
class ExperimentJobs:
    """The jobs of one experiment: preparations first, then the cases."""

    preparations: tuple[Preparation, ...]
    cases: tuple[Case, ...]
    skipped: tuple[str, ...] = field(default=())  # (method, task) pairs left out, and why


def experiment_jobs(config: EvalConfig, out: str | Path) -> ExperimentJobs:
    """Every preparation and case of ``config``, with their folders under ``out``."""
    from dominfer.logic.tasks import task

    root = Path(out)
    preparations: dict[str, Preparation] = {}
    cases: list[Case] = []
    skipped: list[str] = []

    def prepared(name: str, task_name: str, validation: int) -> str:
        folder = root / "prepared" / name / task_name / f"qv{validation}"
        job = Preparation(
            name,
            task_name,
            str(folder),
            validation=validation,
            fidelity=config.fidelity,
            dataset=config.dataset,
        )
        preparations.setdefault(str(folder), job)
        return str(folder)

    def fresh(task_name: str) -> list[tuple[int, int]]:
        t = task(task_name)
        low = max(t.min_objects, config.composed_from if t.composed else 2)
        beyond = [n for n in config.objects if n > t.max_objects]
        if beyond:
            note = f"{task_name} with {beyond} objects: its fixtures take {t.max_objects} at most"
            if note not in skipped:
                skipped.append(note)
        return [
            (n, fresh_seed(n, i))
            for n in config.objects
            if low <= n <= t.max_objects
            for i in range(config.problems)
        ]

    for task_name in config.tasks:
        composed = task(task_name).composed
        if config.experiment == "success":
            for name in config.methods:
                if composed and method(name).kind == "policy":
                    skipped.append(f"{name} on {task_name}: policies are trained per basic task")
                    continue
                folder = prepared(name, task_name, config.validation)
                cases += [
                    Case(
                        "success",
                        name,
                        task_name,
                        n,
                        seed,
                        folder,
                        config.limit_s,
                        config.fidelity,
                        config.validation,
                    )
                    for n, seed in fresh(task_name)
                ]
        elif config.experiment == "validation-size":
            for name in config.methods:
                for k in config.sizes:
                    folder = prepared(name, task_name, k)
                    cases += [
                        Case(
                            "validation-size",
                            f"{name}-qv{k}",
                            task_name,
                            n,
                            seed,
                            folder,
                            config.limit_s,
                            config.fidelity,
                            k,
                        )
                        for n, seed in fresh(task_name)
                    ]
        else:
            n = max(3, task(task_name).min_objects)
            demo = root / "demos" / f"{task_name}.mcap"
            for name in config.methods:
                seeds = config.rib_seeds if name == "rib" else config.seeds
                cases += [
                    Case(
                        "search-cost",
                        name,
                        task_name,
                        n,
                        seed,
                        "",
                        config.limit_s,
                        config.fidelity,
                        config.validation,
                        str(demo),
                        config.prior,
                    )
                    for seed in seeds
                ]
    return ExperimentJobs(tuple(preparations.values()), tuple(cases), tuple(skipped))


def run_eval(
    config: EvalConfig,
    out: str | Path,
    *,
    on_prepared: Callable[[str], None] | None = None,
    on_row: Callable[[ResultRow], None] | None = None,
    on_jobs: Callable[[ExperimentJobs, int, int], None] | None = None,
) -> pl.DataFrame:
    """Run ``config``'s experiment into ``out``; cases ``out`` already holds are not rerun.
    Returns the whole results table of ``out`` (``results.parquet``). ``on_jobs`` hears the
    experiment's jobs and how many preparations and cases are left to run."""
    root = Path(out)
    root.mkdir(parents=True, exist_ok=True)
    store = ResultStore(root)
    planned = experiment_jobs(config, root)
    done = store.done()
    todo = [c for c in planned.cases if c.key not in done]
    needed = {c.prepared for c in todo if c.prepared}
    jobs = [p for p in planned.preparations if p.folder in needed and not is_prepared(p.folder)]
    if on_jobs is not None:
        on_jobs(planned, len(jobs), len(todo))
    _write_config(root, config)
    with Executor(config.executor) as executor:
        for folder in executor.map(prepare, jobs):
            if on_prepared is not None:
                on_prepared(folder)
        demos = sorted({c.demo for c in todo if c.demo and not Path(c.demo).is_file()})
        for _ in executor.map(record_task_demo, demos):
            pass
        for row in executor.map(run_case, todo):
            store.add(row)
            if on_row is not None:
                on_row(row)
    return store.table()


def given_domain(
    domain: str | Path,
    task_name: str,
    out: str | Path,
    *,
    objects: Sequence[int] = (2, 4, 6),
    problems: int = 2,
    limit_s: float = 30.0,
    workers: int = 2,
    on_row: Callable[[ResultRow], None] | None = None,
) -> pl.DataFrame:
    """A domain file (an inference's ``domain.pddl``) on fresh problems of ``task_name``: the
    ``success`` experiment's rows for method ``given``, in ``out``'s results table."""
    from dominfer.logic.pddl_io import read_domain, write_domain
    from dominfer.logic.tasks import task

    parsed = read_domain(domain)  # a domain that does not parse fails here, naming the file
    task(task_name)
    root = Path(out)
    folder = root / "prepared" / "given" / task_name
    folder.mkdir(parents=True, exist_ok=True)
    write_domain(folder / "domain.pddl", parsed)
    omega = [f"predicate:{p}" for p in sorted(parsed.predicate_names)]
    omega += [f"action:{a}" for a in sorted(parsed.action_names)]
    PreparationRecord("given", task_name, omega=tuple(omega), source=str(domain)).write(folder)
    store = ResultStore(root)
    cases = [
        Case("success", "given", task_name, n, fresh_seed(n, i), str(folder), limit_s)
        for n in objects
        for i in range(problems)
    ]
    for row in parallel_map(run_case, cases, ExecutorConfig("local", workers)):
        store.add(row)
        if on_row is not None:
            on_row(row)
    return store.table()


def record_task_demo(path: str) -> str:
    """The search-cost experiment's one demonstration of a task, at ``demos/<task>.mcap``."""
    from dominfer.logic.tasks import task
    from dominfer.rollout.demonstrator import record_demo

    name = Path(path).stem
    record_demo(name, max(3, task(name).min_objects), 0, path)
    return path


def _write_config(root: Path, config: EvalConfig) -> None:
    """``configs.json``: each experiment's config as it last ran, flat (the executor's kind and
    workers, no cluster address), the shape the committed ``results/eval`` has."""
    path = root / "configs.json"
    known = json.loads(path.read_text(encoding="utf-8")) if path.is_file() else {}
    flat: dict[str, Any] = {}
    for name, value in asdict(config).items():
        if name == "executor":
            flat |= {"executor": config.executor.kind, "workers": config.executor.workers}
            flat["ray_address"] = None
        else:
            flat[name] = value.value if isinstance(value, Fidelity) else value
    known[config.experiment] = flat
    atomic_write_text(path, json.dumps(known, indent=2) + "\n")
