"""Preconditions and effects read off demonstrations: lifted intersections of pre- and post-images.

For every action of a domain set ω and every demonstrated instance ``a(o₁, …, oₖ)`` with pre-image
X and post-image X′, the atoms of X and X′ over predicates in ω whose objects are all among the
instance's arguments are lifted by replacing each oᵢ with the i-th parameter (zero-arity atoms such
as ``hand_empty()`` are lifted as they are). Then

- the **positive precondition** is the intersection of the lifted pre-images: what held every time;
- the **add effects** are the intersection of the lifted changes X′ ∖ X, the **delete effects** of
  X ∖ X′: what changed every time;
- the **negative precondition** keeps only what the observations support. By default
  (``negatives="effects"``) that is an atom the action adds: it was false before every instance,
  so ``not`` it is kept. Atoms that merely never happened to hold are not turned into negative
  preconditions, which would make the domain brittle. With ``negatives="observed"`` (for many
  traces, as action-model learners get them) an atom over the action's arguments is negated too
  when it held at some time in the observations but never just before the action: a broken light
  was seen, but never flipped.

Static relations true in every pre-image (``smaller`` in Towers of Hanoi) survive as preconditions.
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

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Protocol

from dominfer.errors import InferenceError
from dominfer.logic.action import Action, GroundAction, State
from dominfer.logic.atoms import LiftedAtom
from dominfer.logic.domain import Domain
from dominfer.logic.vocabulary import Vocabulary


class Transition(Protocol):
    """One demonstrated step: an action with the logical states just before and after it."""

    @property
    def action(self) -> GroundAction: ...

    @property
    def pre(self) -> State: ...

    @property
    def post(self) -> State: ...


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


def _lift(state: State, binding: Mapping[str, str], keep: frozenset[str]) -> frozenset[LiftedAtom]:
    lifted = set()
    for atom in state:
        if atom.predicate not in keep:
            continue
        if all(o in binding for o in atom.objects):
            lifted.add(LiftedAtom(atom.predicate, tuple(binding[o] for o in atom.objects)))
    return frozenset(lifted)


NEGATIVE_RULES = ("effects", "observed")
"""Which negative preconditions :func:`learn_operator` keeps (see the module docstring)."""


def learn_operator(
    signature: Action,
    transitions: Iterable[Transition],
    predicates: Iterable[str],
    negatives: str = "effects",
) -> OperatorEvidence:
    """The action ``signature`` with preconditions and effects over ``predicates`` from its
    demonstrated instances among ``transitions``; ``negatives`` is one of NEGATIVE_RULES."""
    if negatives not in NEGATIVE_RULES:
        raise InferenceError(
            f"unknown negative-precondition rule {negatives!r}: use {' or '.join(NEGATIVE_RULES)}"
        )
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
    if not pre_sets:
        return OperatorEvidence(signature.name, 0, skipped, signature.signature())
    precondition = frozenset.intersection(*pre_sets)
    add = frozenset.intersection(*adds)
    delete = frozenset.intersection(*deletes)
    negative = add  # an add effect was false before every instance: not it, as a precondition
    if negatives == "observed":
        ever = frozenset().union(*(s for step in transitions for s in (step.pre, step.post)))
        seen = frozenset().union(*(_lift(ever, b, keep) for b in bindings))
        negative = seen - frozenset().union(*pre_sets)
    learned = Action(signature.name, signature.parameters, precondition, negative, add, delete)
    return OperatorEvidence(signature.name, len(pre_sets), skipped, learned)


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
) -> tuple[Domain, dict[str, OperatorEvidence]]:
    """The domain of ω = ``predicates`` ∪ ``actions`` with preconditions and effects learned from
    ``transitions``, and the evidence behind each action."""
    keep_p = frozenset(predicates)
    evidence = {
        a: learn_operator(vocabulary.action(a), transitions, keep_p) for a in sorted(set(actions))
    }
    learned = drop_incidental(
        [e.learned for e in evidence.values()], changing_predicates(transitions)
    )
    evidence = {
        a.name: OperatorEvidence(
            a.name,
            e.instances,
            e.skipped,
            a,
            e.learned.preconditions - a.preconditions,
            e.learned.negative_preconditions - a.negative_preconditions,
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
