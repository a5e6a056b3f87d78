from __future__ import annotations

import numpy as np
import pytest

from dominfer.errors import PDDLError, PlannerError
from dominfer.logic import Action, Domain, GroundAction, Parameter, Type
from dominfer.logic.action_names import skill_action, skill_name, unsplit
from dominfer.logic.pddl_io import domain_from_pddl, domain_to_pddl
from dominfer.logic.tasks import sample_problem, task
from dominfer.logic.vocabulary import Vocabulary
from dominfer.planning import PlanStatus, solve
from dominfer.planning.execute import forbidding, pddl_problem, symbolic

VOCAB = Vocabulary.default()


def test_a_forbidden_first_step_keeps_the_domains_own_action_names() -> None:
    domain = task("cooking").reference_domain()
    sample = sample_problem("cooking", 2, 0)
    state = symbolic(sample.initial_state(VOCAB), domain)
    blocked = {GroundAction("pick", ("food0",))}
    result = solve(forbidding(domain, blocked), pddl_problem(domain, sample, state, blocked))
    assert result.status is PlanStatus.SOLVED and result.plan is not None
    first = unsplit(result.plan[0])
    assert first != GroundAction("pick", ("food0",))
    assert first.name in domain.action_names  # pick, not pick__first
    back = unsplit(GroundAction("pick__from_sink__later", ("food0",)))
    assert back == GroundAction("pick__from_sink", ("food0",))  # the variant survives


def test_action_name_conventions() -> None:
    assert skill_name("pick__from_sink") == "pick"
    assert skill_name("pick__first") == "pick"
    assert skill_action(GroundAction("wash__in_sink", ("a",))) == GroundAction("wash", ("a",))
    assert unsplit(GroundAction("stack__first", ("a", "b"))) == GroundAction("stack", ("a", "b"))
    assert unsplit(GroundAction("stack", ("a", "b"))) == GroundAction("stack", ("a", "b"))


def test_the_loops_names_are_reserved() -> None:
    clash = Domain("d", [Type("thing")], [], [Action("go__first", (Parameter("x", "thing"),))])
    with pytest.raises(PDDLError, match="reserved suffix"):
        domain_from_pddl(domain_to_pddl(clash))
    with pytest.raises(PlannerError, match="reserved suffixes"):
        forbidding(clash, [GroundAction("go__first", ("t",))])
    text = domain_to_pddl(task("stacking").reference_domain()).replace("(clear", "(dominfer_x")
    with pytest.raises(PDDLError, match="reserved 'dominfer_'"):
        domain_from_pddl(text)


def test_a_failed_run_says_where_it_stood() -> None:
    """Every failure's detail names what happened: no plan from the start, or where replanning
    gave up; a goal the executed plan missed."""
    from dominfer.planning.execute import Reason, TampConfig, plan_and_execute
    from dominfer.sim.skills import SkillRunner
    from dominfer.sim.world import World

    problem = sample_problem("stacking", 2, 0)
    vocab = Vocabulary.default()
    no_pick = (
        task("stacking")
        .reference_domain()
        .restrict({"on", "on_table", "clear", "holding", "hand_empty"}, {"stack"})
    )
    with World(problem) as world:
        runner = SkillRunner(world, np.random.default_rng(0))
        outcome = plan_and_execute(no_pick, problem, runner, vocab, TampConfig())
    assert outcome.reason is Reason.NO_PLAN and outcome.detail == "from the initial state"
    assert outcome.describe() == "no plan: from the initial state"
