from __future__ import annotations

import pytest

from dominfer.errors import LogicError, UnknownNameError
from dominfer.logic import Action, Domain, Parameter, Predicate, Type
from tests.conftest import gripper_domain, lifted


def test_domain_validates_literals() -> None:
    p = Predicate("clear", (Parameter("x"),))
    with pytest.raises(LogicError, match="undeclared predicate 'holding'"):
        Domain("d", [], [p], [Action("pick", (Parameter("o"),), {lifted("holding ?o")})])
    with pytest.raises(LogicError, match="has 2 arguments, clear takes 1"):
        Domain(
            "d", [], [p], [Action("a", (Parameter("o"), Parameter("u")), {lifted("clear ?o ?u")})]
        )


def test_domain_validates_types() -> None:
    with pytest.raises(UnknownNameError, match="unknown type 'block'"):
        Domain("d", [], [Predicate("clear", (Parameter("x", "block"),))], [])
    with pytest.raises(UnknownNameError, match="unknown type 'ball'"):
        Domain("d", [Type("room")], [], [Action("go", (Parameter("b", "ball"),))])


def test_domain_rejects_duplicates() -> None:
    with pytest.raises(LogicError, match="declared twice"):
        Domain("d", [], [Predicate("p"), Predicate("p")], [])


def test_lookups_list_known_names() -> None:
    d = gripper_domain()
    assert d.action("move").arity == 2
    with pytest.raises(UnknownNameError, match="known actions: drop, move, pick"):
        d.action("fly")
    with pytest.raises(UnknownNameError, match="known predicates: at, at_robot"):
        d.predicate("nothing")


def test_restrict_drops_removed_predicates_and_actions() -> None:
    d = gripper_domain()
    r = d.restrict({"at", "at_robot", "carrying"}, {"pick", "drop"})
    assert r.predicate_names == {"at", "at_robot", "carrying"}
    assert r.action_names == {"pick", "drop"}
    pick = r.action("pick")
    assert pick.preconditions == {lifted("at ?b ?r"), lifted("at_robot ?r")}
    assert pick.delete_effects == {lifted("at ?b ?r")}
    drop = r.action("drop")
    assert drop.negative_preconditions == frozenset()
    for action in r.actions:
        for atom in action.literals():
            assert atom.predicate in r.predicate_names
    assert r.types == d.types
    assert r.size() == 5


def test_restrict_is_exact_and_composes() -> None:
    d = gripper_domain()
    full = d.restrict(d.predicate_names, d.action_names)
    assert full == d
    once = d.restrict({"at", "free"}, {"pick"})
    twice = d.restrict({"at", "free", "carrying"}, {"pick", "drop"}).restrict(
        {"at", "free"}, {"pick"}
    )
    assert once == twice
    assert hash(once) == hash(twice)


def test_restrict_rejects_unknown_names() -> None:
    with pytest.raises(UnknownNameError, match="unknown predicate 'ghost'"):
        gripper_domain().restrict({"ghost"}, set())
    with pytest.raises(UnknownNameError, match="unknown action 'fly'"):
        gripper_domain().restrict(set(), {"fly"})


def test_domains_deduplicate_and_sort() -> None:
    d = gripper_domain()
    candidates = [
        d.restrict({"at"}, {"pick"}),
        d,
        d.restrict({"at"}, {"pick"}),
        d.restrict(set(), set()),
    ]
    assert len(set(candidates)) == 3
    ordered = sorted(candidates)
    assert ordered == sorted(reversed(candidates))


def test_with_actions_replaces_by_name() -> None:
    d = gripper_domain()
    bare = d.action("pick").signature()
    d2 = d.with_actions([bare])
    assert d2.action("pick") == bare
    assert d2.action("move") == d.action("move")
