"""Factories of the models' tests: small labelled problem sets drawn from the task sampler."""

from __future__ import annotations

import functools
from collections.abc import Iterator, Sequence
from typing import Any

import pytest
import torch

from dominfer.datasets.element_graphs import DemoTrace, element_graphs
from dominfer.datasets.graphs import label_vectors, problem_graphs
from dominfer.ingest.atoms.trajectory import TrajectoryStep
from dominfer.logic.action import GroundAction
from dominfer.logic.action_names import skill_name
from dominfer.logic.tasks import sample_problem, task
from dominfer.logic.vocabulary import Vocabulary
from dominfer.planning import PlannerConfig, solve


@pytest.fixture(autouse=True)
def _one_thread() -> Iterator[None]:
    """The machine is shared: a model test uses one core."""
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(threads)


@functools.cache
def symbolic_demo(name: str, objects: int, seed: int) -> DemoTrace:
    """A demonstration of a sampled problem without the simulator: Fast Downward's plan in the
    task's reference domain, replayed there (its states hold the domain's predicates only), the
    action variants named by their skills."""
    vocabulary = Vocabulary.default()
    sample = sample_problem(name, objects, seed)
    domain = task(name).reference_domain()
    problem = sample.problem(domain, vocabulary)
    plan = solve(domain, problem, PlannerConfig(timeout_s=60)).plan
    if plan is None:
        raise RuntimeError(f"no plan for {problem.name}")
    states = plan.replay(domain, problem)
    steps = tuple(
        TrajectoryStep(
            GroundAction(skill_name(a.name), a.objects), 2 * i, 2 * i + 1, states[i], states[i + 1]
        )
        for i, a in enumerate(plan.steps)
    )
    return DemoTrace(tuple((o.name, o.type) for o in sample.objects), steps)


def labelled_problems(
    tasks: Sequence[str],
    per_task: int,
    vocabulary: Vocabulary,
    objects: Sequence[int] = (2, 3),
    first_seed: int = 0,
    form: str = "elements",
) -> list[Any]:
    """``per_task`` sampled problems of each task (object counts cycled), labelled with the
    elements of the task's reference domain: the labels of the datasets' removal procedure
    before anything is removed, which is all a unit test of the models needs. ``form``
    ``elements``: element graphs, each problem demonstrated by :func:`symbolic_demo`;
    ``layout``: the paper's graph pairs."""
    graphs: list[Any] = []
    for name in tasks:
        domain = task(name).reference_domain()
        skills = {skill_name(a) for a in domain.action_names}
        y_p, y_a = label_vectors(domain.predicate_names, skills, vocabulary)
        for i in range(per_task):
            n, seed = objects[i % len(objects)], first_seed + i
            problem = sample_problem(name, n, seed)
            pair = ([(o.name, o.type) for o in problem.objects], problem.initial_state(vocabulary))
            meta = {"task": name, "problem": problem.name}
            if form == "layout":
                graphs.append(problem_graphs(*pair, problem.goal, vocabulary, y_p, y_a, **meta))
            else:
                demos = (symbolic_demo(name, n, seed),)
                graphs.append(
                    element_graphs(*pair, problem.goal, vocabulary, demos, y_p, y_a, **meta)
                )
    return graphs


@pytest.fixture(scope="session")
def vocabulary() -> Vocabulary:
    return Vocabulary.default()
