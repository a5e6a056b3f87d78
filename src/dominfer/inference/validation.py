"""Validation problems Q_v drawn from the simulator's sampler.

Problem files (JSON) are read and written by :mod:`dominfer.logic.task_problem`.
"""

from __future__ import annotations

from collections.abc import Sequence

from dominfer.errors import InferenceError
from dominfer.logic.task_problem import TaskProblem
from dominfer.logic.tasks import sample_problem


def sample_validation(
    task: str, count: int, objects: Sequence[int] = (3,), seed: int = 1000
) -> tuple[TaskProblem, ...]:
    """``count`` problems of ``task``, cycling through the object numbers, seeds from ``seed``.

    The seeds differ from those of demonstrations recorded with small seeds, so the validation
    problems are not the demonstrated ones.
    """
    if count < 1 or not objects:
        raise InferenceError("need at least one validation problem and one object number")
    return tuple(sample_problem(task, objects[i % len(objects)], seed + i) for i in range(count))
