"""The cases of the evaluation and how one is run, in a worker process.

Two kinds of job run in parallel: a :class:`Preparation` gets a method ready for a task (records
the one demonstration and infers a domain from it, or trains a policy) and leaves what it made in
its folder; a :class:`Case` then solves one fresh problem with it, or (``search-cost``) runs one
search. Both are plain frozen data, so they pickle to a process pool or a Ray cluster, and both
write nothing but their own folder: a killed run leaves no half-made preparation behind
(``prepared.json`` is written last).
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from dominfer.atomic import atomic_write_text
from dominfer.errors import DominferError, EvalError
from dominfer.eval.results import ResultRow, case_key

if TYPE_CHECKING:
    from dominfer.sim.world import Fidelity

DONE = "prepared.json"
DEMO_OBJECTS = 3  # objects of the one demonstration per task (as in the paper's set-up)


@dataclass(frozen=True)
class Method:
    """A way to solve a task's problems, as the evaluation compares them."""

    name: str
    kind: str  # "domain": infer a domain and plan with it; "policy": a BC policy; "given"
    prior: str = "uniform"  # domain methods: the prior of the search
    search: str = "ours"
    policy: str = ""  # policy methods: "logical", "continuous" or "hybrid"


METHODS: dict[str, Method] = {
    m.name: m
    for m in (
        Method("ours-gat", "domain", prior="gat"),
        Method("ours-uniform", "domain", prior="uniform"),
        Method("ours-oracle", "domain", prior="oracle"),
        Method("bc-logical", "policy", policy="logical"),
        Method("bc-continuous", "policy", policy="continuous"),
        Method("bc-hybrid", "policy", policy="hybrid"),
        Method("given", "given"),  # a domain given as a file (see eval.experiments.given_domain)
    )
}


def method(name: str) -> Method:
    """The method called ``name``."""
    try:
        return METHODS[name]
    except KeyError:
        raise EvalError(
            f"unknown method {name!r}", hint=f"known: {', '.join(sorted(METHODS))}"
        ) from None


@dataclass(frozen=True)
class Preparation:
    """Get ``method`` ready for ``task``: its artefacts go into ``folder``."""

    method: str
    task: str
    folder: str
    validation: int = 3  # |Q_v| of the inference
    seed: int = 0  # the demonstration's and the search's seed
    fidelity: str = "kinematic"
    dataset: str = ""  # policy methods: the training dataset, ``ROOT:NAME@VERSION``


@dataclass(frozen=True)
class Case:
    """One row of the results table to compute."""

    experiment: str
    method: str
    task: str
    objects: int
    seed: int
    prepared: str = ""  # the preparation's folder ("" for a search-cost case)
    limit_s: float = 30.0  # the paper's limit per problem
    fidelity: str = "kinematic"
    validation: int = 3
    demo: str = ""  # search-cost: the demonstration log
    prior: str = "uniform"  # search-cost: the prior of every method's search

    @property
    def key(self) -> str:
        """The row's key."""
        return case_key(self.experiment, self.method, self.task, self.objects, self.seed)


def fresh_seed(objects: int, index: int) -> int:
    """Seeds of fresh problems: away from the demonstrations' (0…) and Q_v's (1000…)."""
    return 7000 + 100 * objects + index


def is_prepared(folder: str | Path) -> bool:
    """Whether a preparation finished in ``folder``."""
    return (Path(folder) / DONE).is_file()


def prepare(job: Preparation) -> str:
    """Run a preparation (in a worker); returns its folder. Errors are kept in ``prepared.json``
    (the method then fails its cases with that reason) rather than raised."""
    from dominfer.sim.world import Fidelity

    folder = Path(job.folder)
    folder.mkdir(parents=True, exist_ok=True)
    started = time.perf_counter()
    info: dict[str, object] = {"method": job.method, "task": job.task}
    try:
        chosen = method(job.method)
        if chosen.kind == "domain":
            info |= _infer(job, chosen, folder, Fidelity(job.fidelity))
        elif chosen.kind == "given":
            raise EvalError("a given domain is copied in, not prepared", file=folder)
        else:
            info |= _train_policy(job, chosen, folder)
        info["error"] = ""
    except DominferError as exc:
        info["error"] = str(exc)
    info["time_s"] = round(time.perf_counter() - started, 3)
    atomic_write_text(folder / DONE, json.dumps(info, indent=2) + "\n")
    return str(folder)


def _infer(job: Preparation, chosen: Method, folder: Path, mode: Fidelity) -> dict[str, object]:
    from dominfer.inference.pipeline import InferConfig, infer
    from dominfer.planning.execute import TampConfig
    from dominfer.rollout.demonstrator import DemoConfig, record_demo
    from dominfer.sim.tasks import task as find_task

    n = max(DEMO_OBJECTS, find_task(job.task).min_objects)
    demo = record_demo(job.task, n, job.seed, folder / "demo.mcap", DemoConfig(fidelity=mode))
    config = InferConfig(
        search=chosen.search,
        prior=chosen.prior,
        validation=job.validation,
        objects=(n,),
        seed=job.seed,
        tamp=TampConfig(fidelity=mode),
    )
    result = infer([demo.path], config)
    result.write(folder)
    totals = result.report.totals
    return {
        "success": result.success,
        "omega": list(result.report.omega),
        "candidates": totals.candidates,
        "queries": totals.queries,
        "requested": totals.requested_queries,
        "search_s": totals.time_s,
    }


def _train_policy(job: Preparation, chosen: Method, folder: Path) -> dict[str, object]:
    from dominfer.models.bc import BCTrainConfig, Variant, save_policy, train_bc

    if not job.dataset:
        raise EvalError(
            f"{chosen.name} trains on a dataset's demonstrations",
            hint="give --dataset ROOT:NAME@VERSION (see dominfer dataset generate)",
        )
    root, _, ref = job.dataset.rpartition(":")
    _one_torch_thread()
    trained = train_bc(
        root or "datasets", ref, BCTrainConfig(job.task, variant=Variant(chosen.policy))
    )
    summary: dict[str, object] = {
        "dataset": trained.dataset,
        "train_pairs": trained.train_pairs,
        "train_accuracy": trained.train_accuracy,
        "validation_accuracy": trained.validation_accuracy,
        "epochs": trained.epochs,
        "train_s": round(trained.time_s, 3),
    }
    save_policy(trained.policy, folder / "policy", training=summary)
    return summary


def _one_torch_thread() -> None:
    """Torch in a worker uses one thread: the pool already runs one case per core, and the
    policy graphs are too small to split (two threads per worker were many times slower)."""
    import torch

    torch.set_num_threads(1)


def run_case(case: Case) -> ResultRow:
    """Compute one row (in a worker)."""
    started = time.perf_counter()
    try:
        if case.experiment == "search-cost":
            return _search_case(case, started)
        info = json.loads((Path(case.prepared) / DONE).read_text(encoding="utf-8"))
        if info.get("error"):
            return _row(case, started, reason="preparation failed", detail=str(info["error"]))
        chosen = method(str(info["method"]))  # a case's name may add to it: ours-uniform-qv1
        if chosen.kind in ("domain", "given"):
            return _domain_case(case, info, started)
        return _policy_case(case, started)
    except DominferError as exc:
        return _row(case, started, reason="error", detail=str(exc))


def _row(case: Case, started: float, **measured: Any) -> ResultRow:
    """The row of ``case``: its identity, the time since ``started`` and what was measured."""
    values: dict[str, Any] = {
        "success": False, "queries": 0, "requested": 0, "plan_length": 0, "reason": "",
        "validation": case.validation, **measured,
    }  # fmt: skip
    values["detail"] = str(values.get("detail", ""))[:500]
    return ResultRow(
        case.experiment,
        case.method,
        case.task,
        case.objects,
        case.seed,
        time_s=round(time.perf_counter() - started, 3),
        **values,
    )


def _domain_case(case: Case, info: dict[str, object], started: float) -> ResultRow:
    from dominfer.logic.pddl_io import read_domain
    from dominfer.logic.vocabulary import Vocabulary
    from dominfer.planning.execute import TampConfig
    from dominfer.planning.tamp import TampValidator
    from dominfer.sim.tasks import sample_problem
    from dominfer.sim.world import Fidelity

    domain = read_domain(Path(case.prepared) / "domain.pddl")
    problem = sample_problem(case.task, case.objects, case.seed)
    config = TampConfig(fidelity=Fidelity(case.fidelity), timeout_s=case.limit_s)
    with TampValidator([problem], Vocabulary.default(), config) as validator:
        (outcome,) = validator.validate(domain).problems
    omega = info.get("omega")
    return _row(
        case,
        started,
        success=outcome.success,
        queries=outcome.queries,
        requested=outcome.queries + outcome.cached_queries,
        plan_length=len(outcome.plan),
        reason=str(outcome.reason),
        detail=outcome.detail,
        omega_size=len(omega) if isinstance(omega, list) else 0,
    )


def _policy_case(case: Case, started: float) -> ResultRow:
    from dominfer.models.bc import RunConfig, load_policy, run_policy
    from dominfer.sim.tasks import sample_problem
    from dominfer.sim.world import Fidelity

    _one_torch_thread()
    policy = load_policy(Path(case.prepared) / "policy", task=case.task)
    problem = sample_problem(case.task, case.objects, case.seed)
    config = RunConfig(fidelity=Fidelity(case.fidelity), timeout_s=case.limit_s)
    run = run_policy(policy, problem, config)
    return _row(
        case,
        started,
        success=run.success,
        queries=run.skills,
        requested=run.skills,
        plan_length=len(run.executed),
        reason=str(run.reason),
        detail=run.detail,
        validation=0,
    )


def _search_case(case: Case, started: float) -> ResultRow:
    from dominfer.inference.pipeline import InferConfig, infer
    from dominfer.planning.execute import TampConfig
    from dominfer.sim.world import Fidelity

    config = InferConfig(
        search=case.method,
        prior=case.prior,
        validation=case.validation,
        objects=(case.objects,),
        seed=case.seed,
        tamp=TampConfig(fidelity=Fidelity(case.fidelity)),
    )
    result = infer([case.demo], config)
    totals = result.report.totals
    return _row(
        case,
        started,
        success=result.success,
        queries=totals.queries,
        requested=totals.requested_queries,
        reason="solved" if result.success else "no domain solved Q_v",
        detail=" ".join(result.report.omega),
        candidates=totals.candidates,
        omega_size=len(result.report.omega),
    )
