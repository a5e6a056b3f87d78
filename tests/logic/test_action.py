from __future__ import annotations

import pytest

from dominfer.errors import LogicError
from dominfer.logic import Action, Atom, Parameter
from tests.conftest import lifted


def _stack() -> Action:
    return Action(
        "stack",
        (Parameter("o", "block"), Parameter("u", "block")),
        {lifted("holding ?o"), lifted("clear ?u")},
        {lifted("on ?o ?u")},
        {lifted("on ?o ?u"), lifted("hand_empty")},
        {lifted("holding ?o"), lifted("clear ?u")},
    )


def test_action_rejects_unbound_variables() -> None:
    with pytest.raises(LogicError, match=r"uses \?z, which is not a parameter"):
        Action("pick", (Parameter("o"),), {lifted("holding ?z")})


def test_action_rejects_contradictory_preconditions() -> None:
    with pytest.raises(LogicError, match="both a positive and a negative"):
        Action("pick", (Parameter("o"),), {lifted("clear ?o")}, {lifted("clear ?o")})


def test_instantiate_and_apply() -> None:
    op = _stack().instantiate(("a", "b"))
    state = frozenset({Atom("holding", ("a",)), Atom("clear", ("b",))})
    assert op.applicable(state)
    after = op.apply(state)
    assert after == {Atom("on", ("a", "b")), Atom("hand_empty")}
    assert not op.applicable(after)
    # a negative precondition blocks
    assert not op.applicable(state | {Atom("on", ("a", "b"))})


def test_add_wins_over_delete_as_in_pddl() -> None:
    a = Action(
        "toggle", (Parameter("o"),), add_effects={lifted("p ?o")}, delete_effects={lifted("p ?o")}
    )
    op = a.instantiate(("x",))
    assert op.apply(frozenset()) == {Atom("p", ("x",))}


def test_instantiate_checks_arity() -> None:
    with pytest.raises(LogicError, match="takes 2 arguments"):
        _stack().instantiate(("a",))


def test_keep_predicates_drops_literals_of_removed_predicates() -> None:
    kept = _stack().keep_predicates({"clear", "on"})
    assert kept.preconditions == {lifted("clear ?u")}
    assert kept.negative_preconditions == {lifted("on ?o ?u")}
    assert kept.add_effects == {lifted("on ?o ?u")}
    assert kept.delete_effects == {lifted("clear ?u")}
    assert kept.parameters == _stack().parameters


def test_actions_are_totally_ordered_and_hashable() -> None:
    a, b = _stack(), _stack().signature()
    assert a != b
    assert sorted([a, b]) == sorted([b, a])
    assert len({a, b, _stack()}) == 2
    assert b.preconditions == frozenset() and b.add_effects == frozenset()
