from __future__ import annotations

from dataclasses import dataclass, field

import pytest

from dominfer.errors import SimError
from dominfer.logic.action import GroundAction
from dominfer.logic.decision import Decision
from dominfer.logic.tasks import sample_problem
from dominfer.logic.vocabulary import Vocabulary
from dominfer.rollout.policy_run import Policy, RunConfig, RunReason, run_policy
from dominfer.sim.skills import SkillFailure


@dataclass
class Scripted:
    """A policy that plays a fixed list of actions, in a loop; it records what it saw."""

    script: list[str]
    task: str = "stacking"
    continuous: bool = True
    vocabulary: Vocabulary = field(default_factory=Vocabulary.default)
    seen: list[Decision] = field(default_factory=list)

    def act(self, decision: Decision) -> GroundAction:
        self.seen.append(decision)
        name, rest = self.script[(len(self.seen) - 1) % len(self.script)].rstrip(")").split("(")
        return GroundAction(name, tuple(a for a in rest.split(",") if a))


def test_a_scripted_policy_is_a_policy() -> None:
    policy: Policy = Scripted(["pick(block0)"])
    assert policy.task == "stacking" and policy.continuous


def test_the_loop_stops_when_the_goal_holds() -> None:
    problem = sample_problem("stacking", 2, 0)  # goal on(block0, block1)
    policy = Scripted(["pick(block0)", "stack(block0,block1)", "pick(block1)"])
    outcome = run_policy(policy, problem)
    assert outcome.reason is RunReason.SOLVED and outcome.steps == 2
    assert outcome.executed == (
        GroundAction("pick", ("block0",)),
        GroundAction("stack", ("block0", "block1")),
    )
    # The policy saw the continuous state: block0 lifted before the stack.
    z = [d.continuous["block0"].position[2] for d in policy.seen]
    assert z[1] > z[0] + 0.02
    assert any(a.predicate == "holding" for a in policy.seen[1].state)
    assert policy.seen[0].goal == problem.goal


def test_a_policy_that_reads_no_continuous_state_is_given_none() -> None:
    policy = Scripted(["pick(block0)", "stack(block0,block1)"], continuous=False)
    assert run_policy(policy, sample_problem("stacking", 2, 0)).success
    assert all(d.continuous == {} for d in policy.seen)


def test_a_skill_failure_counts_against_the_policy() -> None:
    policy = Scripted(["stack(block0,block1)"])  # holding nothing
    outcome = run_policy(policy, sample_problem("stacking", 2, 0))
    assert not outcome.success and outcome.reason is RunReason.SKILL_FAILED
    assert outcome.failure is SkillFailure.PRECONDITION
    assert outcome.steps == outcome.skills == 1 and outcome.executed == ()
    assert "stack(block0,block1)" in outcome.describe()


def test_the_step_budget_ends_a_run() -> None:
    policy = Scripted(["pick(block1)", "put_down(block1)"])
    outcome = run_policy(policy, sample_problem("stacking", 2, 0), RunConfig(max_steps=3))
    assert outcome.reason is RunReason.STEP_BUDGET and outcome.steps == 3 == outcome.budget
    assert len(outcome.executed) == 3


def test_the_time_limit_ends_a_run() -> None:
    policy = Scripted(["pick(block1)", "put_down(block1)"])
    outcome = run_policy(policy, sample_problem("stacking", 2, 0), RunConfig(timeout_s=1e-9))
    assert outcome.reason is RunReason.TIMEOUT and outcome.steps == 0


def test_the_default_budget_grows_with_the_objects() -> None:
    small, large = sample_problem("stacking", 2, 0), sample_problem("stacking", 9, 0)
    assert RunConfig().budget(large) > RunConfig().budget(small) >= 2
    assert RunConfig(max_steps=7).budget(large) == 7
    with pytest.raises(SimError, match="max_steps"):
        RunConfig(max_steps=0)


def test_a_problem_of_another_task_is_refused() -> None:
    policy = Scripted(["pick(food0)"])
    with pytest.raises(SimError, match=r"trained for task 'stacking'.*'washing'"):
        run_policy(policy, sample_problem("washing", 2, 0))
    assert policy.seen == []
