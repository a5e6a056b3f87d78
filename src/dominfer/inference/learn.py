"""Action models learned from symbolic trajectories, and their precision and recall.

:func:`learn_from_trajectories` takes a domain's types, predicates and action signatures (any
action bodies it has are ignored) and trajectories whose states are over its predicates, and
learns every action with dominfer's generator,
:func:`~dominfer.inference.operators.learn_operator`, on all the trajectories' steps at once.

What the generator keeps, and why (see :mod:`dominfer.inference.operators` for the rules):

- **positive preconditions**: the lifted atoms over the action's arguments that held before
  *every* instance. A true precondition always survives (recall 1 on noise-free traces); a fact
  that held every time by coincidence survives too until a trajectory shows the action without
  it, which costs precision and makes the learned action apply in fewer states than the true one.
  Static relations that always hold among the arguments (``smaller`` in Towers of Hanoi) are kept
  on purpose: they are what stops the learned action from applying where the true one cannot.
- **add and delete effects**: what changed the same way in every instance. On traces of a STRIPS
  domain these are exactly the true effects that change the state.
- **negative preconditions**: only those the observations support: an add effect was false before
  every instance, so its negation is kept. Atoms that merely never held before the action are not
  negated, because with few demonstrations that would forbid the action in states nobody showed.
  A true negative precondition on an atom the action does not add (``(not (broken ?l))``) is
  therefore not learned; the domain is then more permissive than the true one there.
- instances whose arguments repeat (``stack(a, a)``) are skipped: they cannot be lifted without
  guessing which parameter an object stands for. A negated add effect can then forbid a grounding
  with repeated arguments that the true domain allows: logistics' ``drive-truck(t, l, l, c)``, a
  no-op there, is inapplicable under the learned ``(not (at ?truck ?loc-to))``. Plans never need
  such steps. An action never demonstrated keeps its bare signature (applicable everywhere, no
  effect) and is reported with 0 instances.

:func:`compare` scores a learned domain against a true one, per action and per part
(preconditions, negative preconditions, add and delete effects): precision is the share of learned
literals that are true ones, recall the share of true literals that were learned. Parameters are
matched by position, so the two domains may name them differently.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any

from dominfer.errors import InferenceError, LogicError
from dominfer.inference.operators import OperatorEvidence, Transition, learn_operator
from dominfer.logic.action import Action
from dominfer.logic.atoms import LiftedAtom
from dominfer.logic.domain import Domain
from dominfer.logic.trajectory_file import SymbolicTrajectory

LEARN_REPORT_SCHEMA = "dominfer.learn-report/1"
"""The ``schema`` field of the learning report's JSON."""

PARTS = ("preconditions", "negative_preconditions", "add_effects", "delete_effects")
"""The four literal sets of an action, in the order they are reported."""


@dataclass(frozen=True)
class LearnResult:
    """The learned domain and the evidence behind each of its actions, sorted by name."""

    domain: Domain
    evidence: tuple[OperatorEvidence, ...]
    trajectories: int  # trajectories learned from
    transitions: int  # steps over all trajectories

    def action_evidence(self, name: str) -> OperatorEvidence:
        """The evidence for the action called ``name``."""
        for e in self.evidence:
            if e.action == name:
                return e
        raise InferenceError(f"no evidence for action {name!r}: the domain has no such action")

    @property
    def unseen(self) -> tuple[str, ...]:
        """Actions with no demonstrated instance, which keep their bare signature."""
        return tuple(e.action for e in self.evidence if e.instances == 0)


def learn_from_trajectories(
    domain: Domain,
    trajectories: Sequence[SymbolicTrajectory],
    name: str | None = None,
    negatives: str = "effects",
) -> LearnResult:
    """Learn every action of ``domain`` from ``trajectories``; ``negatives`` picks the rule for
    negative preconditions (:data:`~dominfer.inference.operators.NEGATIVE_RULES`).

    Each trajectory is checked against the domain first (known predicates and actions, arity,
    types); :class:`InferenceError` names the trajectory that does not fit. The learned domain
    has the same name (or ``name``), types and predicates as ``domain``.
    """
    for i, trajectory in enumerate(trajectories):
        try:
            trajectory.check_against(domain)
        except LogicError as exc:
            raise InferenceError(
                f"trajectory {i} does not fit domain {domain.name}: {exc}"
            ) from exc
    steps = [step for t in trajectories for step in t.steps]
    return learn_from_transitions(domain, steps, len(trajectories), name, negatives)


def learn_from_transitions(
    domain: Domain,
    transitions: Sequence[Transition],
    trajectories: int = 1,
    name: str | None = None,
    negatives: str = "effects",
) -> LearnResult:
    """Learn every action of ``domain`` from ``transitions`` (e.g. the steps of an ingested
    :class:`~dominfer.ingest.trajectory.LogicalTrajectory`); ``trajectories`` is only reported.

    Atoms over predicates the domain does not declare are ignored; an action the domain does not
    declare is an :class:`InferenceError`.
    """
    known = domain.action_names
    for step in transitions:
        if step.action.name not in known:
            raise InferenceError(
                f"step {step.action} names action {step.action.name!r}, which domain "
                f"{domain.name} does not declare (known: {', '.join(sorted(known))})"
            )
    predicates = domain.predicate_names
    evidence = tuple(
        learn_operator(action.signature(), transitions, predicates, negatives)
        for action in domain.sorted_actions()
    )
    learned = Domain(
        name or domain.name, domain.types, domain.predicates, (e.learned for e in evidence)
    )
    return LearnResult(learned, evidence, trajectories, len(transitions))


# --- scores ------------------------------------------------------------------------------------


@dataclass(frozen=True)
class PartScore:
    """How one literal set of a learned action compares with the true one."""

    learned: int  # literals learned
    true: int  # literals of the true action
    correct: int  # learned literals that are true ones

    @property
    def precision(self) -> float:
        """Share of learned literals that are true ones (1 when nothing was learned)."""
        return self.correct / self.learned if self.learned else 1.0

    @property
    def recall(self) -> float:
        """Share of true literals that were learned (1 when there are none)."""
        return self.correct / self.true if self.true else 1.0

    def __add__(self, other: PartScore) -> PartScore:
        return PartScore(
            self.learned + other.learned, self.true + other.true, self.correct + other.correct
        )


@dataclass(frozen=True)
class ActionScore:
    """A learned action against the true one: one :class:`PartScore` per literal set, and the
    literals that differ (as ``part: literal`` strings over the true parameter names)."""

    action: str
    preconditions: PartScore
    negative_preconditions: PartScore
    add_effects: PartScore
    delete_effects: PartScore
    extra: tuple[str, ...]  # learned, not true
    missing: tuple[str, ...]  # true, not learned

    def part(self, name: str) -> PartScore:
        """The score of the literal set called ``name`` (one of :data:`PARTS`)."""
        if name not in PARTS:
            raise InferenceError(f"unknown part {name!r} (known: {', '.join(PARTS)})")
        score: PartScore = getattr(self, name)
        return score

    @property
    def precondition(self) -> PartScore:
        """Positive and negative preconditions together."""
        return self.preconditions + self.negative_preconditions

    @property
    def effect(self) -> PartScore:
        """Add and delete effects together."""
        return self.add_effects + self.delete_effects


def compare(learned: Domain, truth: Domain) -> tuple[ActionScore, ...]:
    """Score every action of ``truth`` against the action of the same name in ``learned``,
    sorted by name. Both must declare the same actions with the same arities."""
    if learned.action_names != truth.action_names:
        raise InferenceError(
            f"the learned domain's actions {sorted(learned.action_names)} are not the true "
            f"domain's {sorted(truth.action_names)}"
        )
    return tuple(_score(learned.action(a.name), a) for a in truth.sorted_actions())


def _score(learned: Action, truth: Action) -> ActionScore:
    if learned.arity != truth.arity:
        raise InferenceError(
            f"action {truth.name} has {learned.arity} parameters in the learned domain and "
            f"{truth.arity} in the true one"
        )
    rename = {p.name: q.name for p, q in zip(learned.parameters, truth.parameters, strict=True)}
    scores: dict[str, PartScore] = {}
    extra: list[str] = []
    missing: list[str] = []
    for part in PARTS:
        got = {_rename(x, rename) for x in getattr(learned, part)}
        want: frozenset[LiftedAtom] = getattr(truth, part)
        scores[part] = PartScore(len(got), len(want), len(got & want))
        extra += [f"{part}: {x}" for x in sorted(got - want)]
        missing += [f"{part}: {x}" for x in sorted(want - got)]
    return ActionScore(
        truth.name,
        scores["preconditions"],
        scores["negative_preconditions"],
        scores["add_effects"],
        scores["delete_effects"],
        tuple(extra),
        tuple(missing),
    )


def _rename(atom: LiftedAtom, rename: dict[str, str]) -> LiftedAtom:
    return LiftedAtom(atom.predicate, tuple(rename[v] for v in atom.variables))


# --- the report --------------------------------------------------------------------------------


def _literals(atoms: Iterable[LiftedAtom]) -> list[str]:
    return [a.to_pddl() for a in sorted(atoms)]


def learn_report(
    result: LearnResult,
    sources: Sequence[str] = (),
    scores: Sequence[ActionScore] = (),
) -> dict[str, Any]:
    """The JSON value of the learning report: per action, the instances seen and skipped and the
    literals kept (as PDDL); with ``scores`` (from :func:`compare`), precision and recall."""
    by_name = {s.action: s for s in scores}
    actions: dict[str, Any] = {}
    for e in result.evidence:
        entry: dict[str, Any] = {
            "parameters": [str(p) for p in e.learned.parameters],
            "instances": e.instances,
            "skipped_repeated_arguments": e.skipped,
        }
        for part in PARTS:
            entry[part] = _literals(getattr(e.learned, part))
        score = by_name.get(e.action)
        if score is not None:
            entry["score"] = {
                part: {
                    "precision": score.part(part).precision,
                    "recall": score.part(part).recall,
                }
                for part in PARTS
            } | {"extra": list(score.extra), "missing": list(score.missing)}
        actions[e.action] = entry
    return {
        "schema": LEARN_REPORT_SCHEMA,
        "domain": result.domain.name,
        "trajectories": result.trajectories,
        "sources": list(sources),
        "transitions": result.transitions,
        "actions": actions,
    }
