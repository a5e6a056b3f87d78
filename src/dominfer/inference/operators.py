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
- the **add effects** are read as STRIPS effects: an atom seen to change from false to true at
  some instance and false after none (true before and after is consistent with an add effect,
  a change nobody saw is not one); the **delete effects** likewise;
- **unknown literals** (:attr:`Transition.pre_unknown`, :attr:`Transition.post_unknown`: a
  tracker lost an object) neither confirm nor refute: a literal is kept when some instance saw
  it and no more instances refuted it than ``support`` allows of those that observed it; one
  that every instance observed is *certain*, one kept while some instance left it unknown is
  *uncertain* (:attr:`LiteralSupport.certain`). Before that, the unknowns the demonstrations
  decide are filled in by inertia (:mod:`dominfer.inference.completion`,
  ``LearnConfig.inertia``); an effect that nothing observed either way is recorded
  (:attr:`OperatorEvidence.unseen_effects`) so that nothing downstream takes its absence for a
  fact;
- then the literals are pruned by what the observed states show
  (:mod:`dominfer.inference.necessity`: views of the action at every decision point):

  - a positive precondition over a static predicate (no step changes it) that the action does
    not delete, that names no parameter the rest leaves unnamed and that is not true of every
    object is dropped as **redundant** when the rest of the precondition implies it in every
    observed state, and is seen to do so also where the action was not taken
    (``LearnConfig.drop_implied``): Hanoi's ``smaller ?from ?disc`` under ``on ?disc ?from``.
    An implication seen only at the instances is the intersection again and proves nothing,
    and a literal that some state had the rest without is kept: there the action was never
    taken, which is what a needed literal predicts. A fluent implied by the rest is kept: the
    true domains write such literals (Parking's ``car_clear ?car``);
  - the **negative preconditions** follow ``LearnConfig.negatives`` (:data:`NEGATIVE_RULES`).
    ``"needed"`` (the default) keeps ``not p`` only where the rest of the precondition does not
    already rule p out in every observed state: a negated add effect wherever it is not
    redundant (``not holding ?x`` goes from pick-up, which needs ``handempty``), and an atom
    that held in states where the rest did but never before an instance when chance does not
    explain that (lights' ``not broken ?l``). Where two candidates rule each other out and
    nothing else does (``not up ?s``, ``not lit ?l``: a switch is up exactly when its light is
    lit), both are kept. ``"effects"`` keeps every negated add effect, ``"observed"`` also every
    atom seen to hold at some time but never before an instance, ``"none"`` nothing;
  - what counts as a chance the demonstrator did not take is ``LearnConfig.chances``: every
    untaken view for a random walker (``"uniform"``); for a purposeful demonstrator (plans:
    ``"purposeful"``) only a view where the action would have changed something, no negative
    precondition on an atom the action does not add, and no positive one dropped as implied.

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
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, replace
from typing import Protocol

from dominfer.errors import InferenceError
from dominfer.inference.completion import complete
from dominfer.inference.necessity import (
    CHANCE_MODELS,
    Observations,
    View,
    chances,
    holds_everywhere,
    slot_fits,
    views,
)
from dominfer.logic.action import Action, ObservedStep, State
from dominfer.logic.atoms import LiftedAtom
from dominfer.logic.domain import Domain
from dominfer.logic.vocabulary import Vocabulary

PARTS = ("preconditions", "negative_preconditions", "add_effects", "delete_effects")
"""The four literal sets of an action, in the order they are reported."""

NEGATIVE_RULES = ("needed", "effects", "observed", "none")
"""Which negative preconditions :func:`learn_operator` keeps (see the module docstring)."""


Transition = ObservedStep
"""One demonstrated step: an action with the logical states just before and after it, and the
atoms not observed in them (:class:`~dominfer.logic.action.ObservedStep`)."""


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
    # Drop positive preconditions over static predicates (no step changes them) that the rest
    # implies in every observed state, unless the action deletes them, they hold of every
    # object, or they name a parameter the rest does not.
    drop_implied: bool = True
    # How untaken chances count (necessity.CHANCE_MODELS): "uniform" for random walks, where an
    # action not taken where it applied is evidence; "purposeful" for plans and people, who take
    # an action for what it changes: no negative precondition on an atom the action does not
    # add, a view where the action would have changed nothing is no chance, and no positive
    # precondition is dropped as implied (which of two literals that imply each other matters,
    # only untaken chances could tell).
    chances: str = "uniform"
    # Fill literals that were not observed by inertia where the demonstrations decide them
    # (inference.completion) before learning; nothing changes on fully observed steps.
    inertia: bool = True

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
        if self.chances not in CHANCE_MODELS:
            raise InferenceError(
                f"unknown chance model {self.chances!r}: use {', '.join(CHANCE_MODELS)}"
            )

    def required(self, instances: int) -> int:
        """How many of ``instances`` a literal must hold in to be kept."""
        if instances < self.tolerant_from:
            return instances
        return min(instances, math.ceil(self.support * instances - 1e-9))


@dataclass(frozen=True, order=True)
class LiteralSupport:
    """A kept literal and the instances that support it: those where it held before (a positive
    precondition), was false before (a negative one), or changed that way (an effect); and those
    that did not observe it. A literal every instance observed is **certain**; one kept because
    no instance refuted it while only some saw it is **uncertain**."""

    part: str  # one of PARTS
    atom: LiftedAtom
    held: int
    unknown: int = 0  # instances where its truth was not observed

    @property
    def certain(self) -> bool:
        """Every instance observed the literal (none left it unknown)."""
        return self.unknown == 0


@dataclass(frozen=True)
class OperatorEvidence:
    """What the demonstrations say about one action: its instances and the learned literals."""

    action: str
    instances: int  # demonstrated instances that could be lifted
    # instances with a repeated argument, which cannot be lifted unambiguously: they refute
    # preconditions and add effects (their groundings are unambiguous), but confirm no effect
    skipped: int
    learned: Action
    # preconditions of the intersection dropped as incidental (see :func:`drop_incidental`)
    dropped: frozenset[LiftedAtom] = frozenset()
    dropped_negative: frozenset[LiftedAtom] = frozenset()
    support: tuple[LiteralSupport, ...] = ()  # per literal of ``learned``, sorted
    # literals of the images that the rest of the precondition decides in every observed state:
    # positive preconditions it implies, negated add effects it rules out
    redundant: frozenset[LiftedAtom] = frozenset()
    redundant_negative: frozenset[LiftedAtom] = frozenset()
    # effects that nothing observed either way (every instance left them unknown or open): the
    # demonstrations cannot say the action does not change them
    unseen_effects: frozenset[LiftedAtom] = frozenset()

    def support_of(self, part: str, atom: LiftedAtom) -> int:
        """The instances that support ``atom`` in ``part`` (0 when it was not learned)."""
        return next((s.held for s in self.support if (s.part, s.atom) == (part, atom)), 0)

    def uncertain(self, part: str) -> frozenset[LiftedAtom]:
        """The learned literals of ``part`` that some instance did not observe."""
        return frozenset(s.atom for s in self.support if s.part == part and not s.certain)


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


_TRUE, _FALSE, _UNKNOWN = "T", "F", "?"


@dataclass
class _Tally:
    """One lifted literal over an action's instances: those that confirm it, refute it, leave it
    open (consistent, not confirmed) or did not observe it."""

    confirmed: int = 0
    refuted: int = 0
    consistent: int = 0
    unknown: int = 0

    def kept(self, config: LearnConfig) -> bool:
        """Confirmed at least once and refuted no more often than ``config.support`` allows of
        the instances that observed it: an unknown observation neither confirms nor refutes."""
        seen = self.confirmed + self.refuted + self.consistent
        return self.confirmed > 0 and seen - self.refuted >= config.required(seen)


@dataclass(frozen=True)
class _Instance:
    """One demonstrated instance: its binding of the parameters and the three-valued images."""

    parameters: Mapping[str, str]  # parameter name → object
    pre: State
    post: State
    pre_unknown: State
    post_unknown: State
    repeated: bool = False  # some object fills two parameters

    def value(self, atom: LiftedAtom, before: bool) -> str:
        ground = atom.ground(self.parameters)
        true, unknown = (self.pre, self.pre_unknown) if before else (self.post, self.post_unknown)
        return _TRUE if ground in true else _UNKNOWN if ground in unknown else _FALSE


def _tallies(
    instances: Sequence[_Instance],
    candidates: Iterable[LiftedAtom],
    repeated: Sequence[_Instance] = (),
) -> dict[str, dict[LiftedAtom, _Tally]]:
    """Per part of :data:`PARTS`, the tally of every candidate over the instances. Effects are
    read as STRIPS effects: an add effect holds after every instance (false after refutes it;
    a change confirms it; true before and after is consistent), a delete effect likewise.
    Instances with a repeated argument (``repeated``) count for the preconditions, whose
    groundings they decide, and refute the add effects false after them; which parameter an
    effect they show was of they cannot say."""
    out: dict[str, dict[LiftedAtom, _Tally]] = {p: {} for p in PARTS}
    for atom in candidates:
        pre, neg, add, delete = (_Tally() for _ in PARTS)
        for inst in (*instances, *repeated):
            before, after = inst.value(atom, True), inst.value(atom, False)
            if before == _UNKNOWN:
                pre.unknown += 1
                neg.unknown += 1
            elif before == _TRUE:
                pre.confirmed += 1
                neg.refuted += 1
            else:
                pre.refuted += 1
                neg.confirmed += 1
            if inst.repeated:
                add.refuted += after == _FALSE
                continue
            if after == _UNKNOWN:
                add.unknown += 1
                delete.unknown += 1
                continue
            changed = before != _UNKNOWN and before != after
            if after == _TRUE:
                add.confirmed += changed
                add.consistent += not changed
                delete.refuted += 1
            else:
                delete.confirmed += changed
                delete.consistent += not changed
                add.refuted += 1
            if before == _UNKNOWN:  # consistent, but nobody saw whether it changed
                (add if after == _TRUE else delete).unknown += 1
        for part, tally in zip(PARTS, (pre, neg, add, delete), strict=True):
            out[part][atom] = tally
    return out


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
    instances: list[_Instance] = []
    repeated: list[_Instance] = []
    bindings: list[dict[str, str]] = []
    candidates: set[LiftedAtom] = set()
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
            named = {p.name: o for o, p in zip(args, signature.parameters, strict=True)}
            images = (step.pre, step.post, step.pre_unknown, step.post_unknown)
            repeated.append(_Instance(named, *images, repeated=True))
            continue
        binding = {o: p.name for o, p in zip(args, signature.parameters, strict=True)}
        for state in (step.pre, step.post, step.pre_unknown, step.post_unknown):
            candidates.update(_lift(state, binding, keep))
        parameters = {p: o for o, p in binding.items()}
        instances.append(
            _Instance(parameters, step.pre, step.post, step.pre_unknown, step.post_unknown)
        )
        bindings.append(binding)
    n = len(instances)
    if not n:
        return OperatorEvidence(signature.name, 0, skipped, signature.signature())
    if config.negatives == "observed":
        ever = frozenset().union(
            *(s for step in transitions for s in (step.pre, step.post, step.pre_unknown))
        )
        candidates.update(*(_lift(ever, b, keep) for b in bindings))
    tallies = _tallies(instances, candidates, repeated)
    kept = {
        part: frozenset(a for a, t in tallies[part].items() if t.kept(config)) for part in PARTS
    }
    precondition, add, delete = kept["preconditions"], kept["add_effects"], kept["delete_effects"]
    negative: frozenset[LiftedAtom] = frozenset()
    if config.negatives == "effects":
        negative = add
    elif config.negatives == "observed":
        negative = kept["negative_preconditions"] - precondition
    implied: frozenset[LiftedAtom] = frozenset()
    ruled_out: frozenset[LiftedAtom] = frozenset()
    if config.drop_implied or config.negatives == "needed":
        observations = observations or observations_of(transitions)
        seen_views = views(observations, signature, precondition & delete, keep)
        if seen_views is None:  # too many to look at: keep what the images say
            if config.negatives == "needed" and config.chances == "uniform":
                negative = add
        else:
            if config.drop_implied and config.chances == "uniform":
                static = keep - changing_predicates(transitions)
                needed = _needed_positives(
                    seen_views, observations, signature, precondition, delete, static
                )
                precondition, implied = needed, precondition - needed
            if config.negatives == "needed":

                def false_before(atom: LiftedAtom) -> bool:
                    if atom not in tallies["negative_preconditions"]:  # seen in no image
                        for part, more in _tallies(instances, [atom], repeated).items():
                            tallies[part].update(more)
                    return tallies["negative_preconditions"][atom].kept(config)

                negative = _needed_negatives(
                    seen_views, precondition, (add, delete), false_before, config
                )
                ruled_out = add - negative
    learned = Action(signature.name, signature.parameters, precondition, negative, add, delete)
    support = [
        LiteralSupport(part, a, tallies[part][a].confirmed, tallies[part][a].unknown)
        for part in PARTS
        for a in getattr(learned, part)
    ]
    unseen = frozenset(
        a
        for part in ("add_effects", "delete_effects")
        for a, t in tallies[part].items()
        if not t.confirmed and not t.refuted and t.unknown
    )
    return OperatorEvidence(
        signature.name,
        n,
        skipped,
        learned,
        support=tuple(sorted(support)),
        redundant=implied,
        redundant_negative=ruled_out,
        unseen_effects=unseen - add - delete,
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
    static: frozenset[str],
) -> frozenset[LiftedAtom]:
    """The positive preconditions less those over ``static`` predicates that the rest implies in
    every observed state, unless the action deletes them, they hold of every object, or they
    name a parameter that the rest does not (module docstring)."""

    def alone(atom: LiftedAtom) -> bool:  # a parameter nothing else in the precondition names
        others = {v for a in precondition - {atom} for v in a.variables}
        return not set(atom.variables) <= others

    fixed = frozenset(
        a
        for a in precondition
        if a in delete
        or alone(a)
        or a.predicate not in static
        or holds_everywhere(observations, signature, a)
    )

    def needed(literal: LiftedAtom, rest: frozenset[LiftedAtom]) -> bool:
        c = chances(seen, literal, True, rest)
        # an implication seen only where the action was taken is the intersection again
        return not c.redundant or c.within - c.taken < c.taken

    return fixed | _select(precondition - fixed, fixed, needed)


def _needed_negatives(
    seen: Sequence[View],
    precondition: frozenset[LiftedAtom],
    effects: tuple[frozenset[LiftedAtom], frozenset[LiftedAtom]],
    false_before: Callable[[LiftedAtom], bool],
    config: LearnConfig,
) -> frozenset[LiftedAtom]:
    """The negative preconditions that the rest of the precondition does not decide: negated add
    effects that it does not rule out, and atoms that held where it did but were false before
    the instances (``false_before``, as ``config.support`` allows), when chance does not explain
    that. With the ``"purposeful"`` chance model only views where the action would have changed
    something count, and only negated add effects are candidates."""
    add = effects[0]
    purposeful = config.chances == "purposeful"
    where = [v for v in seen if precondition <= v.atoms]
    candidates = frozenset(
        a
        for v in where
        for a in v.atoms
        if a not in precondition and (a in add or not purposeful) and false_before(a)
    )

    def needed(literal: LiftedAtom, rest: frozenset[LiftedAtom]) -> bool:
        c = chances(where, literal, False, precondition, rest, effects if purposeful else None)
        return not c.redundant if literal in add else c.probability < config.significance

    return _select(candidates, frozenset(), needed)


def changing_predicates(transitions: Iterable[Transition]) -> frozenset[str]:
    """The predicates some atom of which was seen to change across a demonstrated step (true
    before and false after, or the other way; an atom not observed on one side did not)."""
    changed: set[str] = set()
    for step in transitions:
        lost = step.pre - step.post - step.post_unknown
        gained = step.post - step.pre - step.pre_unknown
        changed.update(a.predicate for a in lost | gained)
    return frozenset(changed)


def drop_incidental(
    actions: Sequence[Action], changing: frozenset[str], unseen: frozenset[str] = frozenset()
) -> tuple[Action, ...]:
    """``actions`` without the literals the domain cannot act on (see the module docstring):
    positive preconditions over predicates in ``changing`` that no action adds or deletes, and
    negative preconditions over predicates that no action deletes. A predicate in ``unseen``,
    which an action may change where the demonstrations did not observe it, is kept."""
    added = {a.predicate for act in actions for a in act.add_effects} | unseen
    deleted = {a.predicate for act in actions for a in act.delete_effects} | unseen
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
    config = config or LearnConfig()
    if config.inertia:
        (transitions,) = complete([transitions])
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
    unseen = frozenset(a.predicate for e in evidence.values() for a in e.unseen_effects)
    learned = drop_incidental(
        [e.learned for e in evidence.values()], changing_predicates(transitions), unseen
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
