"""Trajectory files: both variants written and read back, types inferred, bad input located."""

from __future__ import annotations

from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from dominfer.errors import LogicError, PDDLError, PlanValidationError
from dominfer.logic import (
    Action,
    Atom,
    Domain,
    GroundAction,
    Object,
    Parameter,
    Plan,
    Predicate,
    Type,
)
from dominfer.logic.trajectory_file import (
    SymbolicTrajectory,
    groundings,
    infer_objects,
    read_trajectory,
    trajectory_from_text,
    trajectory_to_text,
    write_trajectory,
)
from tests.conftest import gripper_domain
from tests.planning.blocksworld import blocksworld_domain

BW = blocksworld_domain()

UNSTACK = """; b1 on b2, then picked off
(:trajectory
  (:objects b1 b2 - block)
  (:init (clear b1) (on b1 b2) (ontable b2) (handempty))
  (:action (unstack b1 b2))
  (:state (holding b1) (clear b2) (ontable b2)))
"""


def unstack_trajectory() -> SymbolicTrajectory:
    return SymbolicTrajectory(
        [Object("b1", "block"), Object("b2", "block")],
        [
            {Atom("clear", ("b1",)), Atom("on", ("b1", "b2")), Atom("ontable", ("b2",))}
            | {Atom("handempty")},
            {Atom("holding", ("b1",)), Atom("clear", ("b2",)), Atom("ontable", ("b2",))},
        ],
        [GroundAction("unstack", ("b1", "b2"))],
    )


def test_reads_the_format_with_objects() -> None:
    trajectory = trajectory_from_text(UNSTACK, "unstack.traj", BW)
    assert trajectory == unstack_trajectory()
    (step,) = trajectory.steps
    assert step.action == GroundAction("unstack", ("b1", "b2"))
    assert step.pre == trajectory.initial_state and step.post == trajectory.final_state
    assert trajectory.object_type("b1") == "block"
    # the domain is only needed to check; without one the declared objects are taken as they are
    assert trajectory_from_text(UNSTACK) == trajectory


def test_reads_the_variant_without_objects_typing_them_from_the_domain() -> None:
    text = """(:TRAJECTORY (:state (Clear b1) (on b1 b2) (ontable b2) (handempty))
                 (:action (UNSTACK b1 b2))
                 (:state (holding b1) (clear b2) (ontable b2)))"""
    assert trajectory_from_text(text, "v.traj", BW) == unstack_trajectory()


def test_the_most_specific_slot_type_wins() -> None:
    types = [Type("ball"), Type("heavy", "ball")]
    preds = [
        Predicate("round", (Parameter("x", "ball"),)),
        Predicate("big", (Parameter("x", "heavy"),)),
    ]
    domain = Domain("d", types, preds)
    text = "(:trajectory (:state (round a) (round b) (big b)))"
    trajectory = trajectory_from_text(text, "t", domain)
    assert trajectory.object_type("a") == "ball"
    assert trajectory.object_type("b") == "heavy"


def test_an_object_of_conflicting_types_is_located() -> None:
    types = [Type("room"), Type("ball")]
    preds = [
        Predicate("in", (Parameter("r", "room"),)),
        Predicate("carrying", (Parameter("b", "ball"),)),
    ]
    domain = Domain("d", types, preds)
    text = "(:trajectory\n  (:state (in x))\n  (:action (noop))\n  (:state (carrying x)))"
    with pytest.raises(PDDLError, match=r"unknown action 'noop'"):
        trajectory_from_text(text, "c.traj", domain)
    text = "(:trajectory\n  (:state (in x)\n     (carrying x)))"
    with pytest.raises(PDDLError) as info:
        trajectory_from_text(text, "c.traj", domain)
    message = str(info.value)
    assert message.startswith("c.traj:3:6: the type of object 'x' conflicts")
    assert "(in x) at 2:11 makes it a room" in message and "a ball" in message


@pytest.mark.parametrize(
    ("text", "where", "what"),
    [
        ("", "t.traj:", "the text is empty"),
        ("(:plan (:state))", "t.traj:1:1:", "expected (:trajectory …)"),
        ("(:trajectory (:state)) (:trajectory)", "t.traj:1:24:", "text after the trajectory"),
        ("(:trajectory\n  (:state (clear b1)", "t.traj:2:3:", "'(' is never closed"),
        ("(:trajectory (:state)))", "t.traj:1:23:", "unexpected ')'"),
        ("(:trajectory)", "t.traj:1:1:", "has no state"),
        ("(:trajectory (:state) (:state))", "t.traj:1:23:", "expected an action here"),
        ("(:trajectory (:action (pick-up b1)))", "t.traj:1:14:", "expected a state here"),
        ("(:trajectory (:state (clear b1)) (:action (pick-up b1)))", "t.traj:1:34:", "ends with"),
        ("(:trajectory (:state) (:action (pick-up b1)) (:init))", "t.traj:1:46:", "first state"),
        (
            "(:trajectory (:state (clear b1) (not (clear b1))))",
            "t.traj:1:33:",
            "listed both true and false",
        ),
        ("(:trajectory (:state (not (clear b1) (clear b2))))", "t.traj:1:22:", "(not (name"),
        ("(:trajectory (:state (not (not (clear b1)))))", "t.traj:1:27:", "not a negative"),
        ("(:trajectory (:state (clear (b1))))", "t.traj:1:29:", "must be object names"),
        ("(:trajectory (:state (clear b1) (tall b1)))", "t.traj:1:33:", "unknown predicate 'tall'"),
        ("(:trajectory (:state (on b1)))", "t.traj:1:22:", "on takes 2 arguments, got 1"),
        ("(:trajectory (:state) (:action (stack b1)) (:state))", "t.traj:1:32:", "takes 2"),
        ("(:trajectory (:state) (:action) (:state))", "t.traj:1:23:", "expected one action"),
        ("(:trajectory (:state) (:objects b1))", "t.traj:1:23:", "must come first"),
        ("(:trajectory (:foo))", "t.traj:1:14:", "expected (:init …), (:state …)"),
        ("(:trajectory (:objects b1 - block b1 - block) (:init))", "t.traj:1:35:", "twice"),
        ("(:trajectory (:objects b1 -) (:init))", "t.traj:1:27:", "followed by a type"),
        ("(:trajectory (:objects - block) (:init))", "t.traj:1:24:", "must follow object"),
        ("(:trajectory (:objects b1 - (either a b)) (:init))", "t.traj:1:27:", "type name"),
        ("(:trajectory (:objects b1 - ball) (:init))", "t.traj:1:29:", "type 'ball', which"),
        ("(:trajectory (:objects b1 - block) (:init (clear b9)))", "t.traj:1:43:", "b9"),
        ("(:trajectory (:objects b1) (:init (clear b1)))", "t.traj:1:35:", "b1 is declared a"),
        ("(:trajectory (:objects B_1! - block) (:init))", "t.traj:1:24:", "not a valid name"),
    ],
)
def test_bad_input_names_file_line_and_column(text: str, where: str, what: str) -> None:
    with pytest.raises(PDDLError) as info:
        trajectory_from_text(text, "t.traj", BW)
    first = str(info.value).splitlines()[0]
    assert first.startswith(where), first
    assert what in first, first


def test_the_variant_needs_a_domain() -> None:
    with pytest.raises(PDDLError, match="no \\(:objects …\\): give the domain"):
        trajectory_from_text("(:trajectory (:state (clear b1)))", "t.traj")


def test_the_context_points_at_the_column() -> None:
    with pytest.raises(PDDLError) as info:
        trajectory_from_text("(:trajectory\n   (:state (tall b1)))", "t.traj", BW)
    lines = str(info.value).splitlines()
    assert lines[1:] == ["   (:state (tall b1)))", "           ^"]


def test_operator_colon_is_read_as_an_action() -> None:
    text = UNSTACK.replace("(:action (unstack b1 b2))", "(operator: (unstack b1 b2))")
    assert trajectory_from_text(text, "t", BW) == unstack_trajectory()


def test_the_value_is_validated() -> None:
    objs = [Object("b1", "block")]
    with pytest.raises(LogicError, match="needs 2 states, got 1"):
        SymbolicTrajectory(objs, [set()], [GroundAction("pick-up", ("b1",))])
    with pytest.raises(LogicError, match="at least one state"):
        SymbolicTrajectory(objs, [])
    with pytest.raises(LogicError, match="undeclared object 'b2'"):
        SymbolicTrajectory(objs, [{Atom("clear", ("b2",))}])
    with pytest.raises(LogicError, match="declared twice"):
        SymbolicTrajectory([*objs, *objs], [set()])
    ball = [Object("b1", "ball")]
    with pytest.raises(LogicError, match="b1 is a ball, expected a room"):
        SymbolicTrajectory(ball, [{Atom("at_robot", ("b1",))}]).check_against(gripper_domain())
    with pytest.raises(LogicError, match="unknown type 'block'"):
        SymbolicTrajectory(objs, [set()]).check_against(gripper_domain())


def test_infer_objects_names_the_conflict() -> None:
    states = [{Atom("at_robot", ("x",)), Atom("carrying", ("x",))}]
    with pytest.raises(LogicError, match="'x' conflicts"):
        infer_objects(states, [], gripper_domain())
    typed = infer_objects(
        [{Atom("at", ("b", "r"))}], [GroundAction("pick", ("b", "r"))], gripper_domain()
    )
    assert typed == (Object("b", "ball"), Object("r", "room"))


def test_writes_deterministic_text_in_both_variants() -> None:
    trajectory = unstack_trajectory()
    assert trajectory_to_text(trajectory) == (
        "(:trajectory\n"
        "  (:objects b1 b2 - block)\n"
        "  (:init (clear b1) (handempty) (on b1 b2) (ontable b2))\n"
        "  (:action (unstack b1 b2))\n"
        "  (:state (clear b2) (holding b1) (ontable b2))\n"
        ")\n"
    )
    variant = trajectory_to_text(trajectory, with_objects=False)
    assert "(:objects" not in variant and variant.startswith("(:trajectory\n  (:state (clear b1)")


def test_untyped_objects_are_written_last_without_a_type() -> None:
    trajectory = SymbolicTrajectory([Object("p"), Object("b1", "block")], [{Atom("x", ("p",))}])
    assert "(:objects b1 - block p)" in trajectory_to_text(trajectory)
    assert trajectory_from_text(trajectory_to_text(trajectory)) == trajectory


def test_file_round_trip_is_atomic(tmp_path: Path) -> None:
    path = tmp_path / "t.traj"
    write_trajectory(path, unstack_trajectory())
    assert read_trajectory(path, BW) == unstack_trajectory()
    assert [p.name for p in tmp_path.iterdir()] == ["t.traj"]
    with pytest.raises(PDDLError, match=r"nowhere.traj: cannot read trajectory file"):
        read_trajectory(tmp_path / "nowhere.traj")
    (tmp_path / "bin.traj").write_bytes(b"\xff\xfe(")
    with pytest.raises(PDDLError, match="not a UTF-8"):
        read_trajectory(tmp_path / "bin.traj")


# --- round trips of random trajectories --------------------------------------------------------

TYPES = [Type("thing"), Type("box", "thing"), Type("room")]
PREDICATES = [
    Predicate("in", (Parameter("t", "thing"), Parameter("r", "room"))),
    Predicate("open", (Parameter("b", "box"),)),
    Predicate("light", (Parameter("r", "room"),)),
    Predicate("ready"),
]
MOVE = Action("move", (Parameter("t", "thing"), Parameter("r", "room")))
DOMAIN = Domain("toy", TYPES, PREDICATES, [MOVE])


@st.composite
def trajectories(draw: st.DrawFn) -> SymbolicTrajectory:
    """Random states over boxes and rooms, and moves of boxes to rooms between them."""
    n_box, n_room = draw(st.integers(1, 3)), draw(st.integers(1, 3))
    boxes, rooms = [f"box{i}" for i in range(n_box)], [f"room{i}" for i in range(n_room)]
    atoms = [Atom("ready")]
    atoms += [Atom("in", (b, r)) for b in boxes for r in rooms]
    atoms += [Atom("open", (b,)) for b in boxes] + [Atom("light", (r,)) for r in rooms]
    n = draw(st.integers(0, 4))
    states = [draw(st.sets(st.sampled_from(atoms))) for _ in range(n + 1)]
    moves = st.tuples(st.sampled_from(boxes), st.sampled_from(rooms))
    actions = [GroundAction("move", draw(moves)) for _ in range(n)]
    objects = [Object(b, "box") for b in boxes] + [Object(r, "room") for r in rooms]
    return SymbolicTrajectory(objects, states, actions)


@settings(max_examples=60, deadline=None)
@given(trajectories())
def test_round_trip_with_objects(trajectory: SymbolicTrajectory) -> None:
    assert trajectory_from_text(trajectory_to_text(trajectory)) == trajectory
    assert trajectory_from_text(trajectory_to_text(trajectory), "t", DOMAIN) == trajectory


@st.composite
def partial_trajectories(draw: st.DrawFn) -> SymbolicTrajectory:
    """Random trajectories with a random share of every state's groundings not observed."""
    full = draw(trajectories())
    every = sorted(groundings(DOMAIN, full.objects))
    unknown = [draw(st.sets(st.sampled_from(every))) - s for s in full.states]
    return SymbolicTrajectory(full.objects, full.states, full.actions, unknown)


@settings(max_examples=60, deadline=None)
@given(partial_trajectories())
def test_round_trip_with_negative_literals(trajectory: SymbolicTrajectory) -> None:
    text = trajectory_to_text(trajectory, domain=DOMAIN)
    assert ("(not (" in text) == any(
        groundings(DOMAIN, trajectory.objects) - s - u
        for s, u in zip(trajectory.states, trajectory.unknown, strict=True)
    )
    assert trajectory_from_text(text, "t", DOMAIN, "partial") == trajectory
    # read closed-world, the same text has no unknowns: the unlisted atoms are false
    closed = trajectory_from_text(text, "t", DOMAIN)
    assert closed.states == trajectory.states and not closed.partial


def test_negative_literals_read_both_ways() -> None:
    text = """(:trajectory (:objects b1 b2 - block)
      (:init (clear b1) (on b1 b2) (not (holding b1)) (not (holding b2)) (not (clear b2)))
      (:action (unstack b1 b2))
      (:state (holding b1) (clear b2) (not (on b1 b2))))"""
    full = trajectory_from_text(text, "t.traj", BW)
    assert full.states[0] == {Atom("clear", ("b1",)), Atom("on", ("b1", "b2"))}
    assert not full.partial
    partial = trajectory_from_text(text, "t.traj", BW, "partial")
    assert partial.states == full.states
    # ontable(b2) and handempty() were listed neither way: unknown; holding(b2) was false
    assert {Atom("ontable", ("b2",)), Atom("handempty")} <= partial.unknown[0]
    assert Atom("holding", ("b2",)) not in partial.unknown[0] | partial.states[0]
    (step,) = partial.steps
    assert step.pre_unknown == partial.unknown[0] and step.post_unknown == partial.unknown[1]
    assert Atom("on", ("b1", "b2")) not in partial.unknown[1]
    with pytest.raises(PDDLError, match="needs the domain"):
        trajectory_from_text(text, "t.traj", None, "partial")
    with pytest.raises(LogicError, match="needs the domain"):
        trajectory_to_text(partial)


@settings(max_examples=60, deadline=None)
@given(trajectories())
def test_round_trip_of_the_variant(trajectory: SymbolicTrajectory) -> None:
    # Without (:objects …) only the objects named somewhere survive, typed by their slots.
    back = trajectory_from_text(trajectory_to_text(trajectory, with_objects=False), "t", DOMAIN)
    assert (back.states, back.actions) == (trajectory.states, trajectory.actions)
    named = {o for s in trajectory.states for a in s for o in a.objects}
    named |= {o for a in trajectory.actions for o in a.objects}
    assert {o.name for o in back.objects} == named
    for o in back.objects:  # a box fills "thing" slots and maybe "box" ones: the latter wins
        in_box_slot = any(Atom("open", (o.name,)) in s for s in trajectory.states)
        expected = "room" if o.name.startswith("room") else "box" if in_box_slot else "thing"
        assert o.type == expected
    if all(o.type != "thing" for o in back.objects) and len(back.objects) == len(
        trajectory.objects
    ):
        assert back == trajectory


TOKENS = ["(", ")", ":trajectory", ":objects", ":init", ":state", ":action", "operator:", "-"]
TOKENS += ["block", "b1", "b2", "clear", "on", "handempty", "pick-up", "stack", "not", ";", "\n"]


@settings(max_examples=300, deadline=None)
@given(st.lists(st.sampled_from(TOKENS), max_size=30))
def test_any_text_parses_or_raises_a_pddl_error_naming_the_file(tokens: list[str]) -> None:
    text = "(:trajectory " + " ".join(tokens)
    for domain in (None, BW):
        try:
            trajectory = trajectory_from_text(text, "f.traj", domain)
        except PDDLError as exc:
            assert str(exc).startswith("f.traj")
        else:
            assert trajectory_from_text(trajectory_to_text(trajectory)) == trajectory


def test_a_trajectory_of_the_true_domain_replays_as_a_plan() -> None:
    trajectory = unstack_trajectory()
    problem = trajectory.problem("unstack", BW.name)
    states = Plan(trajectory.actions).replay(BW, problem)
    assert states == trajectory.states
    broken = SymbolicTrajectory(
        trajectory.objects, [trajectory.final_state] * 2, trajectory.actions
    )
    with pytest.raises(PlanValidationError, match="missing"):
        Plan(broken.actions).replay(BW, broken.problem("broken", BW.name))
