"""Preconditions and effects read off demonstrations: lifted images of the instances, then only the
literals the observations need.

For every action of a domain set ω and every demonstrated instance ``a(o₁, …, oₖ)`` with pre-image
X and post-image X′, the atoms of X and X′ over predicates in ω whose objects are all among the
instance's arguments are lifted by replacing each oᵢ with the i-th parameter (zero-arity atoms such
as ``hand_empty()`` are lifted as they are). Then, with n instances and the share ``support`` of
:class:`LearnConfig` (1 by default; the exact intersection whenever n < ``tolerant_from``):

- a **positive precondition** is a lifted atom of at least ⌈support·n⌉ pre-images: with the
  default, what held every time; below 1, a true atom that a demonstration's image missed for
  one tick survives;
- the **add effects** are the atoms of at least as many changes X′ ∖ X, the **delete effects** of
  X ∖ X′: what changed every time;
- then the literals are pruned by what the observed states show
  (:mod:`dominfer.inference.necessity`: views of the action at every decision point):

  - a positive precondition that the action does not delete and that is not true of every
    object (a static fact about which the traces say nothing) is dropped as **redundant** when
    the rest of the precondition implies it in every observed state, and is seen to do so also
    where the action was not taken (``LearnConfig.drop_implied``): Hanoi's ``smaller ?from
    ?disc`` under ``on ?disc ?from``. An implication seen only at the instances is the
    intersection again and proves nothing, and a literal that some state had the rest without
    is kept: there the action was never taken, which is what a needed literal predicts;
  - the **negative preconditions** follow ``LearnConfig.negatives`` (:data:`NEGATIVE_RULES`).
    ``"needed"`` (the default) keeps ``not p`` only where the rest of the precondition does not
    already rule p out in every observed state: a negated add effect wherever it is not
    redundant (``not holding ?x`` goes from pick-up, which needs ``handempty``), and an atom
    that held in states where the rest did but never before an instance when chance does not
    explain that (lights' ``not broken ?l``). Where two candidates rule each other out and
    nothing else does (``not up ?s``, ``not lit ?l``: a switch is up exactly when its light is
    lit), both are kept. ``"effects"`` keeps every negated add effect, ``"observed"`` also every
    atom seen to hold at some time but never before an instance, ``"none"`` nothing.

An action of ω that was never demonstrated keeps its bare signature (no precondition, no effect).
The result is a :class:`~dominfer.logic.Domain` that Fast Downward accepts.

One or two demonstrations leave literals that held every time by coincidence: the held cube
happened to be ``left_of`` its target both times it was stacked. :func:`learn_domain` drops a
precondition over an **incidental** predicate — one whose atoms change in the demonstrations
(so it is not a static relation like ``smaller``) while no action of the domain changes it (so
the domain neither achieves nor consumes it). The planner could never make such a literal true;
requiring it would only make the domain fail on problems where it does not happen to hold. A
negative precondition over a predicate that no action deletes is dropped for the same reason.
The demonstrations, not the candidate domain, decide what is static, so a literal's fate depends
only on ω and the data.
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, replace
from typing import Protocol

from dominfer.errors import InferenceError
from dominfer.inference.necessity import (
    Observations,
    View,
    chances,
    holds_everywhere,
    slot_fits,
    views,
)
from dominfer.logic.action import Action, GroundAction, State
from dominfer.logic.atoms import LiftedAtom
from dominfer.logic.domain import Domain
from dominfer.logic.vocabulary import Vocabulary

PARTS = ("preconditions", "negative_preconditions", "add_effects", "delete_effects")
"""The four literal sets of an action, in the order they are reported."""

NEGATIVE_RULES = ("needed", "effects", "observed", "none")
"""Which negative preconditions :func:`learn_operator` keeps (see the module docstring)."""


class Transition(Protocol):
    """One demonstrated step: an action with the logical states just before and after it.

    ``pre`` and ``post`` are the atoms observed true; ``pre_unknown`` and ``post_unknown`` the
    atoms whose truth was not observed (an object out of view); an atom in neither is false.
    """

    @property
    def action(self) -> GroundAction: ...

    @property
    def pre(self) -> State: ...

    @property
    def post(self) -> State: ...

    @property
    def pre_unknown(self) -> State: ...

    @property
    def post_unknown(self) -> State: ...


@dataclass(frozen=True)
class LearnConfig:
    """How preconditions and effects are read off demonstrated instances (module docstring)."""

    # Negative preconditions: one of NEGATIVE_RULES.
    negatives: str = "needed"
    # Share of an action's instances a literal must hold in to be kept, in (0.5, 1]: 1 is the
    # exact intersection; 0.9 keeps a precondition that one image in ten missed.
    support: float = 1.0
    # With fewer instances than this, every literal must hold in all of them, whatever support.
    tolerant_from: int = 3
    # A negative precondition on an atom the action does not add (seen, but never before an
    # instance) is kept when chance would explain that with a probability below this.
    significance: float = 0.05
    # Drop positive preconditions that the rest implies in every observed state, unless the
    # action deletes them or they hold of every object.
    drop_implied: bool = True

    def __post_init__(self) -> None:
        if self.negatives not in NEGATIVE_RULES:
            raise InferenceError(
                f"unknown negative-precondition rule {self.negatives!r}: use "
                f"{', '.join(NEGATIVE_RULES)}"
            )
        if not 0.5 < self.support <= 1.0:
            raise InferenceError(f"support must be in (0.5, 1], got {self.support}")
        if self.tolerant_from < 1:
            raise InferenceError(f"tolerant_from must be at least 1, got {self.tolerant_from}")
        if not 0.0 < self.significance < 1.0:
            raise InferenceError(f"significance must be in (0, 1), got {self.significance}")

    def required(self, instances: int) -> int:
        """How many of ``instances`` a literal must hold in to be kept."""
        if instances < self.tolerant_from:
            return instances
        return min(instances, math.ceil(self.support * instances - 1e-9))


@dataclass(frozen=True, order=True)
class LiteralSupport:
    """A kept literal and the instances that support it: those where it held before (a positive
    precondition), was false before (a negative one), or changed that way (an effect)."""

    part: str  # one of PARTS
    atom: LiftedAtom
    held: int


@dataclass(frozen=True)
class OperatorEvidence:
    """What the demonstrations say about one action: its instances and the learned literals."""

    action: str
    instances: int  # demonstrated instances that could be lifted
    skipped: int  # instances with a repeated argument, which cannot be lifted unambiguously
    learned: Action
    # preconditions of the intersection dropped as incidental (see :func:`drop_incidental`)
    dropped: frozenset[LiftedAtom] = frozenset()
    dropped_negative: frozenset[LiftedAtom] = frozenset()
    support: tuple[LiteralSupport, ...] = ()  # per literal of ``learned``, sorted
    # literals of the images that the rest of the precondition decides in every observed state:
    # positive preconditions it implies, negated add effects it rules out
    redundant: frozenset[LiftedAtom] = frozenset()
    redundant_negative: frozenset[LiftedAtom] = frozenset()

    def support_of(self, part: str, atom: LiftedAtom) -> int:
        """The instances that support ``atom`` in ``part`` (0 when it was not learned)."""
        return next((s.held for s in self.support if (s.part, s.atom) == (part, atom)), 0)


def _lift(state: State, binding: Mapping[str, str], keep: frozenset[str]) -> frozenset[LiftedAtom]:
    lifted = set()
    for atom in state:
        if atom.predicate not in keep:
            continue
        if all(o in binding for o in atom.objects):
            lifted.add(LiftedAtom(atom.predicate, tuple(binding[o] for o in atom.objects)))
    return frozenset(lifted)


def observations_of(transitions: Sequence[Transition]) -> Observations:
    """The decision points of ``transitions``, every object fitting every type."""
    return Observations.from_steps([(None, transitions)], lambda _obj, _type: True)


def learn_operator(
    signature: Action,
    transitions: Iterable[Transition],
    predicates: Iterable[str],
    config: LearnConfig | None = None,
    observations: Observations | None = None,
) -> OperatorEvidence:
    """The action ``signature`` with preconditions and effects over ``predicates`` from its
    demonstrated instances among ``transitions``, pruned by what ``observations`` show (the
    decision points of ``transitions`` when not given)."""
    config = config or LearnConfig()
    transitions = list(transitions)
    keep = frozenset(predicates)
    pre_sets: list[frozenset[LiftedAtom]] = []
    adds: list[frozenset[LiftedAtom]] = []
    deletes: list[frozenset[LiftedAtom]] = []
    bindings: list[dict[str, str]] = []
    skipped = 0
    for step in transitions:
        if step.action.name != signature.name:
            continue
        args = step.action.objects
        if len(args) != signature.arity:
            raise InferenceError(
                f"{step.action} has {len(args)} arguments, {signature.name} takes {signature.arity}"
            )
        if len(set(args)) != len(args):
            skipped += 1
            continue
        binding = {o: p.name for o, p in zip(args, signature.parameters, strict=True)}
        pre = _lift(step.pre, binding, keep)
        post = _lift(step.post, binding, keep)
        pre_sets.append(pre)
        adds.append(post - pre)
        deletes.append(pre - post)
        bindings.append(binding)
    n = len(pre_sets)
    if not n:
        return OperatorEvidence(signature.name, 0, skipped, signature.signature())
    need = config.required(n)
    held = Counter(a for s in pre_sets for a in s)
    added = Counter(a for s in adds for a in s)
    removed = Counter(a for s in deletes for a in s)
    precondition = frozenset(a for a, c in held.items() if c >= need)
    add = frozenset(a for a, c in added.items() if c >= need)
    delete = frozenset(a for a, c in removed.items() if c >= need)
    negative: frozenset[LiftedAtom] = frozenset()
    if config.negatives == "effects":
        negative = add
    elif config.negatives == "observed":
        ever = frozenset().union(*(s for step in transitions for s in (step.pre, step.post)))
        seen = frozenset().union(*(_lift(ever, b, keep) for b in bindings))
        negative = frozenset(a for a in seen if held[a] <= n - need) - precondition
    implied: frozenset[LiftedAtom] = frozenset()
    ruled_out: frozenset[LiftedAtom] = frozenset()
    if config.drop_implied or config.negatives == "needed":
        observations = observations or observations_of(transitions)
        seen_views = views(observations, signature, precondition & delete, keep)
        if seen_views is None:  # too many to look at: keep what the images say
            negative = add if config.negatives == "needed" else negative
        else:
            if config.drop_implied:
                kept = _needed_positives(seen_views, observations, signature, precondition, delete)
                precondition, implied = kept, precondition - kept
            if config.negatives == "needed":
                negative = _needed_negatives(
                    seen_views, precondition, add, held, n - need, config.significance
                )
                ruled_out = add - negative
    learned = Action(signature.name, signature.parameters, precondition, negative, add, delete)
    support = [
        *(LiteralSupport("preconditions", a, held[a]) for a in precondition),
        *(LiteralSupport("negative_preconditions", a, n - held[a]) for a in negative),
        *(LiteralSupport("add_effects", a, added[a]) for a in add),
        *(LiteralSupport("delete_effects", a, removed[a]) for a in delete),
    ]
    return OperatorEvidence(
        signature.name,
        n,
        skipped,
        learned,
        support=tuple(sorted(support)),
        redundant=implied,
        redundant_negative=ruled_out,
    )


class _Test(Protocol):
    """``test(literal, rest)``: whether the views need the literal beside the rest."""

    def __call__(self, literal: LiftedAtom, rest: frozenset[LiftedAtom]) -> bool: ...


def _select(
    candidates: frozenset[LiftedAtom], fixed: frozenset[LiftedAtom], needed: _Test
) -> frozenset[LiftedAtom]:
    """The candidates that the views need beside ``fixed``. A candidate is needed when the views
    need it given every other candidate; one that only other candidates rule out is kept when
    ``fixed`` and the needed ones do not (of two that rule each other out, both are kept: the
    views cannot tell which one matters)."""
    strong = frozenset(c for c in candidates if needed(c, fixed | (candidates - {c})))
    weak = (c for c in candidates - strong if needed(c, fixed | strong))
    return strong | frozenset(weak)


def _needed_positives(
    seen: Sequence[View],
    observations: Observations,
    signature: Action,
    precondition: frozenset[LiftedAtom],
    delete: frozenset[LiftedAtom],
) -> frozenset[LiftedAtom]:
    """The positive preconditions less those the rest implies in every observed state, unless
    the action deletes them or they hold of every object (module docstring)."""
    fixed = frozenset(
        a for a in precondition if a in delete or holds_everywhere(observations, signature, a)
    )

    def needed(literal: LiftedAtom, rest: frozenset[LiftedAtom]) -> bool:
        c = chances(seen, literal, True, rest)
        # an implication seen only where the action was taken is the intersection again
        return not c.redundant or c.within - c.taken < c.taken

    return fixed | _select(precondition - fixed, fixed, needed)


def _needed_negatives(
    seen: Sequence[View],
    precondition: frozenset[LiftedAtom],
    add: frozenset[LiftedAtom],
    held: Counter[LiftedAtom],
    allowed: int,
    significance: float,
) -> frozenset[LiftedAtom]:
    """The negative preconditions that the rest of the precondition does not decide: negated add
    effects that it does not rule out, and atoms that held where it did but never (or at most
    ``allowed`` times) before an instance, when chance does not explain that."""
    where = [v for v in seen if precondition <= v.atoms]
    candidates = frozenset(
        a for v in where for a in v.atoms if held[a] <= allowed and a not in precondition
    )

    def needed(literal: LiftedAtom, rest: frozenset[LiftedAtom]) -> bool:
        c = chances(where, literal, False, precondition, rest)
        return not c.redundant if literal in add else c.probability < significance

    return _select(candidates, frozenset(), needed)


def changing_predicates(transitions: Iterable[Transition]) -> frozenset[str]:
    """The predicates some atom of which changes across a demonstrated step."""
    changed: set[str] = set()
    for step in transitions:
        changed.update(a.predicate for a in step.pre ^ step.post)
    return frozenset(changed)


def drop_incidental(actions: Sequence[Action], changing: frozenset[str]) -> tuple[Action, ...]:
    """``actions`` without the literals the domain cannot act on (see the module docstring):
    positive preconditions over predicates in ``changing`` that no action adds or deletes, and
    negative preconditions over predicates that no action deletes."""
    added = {a.predicate for act in actions for a in act.add_effects}
    deleted = {a.predicate for act in actions for a in act.delete_effects}
    incidental = changing - added - deleted
    out = []
    for act in actions:
        positive = frozenset(a for a in act.preconditions if a.predicate not in incidental)
        negative = frozenset(a for a in act.negative_preconditions if a.predicate in deleted)
        effects = (act.add_effects, act.delete_effects)
        out.append(Action(act.name, act.parameters, positive, negative, *effects))
    return tuple(out)


def learn_domain(
    vocabulary: Vocabulary,
    predicates: Iterable[str],
    actions: Iterable[str],
    transitions: Sequence[Transition],
    name: str = "inferred",
    config: LearnConfig | None = None,
) -> tuple[Domain, dict[str, OperatorEvidence]]:
    """The domain of ω = ``predicates`` ∪ ``actions`` with preconditions and effects learned from
    ``transitions``, and the evidence behind each action."""
    keep_p = frozenset(predicates)
    fits = slot_fits(
        transitions,
        {p.name: p.types for p in vocabulary.predicates},
        {a.name: tuple(p.type for p in a.parameters) for a in vocabulary.actions},
        vocabulary.types,
    )
    observations = Observations.from_steps([(None, transitions)], fits)
    evidence = {
        a: learn_operator(vocabulary.action(a), transitions, keep_p, config, observations)
        for a in sorted(set(actions))
    }
    learned = drop_incidental(
        [e.learned for e in evidence.values()], changing_predicates(transitions)
    )
    evidence = {
        a.name: replace(
            e,
            learned=a,
            dropped=e.learned.preconditions - a.preconditions,
            dropped_negative=e.learned.negative_preconditions - a.negative_preconditions,
            support=tuple(s for s in e.support if s.atom in getattr(a, s.part)),
        )
        for a, e in zip(learned, evidence.values(), strict=True)
    }
    domain = Domain(
        name,
        vocabulary.types,
        (vocabulary.predicate(p) for p in sorted(keep_p)),
        learned,
    )
    return domain, evidence
