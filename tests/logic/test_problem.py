from __future__ import annotations

import pytest

from dominfer.errors import LogicError, UnknownNameError
from dominfer.logic import Atom, Object, Problem
from tests.conftest import gripper_domain, gripper_problem


def test_problem_rejects_undeclared_objects() -> None:
    with pytest.raises(LogicError, match="undeclared object 'c'"):
        Problem("p", "d", [Object("a")], [Atom("on", ("a", "c"))], [])


def test_problem_rejects_contradictory_goal() -> None:
    with pytest.raises(LogicError, match="its negation"):
        Problem("p", "d", [Object("a")], [], [Atom("p", ("a",))], [Atom("p", ("a",))])


def test_check_against_domain() -> None:
    d = gripper_domain()
    gripper_problem().check_against(d)
    wrong_type = Problem("p", "gripper", [Object("a", "room")], [Atom("carrying", ("a",))], [])
    with pytest.raises(LogicError, match="a is a room, carrying expects a ball"):
        wrong_type.check_against(d)
    unknown = Problem("p", "gripper", [Object("a", "room")], [Atom("flying", ("a",))], [])
    with pytest.raises(UnknownNameError, match="flying"):
        unknown.check_against(d)
    bad_type = Problem("p", "gripper", [Object("a", "box")], [], [])
    with pytest.raises(UnknownNameError, match="unknown type 'box'"):
        bad_type.check_against(d)


def test_goal_holds() -> None:
    p = Problem("p", "d", [Object("a")], [], [Atom("x", ("a",))], [Atom("y", ("a",))])
    assert p.goal_holds(frozenset({Atom("x", ("a",))}))
    assert not p.goal_holds(frozenset({Atom("x", ("a",)), Atom("y", ("a",))}))
    assert not p.goal_holds(frozenset())


def test_restrict_drops_atoms() -> None:
    p = gripper_problem().restrict({"at"})
    assert all(a.predicate == "at" for a in p.init | p.goal)
    assert p.objects == gripper_problem().objects
    assert len(p.goal) == 2


def test_problems_are_hashable_and_ordered() -> None:
    assert gripper_problem(2) == gripper_problem(2)
    assert len({gripper_problem(2), gripper_problem(3), gripper_problem(2)}) == 2
    assert sorted([gripper_problem(3), gripper_problem(2)])[0] == gripper_problem(2)
