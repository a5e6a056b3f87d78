"""The fresh problems of the benchmarks that judge an inferred domain, and their tally per size.

The seeds are the evaluation's (:func:`dominfer.eval.cases.fresh_seed`: ``7000 + 100·n + i``),
which neither a demonstration (seeds 0…) nor a validation problem (1000…) uses.
"""

from __future__ import annotations

from collections.abc import Sequence

from dominfer.eval.cases import fresh_seed
from dominfer.logic.task_problem import TaskProblem
from dominfer.logic.tasks import sample_problem
from dominfer.planning.tamp import ValidationOutcome


def fresh_problems(task: str, sizes: Sequence[int], per_size: int) -> list[TaskProblem]:
    """``per_size`` fresh problems of ``task`` for each object count in ``sizes``, in order."""
    return [sample_problem(task, n, fresh_seed(n, i)) for n in sizes for i in range(per_size)]


def solved_per_size(outcome: ValidationOutcome, sizes: Sequence[int], per_size: int) -> list[int]:
    """How many of :func:`fresh_problems`' problems of each size ``outcome`` solved."""
    return [
        sum(p.success for p in outcome.problems[k * per_size : (k + 1) * per_size])
        for k in range(len(sizes))
    ]
