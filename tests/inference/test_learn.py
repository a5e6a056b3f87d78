"""Learning classical domains back from random-walk and plan traces of the true domain."""

from __future__ import annotations

import pytest

from dominfer.errors import InferenceError
from dominfer.inference.learn import (
    PARTS,
    LearnResult,
    PartScore,
    compare,
    learn_from_trajectories,
    learn_from_transitions,
    learn_report,
)
from dominfer.logic import (
    Action,
    Atom,
    Domain,
    GroundAction,
    LiftedAtom,
    Object,
    Parameter,
    Predicate,
    Problem,
)
from dominfer.logic.trajectory_file import SymbolicTrajectory
from dominfer.planning import PlannerConfig, PlanStatus, solve
from tests.conftest import gripper_domain
from tests.inference.classical import (
    BY_NAME,
    DOMAINS,
    Classical,
    ground_operators,
    lights_domain,
    lights_problem,
    random_walk,
    training_traces,
)

NAMES = [d.name for d in DOMAINS]
_CACHE: dict[str, tuple[list[SymbolicTrajectory], LearnResult]] = {}


def learned(name: str) -> tuple[list[SymbolicTrajectory], LearnResult]:
    """Training traces of a domain and what was learned from them (computed once per run)."""
    if name not in _CACHE:
        classical = BY_NAME[name]
        traces = training_traces(classical)
        _CACHE[name] = (traces, learn_from_trajectories(classical.domain(), traces))
    return _CACHE[name]


@pytest.mark.parametrize("name", NAMES)
def test_learned_actions_against_the_true_ones(name: str) -> None:
    traces, result = learned(name)
    truth = BY_NAME[name].domain()
    scores = compare(result.domain, truth)
    print(f"\n{name}: {result.trajectories} traces, {result.transitions} steps")
    for s in scores:
        e = result.action_evidence(s.action)
        print(
            f"  {s.action:15s} {e.instances:3d} instances ({e.skipped} skipped)  "
            f"pre P {s.preconditions.precision:.2f} R {s.preconditions.recall:.2f}  "
            f"not-pre P {s.negative_preconditions.precision:.2f} "
            f"R {s.negative_preconditions.recall:.2f}  "
            f"eff P {s.effect.precision:.2f} R {s.effect.recall:.2f}  extra {list(s.extra)}"
            f"  missing {list(s.missing)}"
        )
        assert e.instances > 0, f"{s.action} never ran in the traces"
        # a true positive precondition held before every instance, so it is always kept
        assert s.preconditions.recall == 1.0, s.missing
        # on traces of a STRIPS domain, what changed every time is exactly the effects
        assert (s.effect.precision, s.effect.recall) == (1.0, 1.0), (s.extra, s.missing)
    steps = [step for t in traces for step in t.steps]
    for action in result.domain.actions:
        for step in steps:
            if step.action.name != action.name or len(set(step.action.objects)) < action.arity:
                continue
            op = action.instantiate(step.action.objects)
            # every kept literal is supported by every observed instance
            assert op.preconditions <= step.pre, step.action
            assert not (op.negative_preconditions & step.pre), step.action


def test_a_negative_precondition_on_an_atom_never_added_is_not_learned() -> None:
    # (not (broken ?l)) of flip-up never shows as a change, and atoms that merely never held are
    # not negated (see dominfer.inference.learn): the learned flip-up is more permissive.
    _, result = learned("lights")
    score = {s.action: s for s in compare(result.domain, lights_domain())}["flip-up"]
    assert score.missing == ("negative_preconditions: broken(?l)",)
    assert LiftedAtom("lit", ("l",)) in result.domain.action("flip-up").negative_preconditions


def _reachable_states(classical: Classical, seed: int) -> list[frozenset[Atom]]:
    problem = classical.large(seed)
    return list(random_walk(classical.domain(), problem, 60, seed).states)


@pytest.mark.parametrize(
    "name",
    [
        *[n for n in NAMES if n != "lights"],
        pytest.param(
            "lights",
            marks=pytest.mark.xfail(
                reason="the learned flip-up lacks (not (broken ?l)); see the test above",
                strict=True,
            ),
        ),
    ],
)
def test_learned_actions_apply_exactly_where_the_true_ones_do(name: str) -> None:
    # On states reachable in fresh, larger problems: coincidental literals that were kept must
    # not forbid an action the true domain allows, and missing ones must not allow more.
    classical = BY_NAME[name]
    truth = classical.domain()
    learned_domain = learned(name)[1].domain
    for seed in range(2):
        problem = classical.large(seed)
        true_ops = ground_operators(truth, problem)
        learned_ops = ground_operators(learned_domain, problem)
        pairs = [
            (t, g)
            for t, g in zip(true_ops, learned_ops, strict=True)
            if len(set(t.action.objects)) == len(t.action.objects)  # see the test below
        ]
        for state in _reachable_states(classical, seed):
            for t, g in pairs:
                assert t.applicable(state) == g.applicable(state), (t.action, sorted(state))


@pytest.mark.xfail(
    reason="generator: (not (at ?truck ?loc-to)), negated from the add effect, also forbids "
    "drive-truck(t, l, l, c), which the true domain allows (a no-op)",
    strict=True,
)
def test_repeated_argument_groundings_apply_as_in_the_true_domain() -> None:
    classical = BY_NAME["logistics"]
    truth, learned_domain = classical.domain(), learned("logistics")[1].domain
    problem = classical.large(0)
    state = problem.init
    pairs = zip(
        ground_operators(truth, problem), ground_operators(learned_domain, problem), strict=True
    )
    for t, g in pairs:
        assert t.applicable(state) == g.applicable(state), t.action


def _solve_and_check(name: str, problems: list[Problem]) -> None:
    truth = BY_NAME[name].domain()
    learned_domain = learned(name)[1].domain
    for problem in problems:
        result = solve(learned_domain, problem, PlannerConfig(timeout_s=60))
        assert result.plan is not None, (problem.name, result.summary(), result.message)
        result.plan.replay(truth, problem)  # raises unless valid in the true domain
        print(f"  {problem.name}: {len(result.plan)} steps, valid in the true domain")


@pytest.mark.parametrize("name", [n for n in NAMES if n != "lights"])
def test_the_learned_domain_solves_fresh_larger_problems(name: str) -> None:
    _solve_and_check(name, [BY_NAME[name].large(seed) for seed in range(2)])


def test_learned_lights_solve_problems_without_broken_lights() -> None:
    _solve_and_check("lights", [lights_problem(10, seed, broken=False) for seed in range(2)])


@pytest.mark.xfail(
    reason="plans flip broken lights on: (not (broken ?l)) is not learned", strict=True
)
def test_learned_lights_solve_problems_with_broken_lights() -> None:
    _solve_and_check("lights", [BY_NAME["lights"].large(seed) for seed in range(2)])


# --- the pieces --------------------------------------------------------------------------------


def test_bodies_of_the_given_domain_are_ignored() -> None:
    traces, result = learned("blocksworld")
    truth = BY_NAME["blocksworld"].domain()
    bare = Domain(truth.name, truth.types, truth.predicates, (a.signature() for a in truth.actions))
    assert learn_from_trajectories(bare, traces).domain == result.domain
    assert result.domain.name == truth.name and result.domain.predicates == truth.predicates


def test_more_traces_never_add_a_precondition() -> None:
    traces, result = learned("gripper")
    fewer = learn_from_trajectories(gripper_domain(), traces[:2]).domain
    for action in result.domain.actions:
        assert action.preconditions <= fewer.action(action.name).preconditions
    # the move between rooms keeps connected(?to, ?from) from few traces: all rooms are
    # connected both ways in every problem, so nothing ever shows it is not needed
    assert LiftedAtom("connected", ("to", "from")) in result.domain.action("move").preconditions


def one_way_ring(n_balls: int = 2) -> Problem:
    """Three rooms connected one way round a ring; the balls go from room0 to room2."""
    rooms = [f"room{i}" for i in range(3)]
    init = {Atom("at_robot", ("room0",)), Atom("free")}
    init |= {Atom("connected", (rooms[i], rooms[(i + 1) % 3])) for i in range(3)}
    init |= {Atom("at", (f"ball{b}", "room0")) for b in range(n_balls)}
    goal = {Atom("at", (f"ball{b}", "room2")) for b in range(n_balls)}
    objects = [
        *(Object(r, "room") for r in rooms),
        *(Object(f"ball{b}", "ball") for b in range(n_balls)),
    ]
    return Problem("ring", "gripper", objects, init, goal)


def test_a_coincidental_static_precondition_until_a_trace_contradicts_it() -> None:
    # Every training problem connects its rooms both ways, so move keeps connected(?to, ?from):
    # the learned domain cannot use a one-way corridor that the true domain can.
    traces, result = learned("gripper")
    ring = one_way_ring()
    assert solve(gripper_domain(), ring).plan is not None
    assert solve(result.domain, ring).status is PlanStatus.UNSOLVABLE
    # one walk round a one-way ring shows move without it, and the literal goes
    ring_walk = random_walk(gripper_domain(), one_way_ring(1), 20, 0)
    relearned = learn_from_trajectories(gripper_domain(), [*traces, ring_walk]).domain
    assert LiftedAtom("connected", ("to", "from")) not in relearned.action("move").preconditions
    found = solve(relearned, ring)
    assert found.plan is not None
    found.plan.replay(gripper_domain(), ring)


def test_an_action_never_demonstrated_keeps_its_bare_signature() -> None:
    problem = lights_problem(4, 0, broken=False)  # nothing to repair
    walk = random_walk(lights_domain(), problem, 20, 0)
    result = learn_from_trajectories(lights_domain(), [walk])
    assert result.unseen == ("repair",)
    assert result.domain.action("repair") == lights_domain().action("repair").signature()
    assert result.action_evidence("repair").instances == 0
    assert result.action_evidence("flip-up").instances > 0


def test_repeated_arguments_are_skipped_and_counted() -> None:
    domain = gripper_domain()
    rooms = [Object("a", "room"), Object("b", "room")]
    s0 = {Atom("at_robot", ("a",)), Atom("connected", ("a", "a")), Atom("connected", ("a", "b"))}
    s1 = s0  # move(a, a) deletes and re-adds at_robot(a)
    s2 = {Atom("at_robot", ("b",)), Atom("connected", ("a", "a")), Atom("connected", ("a", "b"))}
    moves = [GroundAction("move", ("a", "a")), GroundAction("move", ("a", "b"))]
    trace = SymbolicTrajectory(rooms, [s0, s1, s2], moves)
    evidence = learn_from_trajectories(domain, [trace]).action_evidence("move")
    assert (evidence.instances, evidence.skipped) == (1, 1)
    assert LiftedAtom("at_robot", ("to",)) in evidence.learned.add_effects


def test_a_trajectory_that_does_not_fit_the_domain_is_refused() -> None:
    ball = [Object("x", "ball")]
    trace = SymbolicTrajectory(ball, [{Atom("at_robot", ("x",))}])
    with pytest.raises(InferenceError, match=r"trajectory 0 does not fit domain gripper.*x is a"):
        learn_from_trajectories(gripper_domain(), [trace])
    with pytest.raises(InferenceError, match=r"'fly'.*known: drop, move, pick"):
        learn_from_transitions(
            gripper_domain(), SymbolicTrajectory([], [set(), set()], [GroundAction("fly")]).steps
        )


def test_compare_matches_parameters_by_position() -> None:
    truth = Action(
        "go", (Parameter("x"),), {LiftedAtom("p", ("x",))}, set(), {LiftedAtom("q", ("x",))}
    )
    renamed = Action(
        "go",
        (Parameter("y"),),
        {LiftedAtom("p", ("y",)), LiftedAtom("r", ())},
        set(),
        {LiftedAtom("q", ("y",))},
    )
    ps = [Predicate("p", (Parameter("a"),)), Predicate("q", (Parameter("a"),)), Predicate("r")]
    (score,) = compare(Domain("d", (), ps, [renamed]), Domain("d", (), ps, [truth]))
    assert score.preconditions == PartScore(learned=2, true=1, correct=1)
    assert (score.preconditions.precision, score.preconditions.recall) == (0.5, 1.0)
    assert score.add_effects.precision == score.add_effects.recall == 1.0
    assert score.extra == ("preconditions: r()",) and score.missing == ()
    assert PartScore(0, 0, 0).precision == PartScore(0, 0, 0).recall == 1.0
    with pytest.raises(InferenceError, match="actions"):
        compare(Domain("d", (), ps, []), Domain("d", (), ps, [truth]))


def test_the_report_lists_instances_and_literals_per_action() -> None:
    _, result = learned("blocksworld")
    scores = compare(result.domain, BY_NAME["blocksworld"].domain())
    value = learn_report(result, ["t1.traj"], scores)
    stack = value["actions"]["stack"]
    assert stack["instances"] == result.action_evidence("stack").instances > 0
    assert stack["preconditions"] == ["(clear ?y)", "(holding ?x)"]
    assert "(on ?x ?y)" in stack["add_effects"]
    assert set(stack["score"]) == {*PARTS, "extra", "missing"}
    assert stack["score"]["add_effects"] == {"precision": 1.0, "recall": 1.0}
    assert value["sources"] == ["t1.traj"] and value["transitions"] == result.transitions
    assert "score" not in learn_report(result)["actions"]["stack"]


def test_observed_negatives_learn_what_was_seen_but_never_before_the_action() -> None:
    classical = BY_NAME["lights"]
    truth = classical.domain()
    traces = training_traces(classical)
    observed = learn_from_trajectories(truth, traces, negatives="observed").domain
    default = learned("lights")[1].domain
    broken = LiftedAtom("broken", ("l",))
    assert broken not in default.action("flip-up").negative_preconditions
    assert broken in observed.action("flip-up").negative_preconditions
    # now the learned domain plans around broken lights, validly in the true domain
    for seed in range(2):
        problem = classical.large(seed)
        result = solve(observed, problem, PlannerConfig(timeout_s=60))
        assert result.plan is not None, result.message
        result.plan.replay(truth, problem)


def test_an_unknown_negative_rule_is_refused() -> None:
    with pytest.raises(InferenceError, match="effects or observed"):
        learn_from_trajectories(BY_NAME["lights"].domain(), [], negatives="all")
