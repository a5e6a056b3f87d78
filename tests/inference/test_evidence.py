from __future__ import annotations

from dataclasses import dataclass

from dominfer.inference.evidence import DEMONSTRATED, EFFECT, GOAL, NONE, evidence_ranks
from dominfer.inference.scoring import DomainSet, action, predicate, priority_list
from dominfer.logic import Atom, GroundAction
from dominfer.logic.vocabulary import Vocabulary


@dataclass(frozen=True)
class Step:
    action: GroundAction
    pre: frozenset[Atom]
    post: frozenset[Atom]
    pre_unknown: frozenset[Atom] = frozenset()
    post_unknown: frozenset[Atom] = frozenset()


def test_evidence_breaks_ties_in_the_priority_list() -> None:
    vocabulary = Vocabulary.default()
    pick = Step(
        GroundAction("pick", ("a",)),
        frozenset({Atom("hand_empty"), Atom("clear", ("a",))}),
        frozenset({Atom("holding", ("a",)), Atom("clear", ("a",))}),
    )
    ranks = evidence_ranks(vocabulary, [pick], [frozenset({Atom("on", ("a", "b"))})])
    assert ranks[predicate("on")][0] == GOAL
    assert ranks[action("pick")][0] == DEMONSTRATED
    assert ranks[predicate("holding")][0] == ranks[predicate("hand_empty")][0] == EFFECT
    assert ranks[action("wash")][0] == ranks[predicate("near")][0] == NONE
    # within a tier the sparser predicate first: holding(a) is 1 of 1 grounding half the time,
    # hand_empty() 1 of 1 half the time, clear(a) all the time
    assert ranks[predicate("clear")][1] == 1.0 > ranks[predicate("holding")][1] == 0.5
    uniform = {e: 0.5 for e in ranks}
    order = priority_list(uniform, DomainSet(), ranks)
    assert order[:2] == (predicate("on"), action("pick"))
    assert order.index(predicate("holding")) < order.index(predicate("near"))
    assert priority_list(uniform, DomainSet())[0] == action("cook")  # without ranks: by name
