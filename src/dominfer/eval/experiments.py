"""The paper's experiments: planning success, search cost and the size of Q_v.

``run_eval(EvalConfig, out)`` lays out the cases of one experiment, runs the preparations and
then the cases in parallel (skipping every case ``out`` already holds), and returns the results
table. The presets: ``quick`` finishes within minutes on 2 cores; ``paper`` is the full protocol
(10 fresh problems per object count 2…9 per basic task, 3…9 for the composed tasks).
"""

from __future__ import annotations

import json
from collections.abc import Callable, Iterator, Sequence
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import TypeVar

import polars as pl

from dominfer.atomic import atomic_write_text
from dominfer.errors import EvalError
from dominfer.eval.cases import (
    DONE,
    METHODS,
    Case,
    Preparation,
    fresh_seed,
    is_prepared,
    method,
    prepare,
    run_case,
)
from dominfer.eval.executor import EXECUTORS, parallel_map
from dominfer.eval.results import ResultRow, ResultStore
from dominfer.sim.tasks import MAX_OBJECTS

T = TypeVar("T")
R = TypeVar("R")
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
    fidelity: str = "kinematic"
    dataset: str = ""  # the behaviour-cloning policies' training set, ROOT:NAME@VERSION
    executor: str = "process"
    workers: int = 2
    ray_address: str | None = None
    composed_from: int = 3  # composed tasks are evaluated from this many objects up

    def __post_init__(self) -> None:
        if self.experiment not in EXPERIMENTS:
            raise EvalError(
                f"unknown experiment {self.experiment!r}", hint=f"known: {', '.join(EXPERIMENTS)}"
            )
        if self.executor not in EXECUTORS:
            raise EvalError(
                f"unknown executor {self.executor!r}", hint=f"known: {', '.join(EXECUTORS)}"
            )
        from dominfer.sim.tasks import task

        for name in self.tasks:
            task(name)  # raises, listing the known tasks
        known = SEARCH_METHODS if self.experiment == "search-cost" else tuple(METHODS)
        for name in self.methods:
            if name not in known:
                raise EvalError(f"unknown method {name!r}", hint=f"known: {', '.join(known)}")
        if not self.tasks or not self.methods or self.problems < 1 or self.workers < 1:
            raise EvalError("need at least one task, one method, one problem and one worker")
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
class Plan:
    """The jobs of one experiment: preparations first, then the cases."""

    preparations: tuple[Preparation, ...]
    cases: tuple[Case, ...]
    skipped: tuple[str, ...] = field(default=())  # (method, task) pairs left out, and why


def plan_eval(config: EvalConfig, out: str | Path) -> Plan:
    """Every preparation and case of ``config``, with their folders under ``out``."""
    from dominfer.sim.tasks import task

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
    return Plan(tuple(preparations.values()), tuple(cases), tuple(skipped))


def run_eval(
    config: EvalConfig,
    out: str | Path,
    *,
    on_prepared: Callable[[str], None] | None = None,
    on_row: Callable[[ResultRow], None] | None = None,
    on_plan: Callable[[Plan, int, int], None] | None = None,
) -> pl.DataFrame:
    """Run ``config``'s experiment into ``out``; cases ``out`` already holds are not rerun.
    Returns the whole results table of ``out`` (``results.parquet``). ``on_plan`` hears the
    plan and how many preparations and cases are left to run."""
    root = Path(out)
    root.mkdir(parents=True, exist_ok=True)
    store = ResultStore(root)
    plan = plan_eval(config, root)
    done = store.done()
    todo = [c for c in plan.cases if c.key not in done]
    needed = {c.prepared for c in todo if c.prepared}
    jobs = [p for p in plan.preparations if p.folder in needed and not is_prepared(p.folder)]
    if on_plan is not None:
        on_plan(plan, len(jobs), len(todo))
    _write_config(root, config)
    for folder in _run(prepare, jobs, config):
        if on_prepared is not None:
            on_prepared(folder)
    demos = sorted({c.demo for c in todo if c.demo and not Path(c.demo).is_file()})
    for _ in _run(record_task_demo, demos, config):
        pass
    for row in _run(run_case, todo, config):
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
    from dominfer.sim.tasks import task

    parsed = read_domain(domain)  # a domain that does not parse fails here, naming the file
    task(task_name)
    root = Path(out)
    folder = root / "prepared" / "given" / task_name
    folder.mkdir(parents=True, exist_ok=True)
    write_domain(folder / "domain.pddl", parsed)
    omega = [f"predicate:{p}" for p in sorted(parsed.predicate_names)]
    omega += [f"action:{a}" for a in sorted(parsed.action_names)]
    info = {"method": "given", "task": task_name, "source": str(domain), "omega": omega}
    atomic_write_text(folder / DONE, json.dumps({**info, "error": ""}, indent=2) + "\n")
    store = ResultStore(root)
    cases = [
        Case("success", "given", task_name, n, fresh_seed(n, i), str(folder), limit_s)
        for n in objects
        for i in range(problems)
    ]
    config = EvalConfig("success", (task_name,), ("given",), workers=workers)
    for row in _run(run_case, cases, config):
        store.add(row)
        if on_row is not None:
            on_row(row)
    return store.table()


def record_task_demo(path: str) -> str:
    """The search-cost experiment's one demonstration of a task, at ``demos/<task>.mcap``."""
    from dominfer.rollout.demonstrator import record_demo
    from dominfer.sim.tasks import task

    name = Path(path).stem
    record_demo(name, max(3, task(name).min_objects), 0, path)
    return path


def _run(fn: Callable[[T], R], items: Sequence[T], config: EvalConfig) -> Iterator[R]:
    return parallel_map(
        fn, items, executor=config.executor, workers=config.workers, ray_address=config.ray_address
    )


def _write_config(root: Path, config: EvalConfig) -> None:
    path = root / "configs.json"
    known = json.loads(path.read_text(encoding="utf-8")) if path.is_file() else {}
    known[config.experiment] = asdict(replace(config, ray_address=None))
    atomic_write_text(path, json.dumps(known, indent=2) + "\n")
