"""The cases of the evaluation and how one is run, in a worker process.

Two kinds of job run in parallel: a :class:`Preparation` gets a method ready for a task (records
the one demonstration and infers a domain from it, or trains a policy) and leaves what it made in
its folder; a :class:`Case` then solves one fresh problem with it, or (``search-cost``) runs one
search. Both are plain frozen data, so they pickle to a process pool or a Ray cluster, and both
write nothing but their own folder: a killed run leaves no half-made preparation behind
(``prepared.json``, :class:`~dominfer.eval.prepared.PreparationRecord`, is written last).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from dominfer.errors import DominferError, EvalError
from dominfer.eval.prepared import (
    InferenceSummary,
    PreparationRecord,
    TrainingSummary,
)
from dominfer.eval.results import ResultRow, case_key
from dominfer.sim.fidelity import Fidelity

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
    fidelity: Fidelity = Fidelity.KINEMATIC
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
    fidelity: Fidelity = Fidelity.KINEMATIC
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


def prepare(job: Preparation) -> str:
    """Run a preparation (in a worker); returns its folder. Errors are kept in ``prepared.json``
    (the method then fails its cases with that reason) rather than raised."""
    folder = Path(job.folder)
    folder.mkdir(parents=True, exist_ok=True)
    started = time.perf_counter()
    record = PreparationRecord(job.method, job.task)
    try:
        chosen = method(job.method)
        if chosen.kind == "domain":
            omega, inference = _infer(job, chosen, folder)
            record = replace(record, omega=omega, inference=inference)
        elif chosen.kind == "given":
            raise EvalError("a given domain is copied in, not prepared", file=folder)
        else:
            record = replace(record, training=_train_policy(job, chosen, folder))
    except DominferError as exc:
        record = replace(record, error=str(exc))
    replace(record, time_s=round(time.perf_counter() - started, 3)).write(folder)
    return str(folder)


def _infer(
    job: Preparation, chosen: Method, folder: Path
) -> tuple[tuple[str, ...], InferenceSummary]:
    from dominfer.inference.pipeline import InferConfig, infer
    from dominfer.logic.tasks import task as find_task
    from dominfer.planning.execute import TampConfig
    from dominfer.rollout.demonstrator import DemoConfig, record_demo

    n = max(DEMO_OBJECTS, find_task(job.task).min_objects)
    mode = job.fidelity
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
    summary = InferenceSummary(
        result.success, totals.candidates, totals.queries, totals.requested_queries, totals.time_s
    )
    return tuple(result.report.omega), summary


def _train_policy(job: Preparation, chosen: Method, folder: Path) -> TrainingSummary:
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
    summary = TrainingSummary(
        str(trained.dataset),
        trained.train_pairs,
        trained.train_accuracy,
        trained.validation_accuracy,
        trained.epochs,
        round(trained.time_s, 3),
    )
    save_policy(
        trained.policy, folder / "policy", training=summary.to_dict(), dataset=trained.dataset
    )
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
        prepared = PreparationRecord.read(case.prepared)
        if prepared.error:
            return _row(case, started, reason="preparation failed", detail=prepared.error)
        chosen = method(prepared.method)  # a case's name may add to it: ours-uniform-qv1
        if chosen.kind in ("domain", "given"):
            return _domain_case(case, prepared, started)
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


def _domain_case(case: Case, prepared: PreparationRecord, started: float) -> ResultRow:
    from dominfer.logic.pddl_io import read_domain
    from dominfer.logic.tasks import sample_problem
    from dominfer.logic.vocabulary import Vocabulary
    from dominfer.planning.execute import TampConfig
    from dominfer.planning.tamp import TampValidator

    domain = read_domain(Path(case.prepared) / "domain.pddl")
    problem = sample_problem(case.task, case.objects, case.seed)
    config = TampConfig(fidelity=case.fidelity, timeout_s=case.limit_s)
    with TampValidator([problem], Vocabulary.default(), config) as validator:
        (outcome,) = validator.validate(domain).problems
    return _row(
        case,
        started,
        success=outcome.success,
        queries=outcome.queries,
        requested=outcome.queries + outcome.cached_queries,
        plan_length=len(outcome.plan),
        reason=str(outcome.reason),
        detail=outcome.detail,
        omega_size=len(prepared.omega),
    )


def _policy_case(case: Case, started: float) -> ResultRow:
    from dominfer.logic.tasks import sample_problem
    from dominfer.models.bc import load_policy
    from dominfer.rollout.policy_run import RunConfig, run_policy

    _one_torch_thread()
    policy = load_policy(Path(case.prepared) / "policy", task=case.task)
    problem = sample_problem(case.task, case.objects, case.seed)
    config = RunConfig(fidelity=case.fidelity, timeout_s=case.limit_s)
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

    config = InferConfig(
        search=case.method,
        prior=case.prior,
        validation=case.validation,
        objects=(case.objects,),
        seed=case.seed,
        tamp=TampConfig(fidelity=case.fidelity),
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
