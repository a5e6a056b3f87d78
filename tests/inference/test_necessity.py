"""Views of an action at the decision points, and the chances they give a literal."""

from __future__ import annotations

from dataclasses import dataclass

from dominfer.inference.necessity import (
    Chances,
    Observations,
    View,
    chances,
    holds_everywhere,
    slot_fits,
    typed_fits,
    views,
)
from dominfer.logic import Action, Atom, GroundAction, LiftedAtom, State
from dominfer.logic.terms import Type, TypeHierarchy
from tests.planning.blocksworld import blocksworld_domain


@dataclass(frozen=True)
class Step:
    action: GroundAction
    pre: State
    post: State
    pre_unknown: State = frozenset()
    post_unknown: State = frozenset()


def atoms(*texts: str) -> State:
    return frozenset(Atom.parse(t) for t in texts)


def lifted(predicate: str, *variables: str) -> LiftedAtom:
    return LiftedAtom(predicate, variables)


STACK = blocksworld_domain().action("stack").signature()
TOWER = atoms("holding(a)", "clear(b)", "on(b,c)", "ontable(c)")
STEPS = [
    Step(GroundAction("stack", ("a", "b")), TOWER, atoms("on(a,b)", "on(b,c)")),
    Step(GroundAction("unstack", ("a", "b")), atoms("on(a,b)", "on(b,c)"), TOWER),
    Step(GroundAction("put-down", ("a",)), TOWER, atoms("ontable(a)", "on(b,c)")),
]


def _observations() -> Observations:
    return Observations.from_steps([(None, STEPS)], lambda _o, _t: True)


def test_decision_points_count_visits_and_what_was_taken() -> None:
    points = {p.state: p for p in _observations().points}
    assert set(points) == {TOWER, atoms("on(a,b)", "on(b,c)")}
    tower = points[TOWER]
    assert tower.visits == 2 and tower.objects == ("a", "b", "c")
    assert tower.taken == {
        GroundAction("stack", ("a", "b")): 1,
        GroundAction("put-down", ("a",)): 1,
    }


def test_views_bind_distinct_objects_under_which_the_core_holds() -> None:
    seen = views(_observations(), STACK, [lifted("holding", "x")], frozenset({"clear", "on"}))
    assert seen is not None
    # x = a (the only held block) and y = b or c, never a again
    by_atoms = {v.atoms: v for v in seen}
    assert len(seen) == 2
    onto_b = by_atoms[frozenset({lifted("clear", "y")})]
    assert (onto_b.visits, onto_b.taken) == (2, 1)
    onto_c = by_atoms[frozenset()]  # c is covered
    assert (onto_c.visits, onto_c.taken) == (2, 0)
    # without a core: every pair of distinct blocks at both points
    assert len(views(_observations(), STACK, [], frozenset({"on"})) or []) == 2 * 6


def test_chances_count_the_views_for_and_against_a_literal() -> None:
    clear_y = lifted("clear", "y")
    seen = [
        View(frozenset({clear_y}), visits=3, taken=2),  # the whole precondition held
        View(frozenset(), visits=4, taken=0),  # only the rest held: 4 untaken chances
    ]
    c = chances(seen, clear_y, True, frozenset())
    assert c == Chances(within=3, taken=2, against=4)
    assert not c.redundant
    assert c.probability == (3 / 7) ** 2
    # as a negative precondition the roles swap
    assert chances(seen, clear_y, False, frozenset()) == Chances(4, 0, 1)
    # views where the rest does not hold say nothing
    assert chances(seen, clear_y, True, frozenset({lifted("holding", "x")})) == Chances(0, 0, 0)
    assert Chances(2, 2, 0).redundant and Chances(2, 2, 0).probability == 1.0


def test_holds_everywhere_asks_every_binding_of_the_atom_s_variables() -> None:
    obs = _observations()
    assert not holds_everywhere(obs, STACK, lifted("clear", "y"))
    connected = [
        Step(
            GroundAction("move", ("r1", "r2")),
            atoms("connected(r1,r2)", "connected(r2,r1)", "at(r1)"),
            atoms("connected(r1,r2)", "connected(r2,r1)", "at(r2)"),
        )
    ]
    rooms = Observations.from_steps([(None, connected)], lambda _o, _t: True)
    move = Action("move", STACK.parameters)
    assert holds_everywhere(rooms, move, lifted("connected", "x", "y"))
    assert not holds_everywhere(rooms, move, lifted("at", "y"))


def test_objects_fit_by_declared_type_or_by_the_slots_they_fill() -> None:
    hierarchy = TypeHierarchy([Type("room"), Type("ball"), Type("heavy", "ball")])
    fits = typed_fits({"b1": "heavy", "r1": "room"}, hierarchy)
    assert fits("b1", "ball") and fits("b1", "object") and not fits("b1", "room")
    assert fits("stranger", "object") and not fits("stranger", "ball")
    step = Step(GroundAction("pick", ("b1", "r1")), atoms("at(b1,r1)"), atoms("carry(b1)"))
    by_slot = slot_fits(
        [step],
        {"at": ("ball", "room"), "carry": ("heavy",)},
        {"pick": ("ball", "room")},
        hierarchy,
    )
    assert by_slot("b1", "ball") and by_slot("b1", "heavy") and not by_slot("b1", "room")
    assert by_slot("r1", "room") and not by_slot("r1", "ball")
