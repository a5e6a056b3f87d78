"""Domain labels of a problem by the paper's procedure: remove what the problem does not need.

Start from the task's reference-domain elements — its predicates, and its actions grouped by the
skill they run (``pick`` and ``pick__from_sink`` are the one element ``pick``) — and remove each
element in turn, predicates first, then actions, each in name order. A removal is kept while the
problem still solves in simulation with plan(D, q): the same TAMP check as inference
(:class:`~dominfer.planning.tamp.TampValidator`), with D the reference domain restricted to what
is left. What remains is the problem's minimal domain set ω; its label is 1 for the predicates
and actions of ω and 0 for every other element of the vocabulary.

A problem that the full reference domain does not solve is labelled ``unsolved`` and kept: no
domain solves it, so it has no label vectors. The cost of every label is recorded: TAMP checks,
motion-planner queries issued and answered from the cache, task-planner calls.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Literal

from dominfer.logic.action_names import skill_name
from dominfer.logic.domain import Domain
from dominfer.logic.task_problem import TaskProblem
from dominfer.logic.tasks import task
from dominfer.logic.vocabulary import Vocabulary
from dominfer.planning.execute import TampConfig
from dominfer.planning.tamp import TampValidator, ValidationOutcome

LABEL_METHOD = "greedy-removal/1"

LabelStatus = Literal["labelled", "unsolved"]


@dataclass(frozen=True)
class LabelConfig:
    """How labels are computed."""

    # The TAMP check plan(D, q) (kinematic skills by default, as the domain search runs it).
    tamp: TampConfig = field(default_factory=TampConfig)

    def to_dict(self) -> dict[str, object]:
        """The config as a JSON value, for the manifest and the config hash."""
        t = self.tamp
        return {
            "method": LABEL_METHOD,
            "fidelity": t.fidelity.value,
            "timeout_s": t.timeout_s,
            "max_replans": t.max_replans,
            "replan_after": sorted(f.value for f in t.replan_after),
            "planner_timeout_s": t.planner_timeout_s,
            "seed": t.seed,
        }


@dataclass(frozen=True)
class Label:
    """A problem's minimal domain set and what finding it cost."""

    status: LabelStatus
    predicates: tuple[str, ...]  # ω's predicates, sorted (empty when unsolved)
    actions: tuple[str, ...]  # ω's actions as skills, sorted
    domain_actions: tuple[str, ...]  # the reference actions kept, variants included
    tried: tuple[str, ...]  # the elements in the order their removal was tried
    tamp_checks: int
    queries: int
    cached_queries: int
    task_planner_calls: int
    time_s: float = field(compare=False)
    detail: str = ""  # why a problem is unsolved

    def vectors(self, vocabulary: Vocabulary) -> tuple[list[int], list[int]] | None:
        """(y_p, y_a) in vocabulary order, or None for an unsolved problem."""
        if self.status != "labelled":
            return None
        keep_p, keep_a = set(self.predicates), set(self.actions)
        return (
            [int(n in keep_p) for n in vocabulary.predicate_names],
            [int(n in keep_a) for n in vocabulary.action_names],
        )


def elements(domain: Domain) -> list[tuple[str, str]]:
    """The removable elements of ``domain`` in trial order: ``("predicate", name)`` sorted, then
    ``("action", skill)`` sorted."""
    skills = sorted({skill_name(a) for a in domain.action_names})
    return [("predicate", p) for p in sorted(domain.predicate_names)] + [
        ("action", s) for s in skills
    ]


def restrict(domain: Domain, predicates: set[str], skills: set[str]) -> Domain:
    """``domain`` restricted to ``predicates`` and the actions whose skill is in ``skills``."""
    actions = {a for a in domain.action_names if skill_name(a) in skills}
    return domain.restrict(predicates, actions)


def label_problem(
    problem: TaskProblem,
    vocabulary: Vocabulary,
    config: LabelConfig | None = None,
    domain: Domain | None = None,
) -> Label:
    """The label of ``problem`` (module docstring); ``domain`` defaults to its task's reference."""
    cfg = config or LabelConfig()
    full = domain if domain is not None else task(problem.task).reference_domain()
    started = time.perf_counter()
    checks = queries = cached = calls = 0

    def count(outcome: ValidationOutcome) -> bool:
        nonlocal checks, queries, cached, calls
        checks += 1
        queries += outcome.queries
        cached += outcome.cached_queries
        calls += outcome.task_planner_calls
        return outcome.success

    order = elements(full)
    keep_p = set(full.predicate_names)
    keep_a = {name for kind, name in order if kind == "action"}
    with TampValidator([problem], vocabulary, cfg.tamp) as validator:
        first = validator.validate(full)
        if not count(first):
            return Label(
                "unsolved",
                (),
                (),
                (),
                (),
                checks,
                queries,
                cached,
                calls,
                time.perf_counter() - started,
                first.problems[0].describe(),
            )
        for kind, name in order:
            trial_p = keep_p - {name} if kind == "predicate" else keep_p
            trial_a = keep_a - {name} if kind == "action" else keep_a
            if count(validator.validate(restrict(full, trial_p, trial_a))):
                keep_p, keep_a = trial_p, trial_a
    kept = restrict(full, keep_p, keep_a)
    return Label(
        "labelled",
        tuple(sorted(keep_p)),
        tuple(sorted(keep_a)),
        tuple(sorted(kept.action_names)),
        tuple(f"{kind}:{name}" for kind, name in order),
        checks,
        queries,
        cached,
        calls,
        time.perf_counter() - started,
    )
