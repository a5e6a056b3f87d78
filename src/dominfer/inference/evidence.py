"""What the demonstrations and the validation goals say about each element, beside its score.

The priority list L orders the elements left out of ω_top by score. Where scores tie — with the
uniform prior every element scores 1/2 — L breaks the tie by the evidence at hand, strongest first:

0. **goal predicates**: a validation goal names them, so no domain without them can state Q_v;
1. **demonstrated actions**: the demonstrations used them;
2. **effect predicates**: every instance of some demonstrated action changed them the same way
   (its learned add or delete effects over the full predicate set);
3. **precondition predicates**: held before every instance of some demonstrated action;
4. everything else.

The ranks use the demonstrations and the goals only, never the reference domains.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

from dominfer.inference.operators import Transition, learn_operator
from dominfer.inference.scoring import Element, action, predicate
from dominfer.logic.action import State
from dominfer.logic.vocabulary import Vocabulary

GOAL, DEMONSTRATED, EFFECT, PRECONDITION, NONE = range(5)


def evidence_ranks(
    vocabulary: Vocabulary, transitions: Sequence[Transition], goals: Iterable[State]
) -> dict[Element, int]:
    """The evidence rank (0 strongest … 4 none) of every predicate and action of ``vocabulary``."""
    ranks: dict[Element, int] = {predicate(p.name): NONE for p in vocabulary.predicates}
    ranks.update({action(a.name): NONE for a in vocabulary.actions})

    def note(element: Element, rank: int) -> None:
        ranks[element] = min(ranks[element], rank)

    everything = [p.name for p in vocabulary.predicates]
    for name in sorted({step.action.name for step in transitions}):
        note(action(name), DEMONSTRATED)
        learned = learn_operator(vocabulary.action(name), transitions, everything).learned
        for atom in learned.add_effects | learned.delete_effects:
            note(predicate(atom.predicate), EFFECT)
        for atom in learned.preconditions:
            note(predicate(atom.predicate), PRECONDITION)
    for goal in goals:
        for fact in goal:
            note(predicate(fact.predicate), GOAL)
    return ranks
