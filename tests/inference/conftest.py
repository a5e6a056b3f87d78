"""Demonstrations recorded once for the inference tests that need a log, and the vocabulary
with a predicate left out (the invention's tests)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from dominfer.logic.scene import SceneArrays
from dominfer.logic.task_problem import TaskProblem
from dominfer.logic.tasks import task
from dominfer.logic.vocabulary import Vocabulary
from dominfer.planning.execute import TampConfig, plan_and_execute
from dominfer.rollout.demonstrator import record_demo
from dominfer.sim.skills import SkillRunner
from dominfer.sim.world import World


def without(name: str, vocabulary: Vocabulary | None = None) -> Vocabulary:
    """The vocabulary with predicate ``name`` and its classifier left out."""
    vocab = vocabulary or Vocabulary.default()
    vocab.predicate(name)
    return Vocabulary(vocab.types, tuple(s for s in vocab.specs if s.name != name), vocab.actions)


@pytest.fixture(scope="session")
def demo_logs(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """One labelled demonstration per task: stacking (3 blocks), grilling and sorting (2 objects
    each)."""
    folder = tmp_path_factory.mktemp("demos")
    return {
        name: record_demo(name, count, 0, folder / f"{name}.mcap").path
        for name, count in (("stacking", 3), ("grilling", 2), ("sorting", 2))
    }


def solved_scene(problem: TaskProblem) -> SceneArrays:
    """The scene ``problem`` ends in, solved with its task's reference domain: its goal scene,
    as a user would record it."""
    vocab = Vocabulary.default()
    with World(problem) as world:
        runner = SkillRunner(world, np.random.default_rng(0))
        outcome = plan_and_execute(
            task(problem.task).reference_domain(), problem, runner, vocab, TampConfig()
        )
        assert outcome.success, outcome.describe()
        return world.scene()
