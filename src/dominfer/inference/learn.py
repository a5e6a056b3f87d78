"""Action models learned from symbolic trajectories, and their precision and recall.

:func:`learn_from_trajectories` takes a domain's types, predicates and action signatures (any
action bodies it has are ignored) and trajectories whose states are over its predicates, and
learns every action with dominfer's generator,
:func:`~dominfer.inference.operators.learn_operator`, on all the trajectories' steps at once,
with the trajectories' states as the observations that decide which literals are needed.

What the generator keeps, and why (see :mod:`dominfer.inference.operators` for the rules):

- **positive preconditions**: the lifted atoms over the action's arguments that held before
  every instance (or a share of them, :class:`~dominfer.inference.operators.LearnConfig`), less
  the coincidental ones: a literal the action does not delete is kept when it is true of every
  object, or when the observed states show it matters (states where the rest of the precondition
  held without it, and the action was never taken there). A true precondition always survives
  the intersection; a fact implied by the rest (Hanoi's ``smaller ?from ?disc``) or that held by
  luck in few states goes. Static relations that the traces show to matter (``smaller ?to
  ?disc``) are kept: they stop the learned action where the true one cannot apply.
- **add and delete effects**: read as STRIPS effects, what changed that way at some instance and
  never contradicted one (an add effect false after an instance, a delete effect true after).
  On traces of a STRIPS domain these are exactly the true effects that change the state.
- **negative preconditions** (``"needed"``): ``not p`` where the rest of the precondition does not
  already rule p out in every observed state: no ``(not (holding ?x))`` beside ``(handempty)``,
  but lights' ``(not (broken ?l))``, which nothing else implies.
- instances whose arguments repeat (``stack(a, a)``) are skipped: they cannot be lifted without
  guessing which parameter an object stands for. An action never demonstrated keeps its bare
  signature (applicable everywhere, no effect) and is reported with 0 instances.

**Partial observations.** Trajectories read with ``observability="partial"``
(:mod:`dominfer.logic.trajectory_file`) carry the atoms of each state that were not observed.
The literals their neighbours decide are filled in by inertia first
(:mod:`dominfer.inference.completion`); what stays unknown neither confirms nor refutes a
literal: a precondition is kept when some instance saw it and none refuted it, an effect when
some instance saw the change and none contradicted it. A kept literal that every instance
observed is certain; one that some instance did not observe is uncertain, and the report lists
those apart (:attr:`~dominfer.inference.operators.LiteralSupport.certain`).

:func:`compare` scores a learned domain against a true one, per action and per part (positive and
negative preconditions, add and delete effects), as action-model learners are compared: precision
is the share of learned literals that are true ones, recall the share of true literals that were
learned, averaged over the actions. Parameters are matched by position, so the two domains may
name them differently. An action that was never demonstrated is listed, not scored.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from typing import Any

from dominfer.errors import InferenceError, LogicError
from dominfer.inference.completion import complete
from dominfer.inference.necessity import Observations, slot_fits, typed_fits
from dominfer.inference.operators import (
    PARTS,
    LearnConfig,
    OperatorEvidence,
    Transition,
    learn_operator,
)
from dominfer.logic.action import Action
from dominfer.logic.atoms import LiftedAtom
from dominfer.logic.domain import Domain
from dominfer.logic.trajectory_file import SymbolicTrajectory

__all__ = [
    "LEARN_REPORT_SCHEMA",
    "PARTS",
    "ActionScore",
    "DomainScore",
    "LearnResult",
    "PartAverage",
    "PartScore",
    "compare",
    "learn_from_trajectories",
    "learn_from_transitions",
    "learn_report",
    "learn_summary",
    "score_text",
]

LEARN_REPORT_SCHEMA = "dominfer.learn-report/3"
"""The ``schema`` field of the learning report's JSON."""


@dataclass(frozen=True)
class LearnResult:
    """The learned domain and the evidence behind each of its actions, sorted by name."""

    domain: Domain
    evidence: tuple[OperatorEvidence, ...]
    trajectories: int  # trajectories learned from
    transitions: int  # steps over all trajectories
    config: LearnConfig = field(default_factory=LearnConfig)  # how it was learned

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
    config: LearnConfig | None = None,
) -> LearnResult:
    """Learn every action of ``domain`` from ``trajectories`` as ``config`` says (the defaults of
    :class:`~dominfer.inference.operators.LearnConfig` when not given).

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
    config = config or LearnConfig()
    types = {o.name: o.type for t in trajectories for o in t.objects}
    episodes: list[Sequence[Transition]] = [t.steps for t in trajectories]
    if config.inertia:
        episodes = complete(episodes)
    observations = Observations.from_steps(
        [(t.objects, steps) for t, steps in zip(trajectories, episodes, strict=True)],
        typed_fits(types, domain.types),
    )
    steps = [step for episode in episodes for step in episode]
    return _learn(domain, steps, len(trajectories), name, config, observations)


def learn_from_transitions(
    domain: Domain,
    transitions: Sequence[Transition],
    trajectories: int = 1,
    name: str | None = None,
    config: LearnConfig | None = None,
) -> LearnResult:
    """Learn every action of ``domain`` from ``transitions`` (e.g. the steps of an ingested
    :class:`~dominfer.ingest.atoms.trajectory.LogicalTrajectory`); ``trajectories`` is only
    reported.
    Objects are typed by the predicate and action slots they fill.

    Atoms over predicates the domain does not declare are ignored; an action the domain does not
    declare is an :class:`InferenceError`.
    """
    config = config or LearnConfig()
    if config.inertia:
        (transitions,) = complete([transitions])
    fits = slot_fits(
        transitions,
        {p.name: p.types for p in domain.predicates},
        {a.name: tuple(p.type for p in a.parameters) for a in domain.actions},
        domain.types,
    )
    observations = Observations.from_steps([(None, transitions)], fits)
    return _learn(domain, transitions, trajectories, name, config, observations)


def _learn(
    domain: Domain,
    transitions: Sequence[Transition],
    trajectories: int,
    name: str | None,
    config: LearnConfig | None,
    observations: Observations,
) -> LearnResult:
    known = domain.action_names
    for step in transitions:
        if step.action.name not in known:
            raise InferenceError(
                f"step {step.action} names action {step.action.name!r}, which domain "
                f"{domain.name} does not declare (known: {', '.join(sorted(known))})"
            )
    config = config or LearnConfig()
    predicates = domain.predicate_names
    evidence = tuple(
        learn_operator(action.signature(), transitions, predicates, config, observations)
        for action in domain.sorted_actions()
    )
    learned = Domain(
        name or domain.name, domain.types, domain.predicates, (e.learned for e in evidence)
    )
    return LearnResult(learned, evidence, trajectories, len(transitions), config)


# --- scores ------------------------------------------------------------------------------------


@dataclass(frozen=True)
class PartScore:
    """How one literal set of a learned action compares with the true one: the raw counts."""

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
    def precision(self) -> float:
        """The precision of the four parts, averaged."""
        return sum(self.part(p).precision for p in PARTS) / len(PARTS)

    @property
    def recall(self) -> float:
        """The recall of the four parts, averaged."""
        return sum(self.part(p).recall for p in PARTS) / len(PARTS)

    @property
    def precondition(self) -> PartScore:
        """Positive and negative preconditions together."""
        return self.preconditions + self.negative_preconditions

    @property
    def effect(self) -> PartScore:
        """Add and delete effects together."""
        return self.add_effects + self.delete_effects


@dataclass(frozen=True)
class PartAverage:
    """One part over the scored actions: precision and recall averaged per action, and the raw
    counts summed (NaN averages when no action was scored)."""

    precision: float
    recall: float
    counts: PartScore


@dataclass(frozen=True)
class DomainScore:
    """A learned domain against the true one: the scored actions, sorted by name, and the actions
    never demonstrated, which are listed instead of being scored as empty."""

    actions: tuple[ActionScore, ...]
    unobserved: tuple[str, ...] = ()

    def action(self, name: str) -> ActionScore:
        """The score of the action called ``name``."""
        for score in self.actions:
            if score.action == name:
                return score
        why = "was never demonstrated" if name in self.unobserved else "is not in the domain"
        raise InferenceError(f"action {name!r} {why}: it has no score")

    def part(self, name: str) -> PartAverage:
        """The literal set called ``name`` (one of :data:`PARTS`) over every scored action."""
        scores = [a.part(name) for a in self.actions]
        total = sum(scores, PartScore(0, 0, 0))
        if not scores:
            return PartAverage(math.nan, math.nan, total)
        return PartAverage(
            sum(s.precision for s in scores) / len(scores),
            sum(s.recall for s in scores) / len(scores),
            total,
        )

    @property
    def precision(self) -> float:
        """The four parts' average precisions, averaged."""
        return sum(self.part(p).precision for p in PARTS) / len(PARTS)

    @property
    def recall(self) -> float:
        """The four parts' average recalls, averaged."""
        return sum(self.part(p).recall for p in PARTS) / len(PARTS)


def compare(learned: Domain, truth: Domain, unobserved: Iterable[str] = ()) -> DomainScore:
    """Score every action of ``truth`` against the action of the same name in ``learned``, except
    those named in ``unobserved`` (e.g. :attr:`LearnResult.unseen`). Both domains must declare the
    same actions with the same arities."""
    if learned.action_names != truth.action_names:
        raise InferenceError(
            f"the learned domain's actions {sorted(learned.action_names)} are not the true "
            f"domain's {sorted(truth.action_names)}"
        )
    skip = frozenset(unobserved)
    unknown = skip - truth.action_names
    if unknown:
        raise InferenceError(f"unobserved actions {sorted(unknown)} are not in the domain")
    scores = tuple(
        _score(learned.action(a.name), a) for a in truth.sorted_actions() if a.name not in skip
    )
    return DomainScore(scores, tuple(sorted(skip)))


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


def _number(x: float) -> float | None:
    return None if math.isnan(x) else x


def _part_json(score: PartScore) -> dict[str, Any]:
    return {
        "precision": score.precision,
        "recall": score.recall,
        "learned": score.learned,
        "true": score.true,
        "correct": score.correct,
    }


def learn_report(
    result: LearnResult,
    sources: Sequence[str] = (),
    score: DomainScore | None = None,
) -> dict[str, Any]:
    """The JSON value of the learning report: the configuration; per action, the instances seen
    and skipped, the literals kept (as PDDL) with the instances that support each and, for the
    uncertain ones, the instances that did not observe them, and what the observed states
    pruned; with ``score`` (from :func:`compare`), precision and recall per action
    and part with the raw counts, their averages, and the actions left unscored."""
    config = result.config
    actions: dict[str, Any] = {}
    for e in result.evidence:
        entry: dict[str, Any] = {
            "parameters": [str(p) for p in e.learned.parameters],
            "instances": e.instances,
            "skipped_repeated_arguments": e.skipped,
        }
        for part in PARTS:
            entry[part] = _literals(getattr(e.learned, part))
        entry["support"] = {
            part: {s.atom.to_pddl(): s.held for s in e.support if s.part == part} for part in PARTS
        }
        # the kept literals that some instance did not observe, with how many did not
        entry["uncertain"] = {
            part: {s.atom.to_pddl(): s.unknown for s in e.support if s.part == part and s.unknown}
            for part in PARTS
        }
        entry["redundant"] = {
            "preconditions": _literals(e.redundant),
            "negative_preconditions": _literals(e.redundant_negative),
        }
        if score is not None and e.action not in score.unobserved:
            s = score.action(e.action)
            entry["score"] = {part: _part_json(s.part(part)) for part in PARTS} | {
                "precision": s.precision,
                "recall": s.recall,
                "extra": list(s.extra),
                "missing": list(s.missing),
            }
        actions[e.action] = entry
    value: dict[str, Any] = {
        "schema": LEARN_REPORT_SCHEMA,
        "domain": result.domain.name,
        "trajectories": result.trajectories,
        "sources": list(sources),
        "transitions": result.transitions,
        "config": {
            "negatives": config.negatives,
            "support": config.support,
            "tolerant_from": config.tolerant_from,
            "significance": config.significance,
            "drop_implied": config.drop_implied,
            "chances": config.chances,
            "inertia": config.inertia,
        },
        "actions": actions,
    }
    if score is not None:
        value["score"] = {
            part: {
                "precision": _number(score.part(part).precision),
                "recall": _number(score.part(part).recall),
                "learned": score.part(part).counts.learned,
                "true": score.part(part).counts.true,
                "correct": score.part(part).counts.correct,
            }
            for part in PARTS
        } | {
            "precision": _number(score.precision),
            "recall": _number(score.recall),
            "unobserved": list(score.unobserved),
        }
    return value


# --- the summary -------------------------------------------------------------------------------

_SHORT = {
    "preconditions": "pre",
    "negative_preconditions": "not-pre",
    "add_effects": "add",
    "delete_effects": "del",
}


def score_text(score: ActionScore | DomainScore) -> str:
    """``pre P 1.00 R 1.00 (2/2/2), …; all P 1.00 R 1.00``: per part precision, recall and the
    raw counts (learned/true/correct; summed over the actions for a domain), then the averages."""
    parts = []
    for part in PARTS:
        s = score.part(part)
        c = s if isinstance(s, PartScore) else s.counts
        parts.append(
            f"{_SHORT[part]} P {s.precision:.2f} R {s.recall:.2f} "
            f"({c.learned}/{c.true}/{c.correct})"
        )
    return ", ".join(parts) + f"; all P {score.precision:.2f} R {score.recall:.2f}"


def learn_summary(result: LearnResult, score: DomainScore | None = None) -> tuple[str, ...]:
    """The learning summary as PDDL comment lines (``; …``): what was learned from how many
    trajectories and steps; per action its instances, skipped ones, the literals kept per part
    and the redundant ones dropped; with ``score`` (from :func:`compare`), each scored action's
    :func:`score_text`, their average, and the actions left unscored."""
    lines = [
        f"; learned {len(result.evidence)} action(s) from {result.trajectories} "
        f"trajectory file(s), {result.transitions} step(s)"
    ]
    for e in result.evidence:
        learned = e.learned
        line = (
            f";   {e.action}: {e.instances} instance(s)"
            + (f", {e.skipped} skipped (repeated arguments)" if e.skipped else "")
            + f"; pre {len(learned.preconditions)}, not-pre {len(learned.negative_preconditions)}"
            + f", add {len(learned.add_effects)}, del {len(learned.delete_effects)}"
        )
        redundant = len(e.redundant) + len(e.redundant_negative)
        if redundant:
            line += f" ({redundant} redundant literal(s) dropped)"
        uncertain = sum(not s.certain for s in e.support)
        if uncertain:
            line += f"; {uncertain} uncertain (unobserved in some instance)"
        if score is not None and e.action not in score.unobserved:
            line += "; " + score_text(score.action(e.action))
        lines.append(line)
    if score is not None:
        lines.append(f"; average over {len(score.actions)} action(s): {score_text(score)}")
        if score.unobserved:
            lines.append(f"; not scored (never demonstrated): {', '.join(score.unobserved)}")
    return tuple(lines)
