"""Factories of the models' tests: small labelled problem sets drawn from the task sampler."""

from __future__ import annotations

from collections.abc import Iterator, Sequence

import pytest
import torch

from dominfer.datasets.graphs import ProblemGraphs, label_vectors, problem_graphs
from dominfer.logic.action_names import skill_name
from dominfer.logic.tasks import sample_problem, task
from dominfer.logic.vocabulary import Vocabulary


@pytest.fixture(autouse=True)
def _one_thread() -> Iterator[None]:
    """The machine is shared: a model test uses one core."""
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(threads)


def labelled_problems(
    tasks: Sequence[str],
    per_task: int,
    vocabulary: Vocabulary,
    objects: Sequence[int] = (2, 3),
    first_seed: int = 0,
) -> list[ProblemGraphs]:
    """``per_task`` sampled problems of each task (object counts cycled), labelled with the
    elements of the task's reference domain: the labels of the datasets' removal procedure
    before anything is removed, which is all a unit test of the models needs."""
    graphs = []
    for name in tasks:
        domain = task(name).reference_domain()
        skills = {skill_name(a) for a in domain.action_names}
        y_p, y_a = label_vectors(domain.predicate_names, skills, vocabulary)
        for i in range(per_task):
            problem = sample_problem(name, objects[i % len(objects)], first_seed + i)
            graphs.append(
                problem_graphs(
                    [(o.name, o.type) for o in problem.objects],
                    problem.initial_state(vocabulary),
                    problem.goal,
                    vocabulary,
                    y_p,
                    y_a,
                    task=name,
                    problem=problem.name,
                )
            )
    return graphs


@pytest.fixture(scope="session")
def vocabulary() -> Vocabulary:
    return Vocabulary.default()
