from __future__ import annotations

import pytest
import torch

from dominfer.errors import ModelError
from dominfer.logic.action import GroundAction
from dominfer.logic.vocabulary import Vocabulary
from dominfer.models.bc import (
    BCPolicy,
    BCTrainResult,
    Decision,
    RunConfig,
    RunReason,
    Variant,
    run_policy,
)
from dominfer.models.bc.features import GraphLayout
from dominfer.sim.skills import SkillFailure
from dominfer.sim.tasks import sample_problem
from tests.models.bc.conftest import FRESH_SEEDS


class Scripted(BCPolicy):
    """A policy that plays a fixed list of actions, in a loop; it records what it saw."""

    def __init__(self, vocabulary: Vocabulary, actions: list[str], task: str = "stacking"):
        torch.manual_seed(0)
        base = BCPolicy.create(GraphLayout.of(Variant.HYBRID, vocabulary), vocabulary, task)
        super().__init__(base.net, base.layout, vocabulary, task)
        self.script = [_parse(a) for a in actions]
        self.seen: list[Decision] = []

    def act(self, decision: Decision) -> tuple[GroundAction, float]:
        self.seen.append(decision)
        return self.script[(len(self.seen) - 1) % len(self.script)], 0.0


def _parse(text: str) -> GroundAction:
    name, rest = text.rstrip(")").split("(")
    return GroundAction(name, tuple(a for a in rest.split(",") if a))


@pytest.mark.slow
def test_a_policy_trained_on_a_small_dataset_solves_fresh_stacking_problems(
    stacking_logical: BCTrainResult,
) -> None:
    for seed in FRESH_SEEDS:
        problem = sample_problem("stacking", 2, seed)
        outcome = run_policy(stacking_logical.policy, problem)
        assert outcome.success, outcome.describe()
        assert outcome.reason is RunReason.SOLVED
        assert outcome.steps == outcome.skills == len(outcome.executed) == 2
        assert [a.name for a in outcome.executed] == ["pick", "stack"]


def test_the_loop_stops_when_the_goal_holds(vocabulary: Vocabulary) -> None:
    problem = sample_problem("stacking", 2, 0)  # goal on(block0, block1)
    policy = Scripted(vocabulary, ["pick(block0)", "stack(block0,block1)", "pick(block1)"])
    outcome = run_policy(policy, problem)
    assert outcome.reason is RunReason.SOLVED and outcome.steps == 2
    # The hybrid policy saw the continuous state: block0 lifted before the stack.
    z = [d.continuous["block0"].position[2] for d in policy.seen]
    assert z[1] > z[0] + 0.02
    assert any(a.predicate == "holding" for a in policy.seen[1].state)


def test_a_skill_failure_counts_against_the_policy(vocabulary: Vocabulary) -> None:
    policy = Scripted(vocabulary, ["stack(block0,block1)"])  # holding nothing
    outcome = run_policy(policy, sample_problem("stacking", 2, 0))
    assert not outcome.success and outcome.reason is RunReason.SKILL_FAILED
    assert outcome.failure is SkillFailure.PRECONDITION
    assert outcome.steps == outcome.skills == 1 and outcome.executed == ()
    assert "stack(block0,block1)" in outcome.describe()


def test_the_step_budget_ends_a_run(vocabulary: Vocabulary) -> None:
    policy = Scripted(vocabulary, ["pick(block1)", "put_down(block1)"])
    outcome = run_policy(policy, sample_problem("stacking", 2, 0), RunConfig(max_steps=3))
    assert outcome.reason is RunReason.STEP_BUDGET and outcome.steps == 3 == outcome.budget
    assert len(outcome.executed) == 3


def test_the_time_limit_ends_a_run(vocabulary: Vocabulary) -> None:
    policy = Scripted(vocabulary, ["pick(block1)", "put_down(block1)"])
    outcome = run_policy(policy, sample_problem("stacking", 2, 0), RunConfig(timeout_s=1e-9))
    assert outcome.reason is RunReason.TIMEOUT and outcome.steps == 0


def test_the_default_budget_grows_with_the_objects() -> None:
    small, large = sample_problem("stacking", 2, 0), sample_problem("stacking", 9, 0)
    assert RunConfig().budget(large) > RunConfig().budget(small) >= 2
    assert RunConfig(max_steps=7).budget(large) == 7


def test_a_problem_of_another_task_is_refused(vocabulary: Vocabulary) -> None:
    policy = Scripted(vocabulary, ["pick(food0)"])
    with pytest.raises(ModelError, match=r"trained for task 'stacking'.*'washing'"):
        run_policy(policy, sample_problem("washing", 2, 0))
