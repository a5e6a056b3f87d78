from __future__ import annotations

import pytest

from dominfer.errors import LogicError
from dominfer.logic import Atom, LiftedAtom, Parameter, Predicate


def test_predicate_grounds_with_right_arity() -> None:
    on = Predicate("on", (Parameter("a", "block"), Parameter("b", "block")))
    assert on.arity == 2
    assert on.types == ("block", "block")
    assert on("x", "y") == Atom("on", ("x", "y"))
    with pytest.raises(LogicError, match="takes 2 arguments"):
        on("x")


def test_predicate_rejects_duplicate_parameters() -> None:
    with pytest.raises(LogicError, match="declared twice"):
        Predicate("on", (Parameter("a"), Parameter("a")))


def test_atoms_are_ordered_hashable_and_print() -> None:
    atoms = {Atom("on", ("b", "a")), Atom("clear", ("a",)), Atom("on", ("a", "b"))}
    assert sorted(atoms) == [Atom("clear", ("a",)), Atom("on", ("a", "b")), Atom("on", ("b", "a"))]
    assert str(Atom("on", ("a", "b"))) == "on(a,b)"
    assert Atom("hand_empty").to_pddl() == "(hand_empty)"
    assert Atom("on", ["a", "b"]) == Atom("on", ("a", "b"))  # lists are frozen into tuples


@pytest.mark.parametrize("text", ["on(a,b)", "on(a, b)", "(on a b)", " (on  a b) "])
def test_atom_parse(text: str) -> None:
    assert Atom.parse(text) == Atom("on", ("a", "b"))


def test_atom_parse_zero_arity() -> None:
    assert Atom.parse("hand_empty()") == Atom("hand_empty")
    assert Atom.parse("hand_empty") == Atom("hand_empty")
    with pytest.raises(LogicError):
        Atom.parse("()")


def test_lifted_atom_grounds_under_a_binding() -> None:
    la = LiftedAtom("on", ("o", "u"))
    assert la.ground({"o": "a", "u": "b"}) == Atom("on", ("a", "b"))
    assert la.to_pddl() == "(on ?o ?u)"
    with pytest.raises(LogicError, match=r"\?u of on"):
        la.ground({"o": "a"})
