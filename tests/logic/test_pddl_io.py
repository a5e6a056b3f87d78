from __future__ import annotations

import string
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from dominfer.errors import PDDLError
from dominfer.logic import (
    Action,
    Atom,
    Domain,
    LiftedAtom,
    Object,
    Parameter,
    Predicate,
    Problem,
    Type,
)
from dominfer.logic.pddl_io import (
    domain_from_pddl,
    domain_to_pddl,
    problem_from_pddl,
    problem_to_pddl,
    read_domain,
    read_problem,
    write_domain,
    write_problem,
)
from tests.conftest import gripper_domain, gripper_problem


def test_domain_round_trip(tmp_path: Path) -> None:
    d = gripper_domain()
    text = domain_to_pddl(d)
    assert ":negative-preconditions" in text
    assert "(not (at_robot ?to))" in text
    assert domain_from_pddl(text) == d
    write_domain(tmp_path / "d.pddl", d)
    assert read_domain(tmp_path / "d.pddl") == d


def test_problem_round_trip(tmp_path: Path) -> None:
    p = gripper_problem(3)
    assert problem_from_pddl(problem_to_pddl(p)) == p
    write_problem(tmp_path / "p.pddl", p)
    assert read_problem(tmp_path / "p.pddl") == p


def test_negative_goal_round_trip() -> None:
    p = Problem(
        "p", "d", [Object("a")], [Atom("x", ("a",))], [Atom("y", ("a",))], [Atom("x", ("a",))]
    )
    assert problem_from_pddl(problem_to_pddl(p)) == p


def test_writing_is_deterministic() -> None:
    assert domain_to_pddl(gripper_domain()) == domain_to_pddl(gripper_domain())
    assert problem_to_pddl(gripper_problem(4)) == problem_to_pddl(gripper_problem(4))


def test_object_type_is_written_untyped_and_read_back() -> None:
    d = Domain(
        "d",
        [],
        [Predicate("p", (Parameter("x"),))],
        [Action("a", (Parameter("x"),), {LiftedAtom("p", ("x",))})],
    )
    text = domain_to_pddl(d)
    assert "- object" not in text.split(":predicates", 1)[1]
    assert domain_from_pddl(text) == d


def test_names_are_read_in_lower_case() -> None:
    text = (
        "(define (domain D) (:requirements :strips) (:predicates (P ?X))"
        " (:action A :parameters (?X) :precondition (P ?X) :effect (not (P ?X))))"
    )
    d = domain_from_pddl(text)
    assert d.name == "d"
    assert d.action("a").delete_effects == {LiftedAtom("p", ("x",))}


def test_syntax_error_names_file_line_and_column(tmp_path: Path) -> None:
    path = tmp_path / "broken.pddl"
    path.write_text(
        "(define (domain x)\n  (:predicates (a))\n  (:action b :parameters ()\n"
        "   :precondition (and (a)\n   :effect (and )))\n"
    )
    with pytest.raises(PDDLError) as err:
        read_domain(path)
    assert err.value.source == str(path)
    assert err.value.line == 5
    assert f"{path}:5:" in str(err.value)


def test_undeclared_predicate_names_file_and_line(tmp_path: Path) -> None:
    path = tmp_path / "undeclared.pddl"
    path.write_text(
        "(define (domain x)\n (:predicates (a))\n (:action b :parameters ()\n"
        "  :precondition (and (zz))\n  :effect (and )))\n"
    )
    with pytest.raises(PDDLError, match="undeclared predicate 'zz'") as err:
        read_domain(path)
    assert err.value.line == 4


def test_unsupported_fragment_is_refused() -> None:
    text = (
        "(define (domain x) (:requirements :strips :disjunctive-preconditions)"
        " (:predicates (a) (b)) (:action c :parameters () :precondition (or (a) (b)) :effect (a)))"
    )
    with pytest.raises(PDDLError, match="not a literal"):
        domain_from_pddl(text, "or.pddl")


def test_missing_file_is_a_pddl_error(tmp_path: Path) -> None:
    with pytest.raises(PDDLError, match=r"nope\.pddl: cannot read file"):
        read_problem(tmp_path / "nope.pddl")


def test_failed_write_keeps_the_old_file(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    path = tmp_path / "d.pddl"
    write_domain(path, gripper_domain())
    before = path.read_text()

    def boom(_: Domain) -> str:
        raise PDDLError("simulated failure")

    monkeypatch.setattr("dominfer.logic.pddl_io.domain_to_pddl", boom)
    with pytest.raises(PDDLError):
        write_domain(path, gripper_domain())
    assert path.read_text() == before
    assert [p.name for p in tmp_path.iterdir()] == ["d.pddl"]


# --- property: any domain the core can hold survives write → parse -------------------------------

_names = st.text(string.ascii_lowercase, min_size=1, max_size=6).map(lambda s: "n" + s)


@st.composite
def domains(draw: st.DrawFn) -> Domain:
    type_names = draw(st.lists(_names, max_size=3, unique=True))
    types = []
    for i, name in enumerate(type_names):
        parent = draw(st.sampled_from(["object", *type_names[:i]]))
        types.append(Type("typ_" + name, "typ_" + parent if parent != "object" else "object"))
    type_pool = ["object", *(t.name for t in types)]
    preds = []
    for name in draw(st.lists(_names, min_size=1, max_size=4, unique=True)):
        arity = draw(st.integers(0, 3))
        preds.append(
            Predicate(
                "pred_" + name,
                tuple(Parameter(f"v{i}", draw(st.sampled_from(type_pool))) for i in range(arity)),
            )
        )
    actions = []
    for name in draw(st.lists(_names, max_size=3, unique=True)):
        params = tuple(
            Parameter(f"x{i}", draw(st.sampled_from(type_pool)))
            for i in range(draw(st.integers(0, 3)))
        )
        atoms = [
            LiftedAtom(
                p.name,
                tuple(draw(st.sampled_from([q.name for q in params])) for _ in range(p.arity)),
            )
            for p in preds
            if params or p.arity == 0
        ]
        pools = [draw(st.sets(st.sampled_from(atoms))) if atoms else set() for _ in range(4)]
        actions.append(
            Action("act_" + name, params, pools[0], pools[1] - pools[0], pools[2], pools[3])
        )
    return Domain("dom", types, preds, actions)


@settings(max_examples=60, deadline=None)
@given(domains())
def test_any_domain_round_trips(d: Domain) -> None:
    assert domain_from_pddl(domain_to_pddl(d)) == d


@st.composite
def problems(draw: st.DrawFn) -> Problem:
    names = draw(st.lists(_names, min_size=1, max_size=5, unique=True))
    objects = [Object("o" + n, draw(st.sampled_from(["object", "ta", "tb"]))) for n in names]
    obj_names = [o.name for o in objects]
    atom = st.builds(
        lambda p, args: Atom(p, tuple(args)),
        st.sampled_from(["pa", "pb", "pc"]),
        st.lists(st.sampled_from(obj_names), max_size=2),
    )
    goal = draw(st.sets(atom, max_size=4))
    neg = draw(st.sets(atom, max_size=2)) - goal
    return Problem("prob", "dom", objects, draw(st.sets(atom, max_size=6)), goal, neg)


@settings(max_examples=60, deadline=None)
@given(problems())
def test_any_problem_round_trips(p: Problem) -> None:
    assert problem_from_pddl(problem_to_pddl(p)) == p


def test_explicit_object_type_is_read(tmp_path: Path) -> None:
    text = (
        "(define (domain x) (:requirements :strips :typing) (:types t - object)\n"
        "(:predicates (p ?a - object ?b - t))\n"
        "(:action a :parameters (?q - object ?b - t)"
        " :precondition (p ?q ?b) :effect (not (p ?q ?b))))"
    )
    d = domain_from_pddl(text)
    assert d.predicate("p").types == ("object", "t")
    assert d.action("a").parameters == (Parameter("q", "object"), Parameter("b", "t"))
    assert "dominfer" not in domain_to_pddl(d)


def test_a_failed_parse_does_not_break_the_next_one() -> None:
    good = domain_to_pddl(gripper_domain())
    broken = good.replace("(and ", "(and )) (:bogus ", 1)
    with pytest.raises(PDDLError):
        domain_from_pddl(broken, "broken.pddl")
    assert domain_from_pddl(good) == gripper_domain()
