from __future__ import annotations

import itertools
from collections.abc import Iterator

import pytest

from dominfer.errors import PlannerError
from dominfer.logic import Action, Atom, Domain, LiftedAtom
from dominfer.logic.task_problem import TaskProblem
from dominfer.logic.tasks import sample_problem, task
from dominfer.logic.vocabulary import Vocabulary
from dominfer.planning import PlanStatus, solve
from dominfer.planning.execute import Reason, TampConfig
from dominfer.planning.tamp import TampValidator
from dominfer.sim.skills import SkillFailure
from dominfer.sim.world import World

VOCAB = Vocabulary.default()


def without_precondition(domain: Domain, action: str, atom: LiftedAtom) -> Domain:
    a = domain.action(action)
    assert atom in a.preconditions
    weaker = Action(
        a.name,
        a.parameters,
        a.preconditions - {atom},
        a.negative_preconditions,
        a.add_effects,
        a.delete_effects,
    )
    return domain.with_actions([weaker])


@pytest.fixture(scope="module")
def hanoi() -> Iterator[TampValidator]:
    problems = [sample_problem("hanoi", n, 0) for n in (3, 4)]
    with TampValidator(problems, VOCAB) as validator:
        yield validator


def test_the_reference_domain_solves_its_problems_in_simulation(hanoi: TampValidator) -> None:
    outcome = hanoi.validate(task("hanoi").reference_domain())
    assert outcome.success
    assert outcome.solved == 2
    assert outcome.queries == sum(len(p.plan) for p in outcome.problems) > 0
    assert all(p.task_planner_calls == 1 and p.reason == "solved" for p in outcome.problems)


def test_identical_queries_are_answered_from_the_cache(hanoi: TampValidator) -> None:
    domain = task("hanoi").reference_domain()
    hanoi.validate(domain)
    again = hanoi.validate(domain)
    assert again.success
    assert again.queries == 0
    assert again.cached_queries == sum(len(p.plan) for p in again.problems)


def test_a_missing_precondition_fails_in_simulation_though_fast_downward_plans(
    hanoi: TampValidator,
) -> None:
    reference = task("hanoi").reference_domain()
    broken = without_precondition(reference, "stack", LiftedAtom("clear", ("u",)))
    sample = sample_problem("hanoi", 3, 0)
    symbolic = solve(broken, sample.problem(broken, VOCAB))
    assert symbolic.status is PlanStatus.SOLVED  # on paper the weaker domain is fine
    outcome = hanoi.validate(broken)
    assert not outcome.success
    failed = [p for p in outcome.problems if not p.success]
    # a violated physical precondition shows the domain is wrong: no replanning around it
    assert failed and all(p.task_planner_calls == 1 for p in failed)
    assert all(
        p.reason is Reason.STEP_FAILED and p.failure is SkillFailure.PRECONDITION for p in failed
    )
    assert "precondition physically violated" in failed[0].describe()


def test_replanning_after_precondition_failures_is_an_option() -> None:
    reference = task("hanoi").reference_domain()
    broken = without_precondition(reference, "stack", LiftedAtom("clear", ("u",)))
    lenient = TampConfig(replan_after=frozenset(SkillFailure))
    with TampValidator([sample_problem("hanoi", 3, 0)], VOCAB, lenient) as validator:
        outcome = validator.validate(broken)
    assert outcome.problems[0].task_planner_calls > 1  # it replanned after the failure


def test_stacking_without_clear_fails_when_a_covered_cube_must_be_picked() -> None:
    reference = task("stacking").reference_domain()
    broken = without_precondition(reference, "unstack", LiftedAtom("clear", ("o",)))
    problems = [sample_problem("unstacking", 4, seed) for seed in (1, 2, 3)]
    for sample in problems:  # on paper the weaker domain is fine
        assert solve(broken, sample.problem(broken, VOCAB)).status is PlanStatus.SOLVED
    with TampValidator(problems, VOCAB) as validator:
        strict = validator.validate(broken)
    assert any(p.failure is SkillFailure.PRECONDITION for p in strict.problems)
    lenient = TampConfig(max_replans=2, replan_after=frozenset(SkillFailure))
    with TampValidator(problems, VOCAB, lenient) as validator:
        assert validator.validate(reference).success
        outcome = validator.validate(broken)
    assert not outcome.success
    assert any(p.reason is Reason.REPLANS_SPENT for p in outcome.problems)


def test_a_goal_outside_the_domain_fails_without_planning(hanoi: TampValidator) -> None:
    small = task("hanoi").reference_domain().restrict({"clear", "holding"}, {"stack"})
    outcome = hanoi.validate(small)
    assert not outcome.success
    assert all(p.task_planner_calls == 0 for p in outcome.problems)
    assert outcome.problems[0].reason is Reason.GOAL_OUTSIDE_DOMAIN
    assert "outside D" in outcome.problems[0].describe()


def test_config_is_checked() -> None:
    with pytest.raises(PlannerError):
        TampConfig(timeout_s=0)
    with pytest.raises(PlannerError):
        TampConfig(max_replans=-1)


def test_probes_refute_a_looser_domain_that_only_luck_validated() -> None:
    reference = task("stacking").reference_domain()
    looser = without_precondition(reference, "unstack", LiftedAtom("clear", ("o",)))
    problems = [sample_problem("unstacking", 3, seed) for seed in (1, 2)]
    with TampValidator(problems, VOCAB) as validator:
        validated = validator.validate(reference)
        assert validated.success
        probe = validator.probe(looser, reference, validated)
        nothing_new = validator.probe(reference, reference, validated)
    # nothing new to test costs nothing: the plans' states are the validation's, not a replay
    assert (nothing_new.probes, nothing_new.queries, nothing_new.cached_queries) == (0, 0, 0)
    assert not probe.success
    assert probe.refuted is not None and probe.refuted.name == "unstack"
    assert probe.probes >= 1 and probe.queries + probe.cached_queries == probe.probes


def test_an_outcome_keeps_the_world_before_each_step_and_after_the_last(
    hanoi: TampValidator,
) -> None:
    outcome = hanoi.validate(task("hanoi").reference_domain())
    assert outcome.success
    for problem, played in zip(hanoi.problems, outcome.problems, strict=True):
        assert len(played.states) == len(played.plan) + 1
        world = World(problem, TampConfig().fidelity)
        try:
            seen = []
            for snapshot in played.states:
                world.restore(snapshot)
                seen.append(world.state(VOCAB))
        finally:
            world.close()
        assert seen[0] == problem.initial_state(VOCAB)
        assert problem.goal <= seen[-1] and not problem.goal <= seen[-2]
        # each step's observed effect: the state changes at every step of the plan
        assert all(a != b for a, b in itertools.pairwise(seen))


def test_probes_pass_a_looser_domain_whose_new_claims_hold_physically() -> None:
    reference = task("stacking").reference_domain()
    looser = without_precondition(reference, "pick", LiftedAtom("on_table", ("o",)))
    with TampValidator([sample_problem("stacking", 3, 4)], VOCAB) as validator:
        validated = validator.validate(reference)
        probe = validator.probe(looser, reference, validated)
    assert probe.success
    assert probe.probes >= 1  # picking a stacked cube was tried, and it works


def test_the_motion_planner_is_a_checked_option() -> None:
    with pytest.raises(PlannerError, match=r"unknown motion planner 'magic'.*bitstar"):
        TampConfig(motion_planner="magic")


def test_full_fidelity_validation_plans_with_the_chosen_motion_planner(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    from dominfer.sim import primitives
    from dominfer.sim.world import Fidelity

    real = primitives.plan_path
    used: list[str] = []

    def spy(*args: object, **kwargs: object) -> object:  # the real planner, watched
        used.append(str(kwargs.get("planner")))
        return real(*args, **kwargs)  # type: ignore[arg-type]

    monkeypatch.setattr(primitives, "plan_path", spy)
    problem = sample_problem("stacking", 2, 3)
    domain = task("stacking").reference_domain()
    for planner in ("rrtconnect", "bitstar"):
        used.clear()
        config = TampConfig(fidelity=Fidelity.FULL, motion_planner=planner, timeout_s=120)
        with TampValidator([problem], VOCAB, config) as validator:
            outcome = validator.validate(domain)
        assert outcome.success, (planner, outcome.problems[0].describe())
        assert used and set(used) == {planner}


def test_the_goal_each_problem_is_planned_for_can_depend_on_the_domain() -> None:
    problem = sample_problem("stacking", 2, 0)
    reference = task("stacking").reference_domain()
    ((top, bottom),) = [a.objects for a in problem.goal]
    reversed_goal = frozenset({Atom("on", (bottom, top))})

    def goals(domain: Domain, p: TaskProblem) -> frozenset[Atom]:
        return reversed_goal if "clear" in domain.predicate_names else p.goal

    with TampValidator([problem], VOCAB, goals=goals) as validator:
        assert validator.problem_for(reference, problem).goal == reversed_goal
        outcome = validator.validate(reference)
        assert outcome.success
        assert outcome.problems[0].plan[-1].objects == (bottom, top)  # the other tower was built
    with TampValidator([problem], VOCAB) as plain:
        assert plain.problem_for(reference, problem) is problem
