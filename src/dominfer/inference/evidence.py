"""What the demonstrations and the validation goals say about each element, beside its score.

The priority list L orders the elements left out of ω_top by score. Where scores tie — with the
uniform prior every element scores 1/2 — L breaks the tie by the evidence at hand, strongest first:

0. **goal predicates**: a validation goal names them, so no domain without them can state Q_v;
1. **demonstrated actions**: the demonstrations used them;
2. **effect predicates**: every instance of some demonstrated action changed them the same way
   (its learned add or delete effects over the full predicate set);
3. **precondition predicates**: held before every instance of some demonstrated action;
4. **unobserved predicates**: no atom of theirs was ever seen true, and some went unobserved
   (an object out of view): the demonstrations cannot tell that they do not matter, so they are
   not ranked with those shown not to;
5. everything else.

Within a tier, the sparser predicate comes first: one true of fewer of its groundings in the
demonstrated states says more (``on`` before ``near``, which holds of every cube beside another as
much as of a cube on another); the share is of the groundings that were observed. The ranks use
the demonstrations and the goals only, never the reference domains.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

from dominfer.inference.operators import Transition, learn_operator
from dominfer.inference.scoring import Element, Kind, action, predicate
from dominfer.logic.action import State
from dominfer.logic.vocabulary import Vocabulary

GOAL, DEMONSTRATED, EFFECT, PRECONDITION, UNOBSERVED, NONE = range(6)

Rank = tuple[int, float]
"""An element's evidence: (tier, density), compared as a tuple, lower first."""


def _density(transitions: Sequence[Transition]) -> dict[str, float]:
    """Per predicate, the mean fraction of its observed groundings over the demonstrated objects
    that hold in a demonstrated state."""
    states = [
        s
        for step in transitions
        for s in ((step.pre, step.pre_unknown), (step.post, step.post_unknown))
    ]
    objects = {o for state, hidden in states for a in state | hidden for o in a.objects}
    objects.update(o for step in transitions for o in step.action.objects)
    true: dict[str, int] = {}
    unseen: dict[str, int] = {}
    arity: dict[str, int] = {}
    for state, hidden in states:
        for fact in state:
            true[fact.predicate] = true.get(fact.predicate, 0) + 1
            arity[fact.predicate] = len(fact.objects)
        for fact in hidden:
            unseen[fact.predicate] = unseen.get(fact.predicate, 0) + 1
    n = max(1, len(objects))
    return {p: k / max(1, len(states) * n ** arity[p] - unseen.get(p, 0)) for p, k in true.items()}


def unobserved_predicates(transitions: Sequence[Transition]) -> frozenset[str]:
    """The predicates no atom of which was seen true in the demonstrations while some atom went
    unobserved: the demonstrations say nothing of them."""
    true = {a.predicate for step in transitions for a in step.pre | step.post}
    hidden = {a.predicate for step in transitions for a in step.pre_unknown | step.post_unknown}
    return frozenset(hidden - true)


def evidence_ranks(
    vocabulary: Vocabulary, transitions: Sequence[Transition], goals: Iterable[State]
) -> dict[Element, Rank]:
    """The evidence of every predicate and action of ``vocabulary``: its tier (0 strongest …
    5 none) and, for predicates, its density in the demonstrated states."""
    tiers: dict[Element, int] = {predicate(p.name): NONE for p in vocabulary.predicates}
    tiers.update({action(a.name): NONE for a in vocabulary.actions})

    def note(element: Element, rank: int) -> None:
        if element in tiers:  # a goal may name a predicate the vocabulary lacks
            tiers[element] = min(tiers[element], rank)

    everything = [p.name for p in vocabulary.predicates]
    for name in sorted({step.action.name for step in transitions}):
        note(action(name), DEMONSTRATED)
        learned = learn_operator(vocabulary.action(name), transitions, everything).learned
        for atom in learned.add_effects | learned.delete_effects:
            note(predicate(atom.predicate), EFFECT)
        for atom in learned.preconditions:
            note(predicate(atom.predicate), PRECONDITION)
    for name in unobserved_predicates(transitions):
        note(predicate(name), UNOBSERVED)
    for goal in goals:
        for fact in goal:
            note(predicate(fact.predicate), GOAL)
    density = _density(transitions)
    return {
        e: (tier, density.get(e.name, 0.0) if e.kind is Kind.PREDICATE else 0.0)
        for e, tier in tiers.items()
    }
