"""Learning classical domains back from random-walk and plan traces of the true domain."""

from __future__ import annotations

import random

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
    learn_summary,
    score_text,
)
from dominfer.inference.operators import LearnConfig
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
    hanoi_domain,
    lights_domain,
    lights_problem,
    mixed_traces,
    random_walk,
    training_traces,
)

NAMES = [d.name for d in DOMAINS]
_CACHE: dict[tuple[str, int], tuple[list[SymbolicTrajectory], LearnResult]] = {}


def learned(name: str, count: int = 10) -> tuple[list[SymbolicTrajectory], LearnResult]:
    """``count`` random-walk and plan traces of a domain (:func:`mixed_traces`) and what was
    learned from them with the defaults (computed once per run)."""
    if (name, count) not in _CACHE:
        classical = BY_NAME[name]
        traces = mixed_traces(classical, count)
        _CACHE[(name, count)] = (traces, learn_from_trajectories(classical.domain(), traces))
    return _CACHE[(name, count)]


# The domains whose four-part scores must reach the best trace learners': the test gripper is
# scored on its own below (its true domain writes negative preconditions that are redundant).
SCORED = [n for n in NAMES if n != "gripper"]


@pytest.mark.parametrize("count", [3, 10])
@pytest.mark.parametrize("name", SCORED)
def test_four_part_precision_and_recall(name: str, count: int) -> None:
    _, result = learned(name, count)
    score = compare(result.domain, BY_NAME[name].domain(), result.unseen)
    assert not score.unobserved
    misses = [(s.action, s.extra, s.missing) for s in score.actions if s.extra or s.missing]
    assert score.precision >= 0.95, misses
    assert score.recall == 1.0, misses
    for part in PARTS:
        counts = score.part(part).counts
        assert counts.correct == counts.true, (part, misses)


@pytest.mark.parametrize("count", [3, 10])
def test_the_test_gripper_misses_only_its_redundant_negatives(count: int) -> None:
    # move's (not (at_robot ?to)) and drop's (not (free)) are true in the written domain but
    # implied by (at_robot ?from) and (carrying ?b) in every state: "needed" drops them, the
    # same rule that drops pick-up's (not (holding ?x)) where the blocksworld has none. Every
    # problem connects all rooms both ways, so move also keeps (connected ?to ?from).
    _, result = learned("gripper", count)
    score = compare(result.domain, gripper_domain(), result.unseen)
    assert score.action("move").missing == ("negative_preconditions: at_robot(?to)",)
    assert score.action("move").extra == ("preconditions: connected(?to,?from)",)
    assert score.action("drop").missing == ("negative_preconditions: free()",)
    assert score.action("pick").missing == score.action("pick").extra == ()
    assert score.precision >= 0.95
    assert score.part("negative_preconditions").counts == PartScore(learned=0, true=2, correct=0)
    assert score.part("preconditions").recall == 1.0
    # with the negated add effects, recall is 1 and precision pays for the redundant ones
    effects = learn_from_trajectories(
        gripper_domain(), learned("gripper", count)[0], config=LearnConfig(negatives="effects")
    )
    effects_score = compare(effects.domain, gripper_domain())
    assert effects_score.recall == 1.0 and effects_score.precision < score.precision


@pytest.mark.parametrize("name", NAMES)
def test_learned_actions_against_the_true_ones(name: str) -> None:
    traces, result = learned(name)
    truth = BY_NAME[name].domain()
    scores = compare(result.domain, truth, result.unseen)
    print(f"\n{name}: {result.trajectories} traces, {result.transitions} steps")
    assert not scores.unobserved, "every action ran in the traces"
    for s in scores.actions:
        e = result.action_evidence(s.action)
        print(
            f"  {s.action:15s} {e.instances:3d} instances ({e.skipped} skipped)  "
            f"pre P {s.preconditions.precision:.2f} R {s.preconditions.recall:.2f}  "
            f"not-pre P {s.negative_preconditions.precision:.2f} "
            f"R {s.negative_preconditions.recall:.2f}  "
            f"eff P {s.effect.precision:.2f} R {s.effect.recall:.2f}  extra {list(s.extra)}"
            f"  missing {list(s.missing)}"
        )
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


def test_a_negative_precondition_that_nothing_else_implies_is_learned() -> None:
    # (not (broken ?l)) of flip-up is on an atom the action never adds: broken lights were seen
    # with their switch down, never flipped, and nothing else in the precondition rules them out
    _, result = learned("lights")
    flip_up = result.domain.action("flip-up")
    assert flip_up == lights_domain().action("flip-up")
    # up and lit rule each other out (a switch is up exactly when its light is lit) and nothing
    # else does: both stay, as in the true domain
    assert {LiftedAtom("up", ("s",)), LiftedAtom("lit", ("l",))} < flip_up.negative_preconditions
    assert not result.action_evidence("flip-up").redundant_negative
    # the negated add effects alone miss it
    effects = learn_from_trajectories(
        lights_domain(), learned("lights")[0], config=LearnConfig(negatives="effects")
    )
    score = compare(effects.domain, lights_domain()).action("flip-up")
    assert score.missing == ("negative_preconditions: broken(?l)",)


def _reachable_states(classical: Classical, seed: int) -> list[frozenset[Atom]]:
    problem = classical.large(seed)
    return list(random_walk(classical.domain(), problem, 60, seed).states)


@pytest.mark.parametrize("name", NAMES)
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


def test_repeated_argument_groundings_apply_as_in_the_true_domain() -> None:
    # (not (at ?truck ?loc-to)), the negated add effect, would forbid drive-truck(t, l, l, c), a
    # no-op that the true domain allows; (at ?truck ?loc-from) rules it out in every observed
    # state of distinct arguments, so it is not kept
    assert LiftedAtom("at", ("truck", "loc-to")) in (
        learned("logistics")[1].action_evidence("drive-truck").redundant_negative
    )
    classical = BY_NAME["logistics"]
    truth, learned_domain = classical.domain(), learned("logistics")[1].domain
    problem = classical.large(0)
    state = problem.init
    pairs = zip(
        ground_operators(truth, problem), ground_operators(learned_domain, problem), strict=True
    )
    for t, g in pairs:
        assert t.applicable(state) == g.applicable(state), t.action


def _solve_and_check(
    name: str, problems: list[Problem], learned_domain: Domain | None = None
) -> None:
    truth = BY_NAME[name].domain()
    learned_domain = learned_domain or learned(name)[1].domain
    for problem in problems:
        result = solve(learned_domain, problem, PlannerConfig(timeout_s=60))
        assert result.plan is not None, (problem.name, result.summary(), result.message)
        result.plan.replay(truth, problem)  # raises unless valid in the true domain
        print(f"  {problem.name}: {len(result.plan)} steps, valid in the true domain")


@pytest.mark.parametrize("count", [3, 10])
@pytest.mark.parametrize("name", NAMES)
def test_the_learned_domain_solves_fresh_larger_problems(name: str, count: int) -> None:
    problems = [BY_NAME[name].large(seed) for seed in range(2)]
    _solve_and_check(name, problems, learned(name, count)[1].domain)


def test_learned_lights_solve_problems_without_broken_lights() -> None:
    _solve_and_check("lights", [lights_problem(10, seed, broken=False) for seed in range(2)])


# --- the pieces --------------------------------------------------------------------------------


def test_bodies_of_the_given_domain_are_ignored() -> None:
    traces, result = learned("blocksworld")
    truth = BY_NAME["blocksworld"].domain()
    bare = Domain(truth.name, truth.types, truth.predicates, (a.signature() for a in truth.actions))
    assert learn_from_trajectories(bare, traces).domain == result.domain
    assert result.domain.name == truth.name and result.domain.predicates == truth.predicates


def test_more_traces_never_add_a_precondition_to_the_intersection() -> None:
    traces, result = learned("gripper")
    images = LearnConfig(drop_implied=False)  # an implication seen in fewer states may not last
    more = learn_from_trajectories(gripper_domain(), traces, config=images).domain
    fewer = learn_from_trajectories(gripper_domain(), traces[:2], config=images).domain
    for action in more.actions:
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


def test_an_action_never_demonstrated_is_listed_not_scored() -> None:
    walk = random_walk(lights_domain(), lights_problem(4, 0, broken=False), 20, 0)
    result = learn_from_trajectories(lights_domain(), [walk])
    score = compare(result.domain, lights_domain(), result.unseen)
    assert score.unobserved == ("repair",)
    assert [s.action for s in score.actions] == ["flip-down", "flip-up"]
    with pytest.raises(InferenceError, match="'repair' was never demonstrated"):
        score.action("repair")
    # scored as empty, the bare signature would cost recall on both of its parts
    empty = compare(result.domain, lights_domain())
    assert empty.action("repair").recall == 0.5 and empty.recall < score.recall
    assert score.part("preconditions").counts == sum(
        (s.preconditions for s in score.actions), PartScore(0, 0, 0)
    )
    with pytest.raises(InferenceError, match="not in the domain"):
        compare(result.domain, lights_domain(), ["fly"])


def test_a_precondition_the_rest_implies_in_every_observed_state_is_dropped() -> None:
    # a disc always sits on something larger (or a peg), so (smaller ?from ?disc) held before
    # every move; (on ?disc ?from) implies it in every observed state, so it says nothing more
    traces, result = learned("hanoi")
    implied = LiftedAtom("smaller", ("from", "disc"))
    assert result.action_evidence("move").redundant == {implied}
    assert result.domain.action("move") == hanoi_domain().action("move")
    images = learn_from_trajectories(hanoi_domain(), traces, config=LearnConfig(drop_implied=False))
    assert implied in images.domain.action("move").preconditions
    assert compare(images.domain, hanoi_domain()).precision < 0.96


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
    (score,) = compare(Domain("d", (), ps, [renamed]), Domain("d", (), ps, [truth])).actions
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
    instances = result.action_evidence("stack").instances
    assert stack["instances"] == instances > 0
    assert stack["preconditions"] == ["(clear ?y)", "(holding ?x)"]
    assert "(on ?x ?y)" in stack["add_effects"]
    assert stack["negative_preconditions"] == []
    # every instance supports every kept literal; the negated add effects were redundant
    assert stack["support"]["preconditions"] == {"(clear ?y)": instances, "(holding ?x)": instances}
    assert stack["support"]["add_effects"]["(on ?x ?y)"] == instances
    assert "(on ?x ?y)" in stack["redundant"]["negative_preconditions"]
    assert set(stack["score"]) == {*PARTS, "precision", "recall", "extra", "missing"}
    assert stack["score"]["add_effects"] == {
        "precision": 1.0,
        "recall": 1.0,
        "learned": 3,
        "true": 3,
        "correct": 3,
    }
    assert value["score"]["precision"] == value["score"]["recall"] == 1.0
    assert value["score"]["preconditions"]["true"] == 9  # 3 + 1 + 2 + 3 over the four actions
    assert value["config"]["negatives"] == "needed"
    assert value["sources"] == ["t1.traj"] and value["transitions"] == result.transitions
    assert "score" not in learn_report(result)["actions"]["stack"]
    assert "score" not in learn_report(result)


def test_the_summary_has_a_comment_line_per_action_and_the_scores() -> None:
    _, result = learned("blocksworld")
    plain = learn_summary(result)
    assert all(line.startswith("; ") for line in plain)
    assert plain[0] == (
        f"; learned 4 action(s) from {result.trajectories} trajectory file(s), "
        f"{result.transitions} step(s)"
    )
    stack = result.action_evidence("stack")
    assert [x.split()[1].rstrip(":") for x in plain[1:]] == [e.action for e in result.evidence]
    (line,) = [x for x in plain if x.startswith(";   stack: ")]
    assert line.startswith(f";   stack: {stack.instances} instance(s); pre 2, not-pre 0, add 3")
    assert "redundant literal(s) dropped" in line and " P " not in line
    truth = BY_NAME["blocksworld"].domain()
    scores = compare(result.domain, truth, ("put-down",))  # as if never demonstrated
    scored = learn_summary(result, scores)
    assert [x for x in scored if x.startswith(";   stack: ")] == [
        f"{line}; {score_text(scores.action('stack'))}"
    ]
    assert score_text(scores.action("stack")).startswith("pre P 1.00 R 1.00 (2/2/2), not-pre")
    assert score_text(scores.action("stack")).endswith("; all P 1.00 R 1.00")
    assert scored[-2] == f"; average over 3 action(s): {score_text(scores)}"
    assert scored[-1] == "; not scored (never demonstrated): put-down"
    (put_down,) = [x for x in scored if x.startswith(";   put-down: ")]
    assert " P " not in put_down  # an unscored action gets no score text


def test_observed_negatives_learn_what_was_seen_but_never_before_the_action() -> None:
    classical = BY_NAME["lights"]
    truth = classical.domain()
    traces = training_traces(classical)
    observed = learn_from_trajectories(
        truth, traces, config=LearnConfig(negatives="observed")
    ).domain
    effects = learn_from_trajectories(truth, traces, config=LearnConfig(negatives="effects"))
    broken = LiftedAtom("broken", ("l",))
    assert broken not in effects.domain.action("flip-up").negative_preconditions
    assert broken in observed.action("flip-up").negative_preconditions
    # now the learned domain plans around broken lights, validly in the true domain
    for seed in range(2):
        problem = classical.large(seed)
        result = solve(observed, problem, PlannerConfig(timeout_s=60))
        assert result.plan is not None, result.message
        result.plan.replay(truth, problem)


def test_an_unknown_negative_rule_is_refused() -> None:
    with pytest.raises(InferenceError, match="use needed, effects, observed, none"):
        LearnConfig(negatives="all")


def test_unknown_literals_are_filled_by_inertia_and_learned_from() -> None:
    # a third of every state of the blocksworld traces hidden: inertia decides most of it back,
    # and what is left unknown refutes nothing, so every true literal is still learned
    from dominfer.logic.trajectory_file import groundings

    traces, full = learned("blocksworld", 3)
    truth = BY_NAME["blocksworld"].domain()
    rng = random.Random(0)
    hidden = []
    for trace in traces:
        every = sorted(groundings(truth, trace.objects))
        unknown = [frozenset(rng.sample(every, len(every) // 3)) for _ in trace.states]
        states = [s - u for s, u in zip(trace.states, unknown, strict=True)]
        hidden.append(SymbolicTrajectory(trace.objects, states, trace.actions, unknown))
    partial = learn_from_trajectories(truth, hidden)
    score = compare(partial.domain, truth, partial.unseen)
    assert score.recall == 1.0, [s.missing for s in score.actions]
    assert score.precision >= compare(full.domain, truth).precision - 0.05
    # without inertia, fewer instances see each literal: more of them stay uncertain
    raw = learn_from_trajectories(truth, hidden, config=LearnConfig(inertia=False))

    def uncertain(result: LearnResult) -> int:
        return sum(not s.certain for e in result.evidence for s in e.support)

    assert uncertain(raw) > uncertain(partial)


def test_purposeful_chances_drop_negated_effects_that_a_plan_had_no_reason_to_test() -> None:
    # lights' flip-up: with the uniform model (random walks) (not (up ?s)) and (not (lit ?l))
    # are kept: a walker would have flipped a switch that was up, had it been allowed; a
    # purposeful demonstrator would not (it would change nothing), so nothing says they matter
    traces, uniform = learned("lights")
    purposeful = learn_from_trajectories(
        lights_domain(), traces, config=LearnConfig(chances="purposeful")
    )
    negatives = purposeful.domain.action("flip-up").negative_preconditions
    assert LiftedAtom("up", ("s",)) not in negatives
    assert {LiftedAtom("up", ("s",))} < uniform.domain.action("flip-up").negative_preconditions
