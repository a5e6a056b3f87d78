"""How well an estimator scores the problems of each task: precision, exact ω_top, calibration.

Per task, over its labelled problems: the mean over problems of the average precision of the
problem's scores (predicates and actions together) against its labels; the share of problems
whose ω_top (every element scored above 1/2) is exactly the label set; and the Brier score and
ECE of each estimator at T = 1 and at the model's fitted temperatures. The scores are the
network's own, without the ``gat`` prior's abstention on elements no training problem needed.
"""

from __future__ import annotations

import math
from collections import defaultdict
from collections.abc import Sequence
from dataclasses import dataclass

import torch

from dominfer.datasets.element_graphs import ElementGraphs
from dominfer.datasets.graphs import ProblemGraphs
from dominfer.models.calibration import Calibration, CalibrationMetrics, average_precision
from dominfer.models.trained import TrainedEstimator


@dataclass(frozen=True)
class TaskScores:
    """An estimator on one task's problems."""

    task: str
    problems: int
    average_precision: float  # mean over problems, P ∪ A scored together
    omega_exact: float  # share of problems whose ω_top is exactly the label set
    predicates: Calibration  # before: T = 1; after: the model's temperature (not refitted)
    actions: Calibration


def evaluate_by_task(
    estimator: TrainedEstimator, graphs: Sequence[ProblemGraphs | ElementGraphs]
) -> dict[str, TaskScores]:
    """:class:`TaskScores` of every task among ``graphs`` (their ``task`` attribute; of the
    form the estimator reads)."""
    by_task: dict[str, list[ProblemGraphs | ElementGraphs]] = defaultdict(list)
    for g in graphs:
        by_task[str(getattr(g, "task", ""))].append(g)
    spec = estimator.card.spec
    out = {}
    for task, group in sorted(by_task.items()):
        lp, la = estimator.logits(group)
        y_p = torch.cat([g.y_p for g in group])
        y_a = torch.cat([g.y_a for g in group])
        # ranked by the scaled logits: the same order as the scores, without the ties of
        # probabilities that round to 1.0 in float32
        z = torch.cat(
            [lp.double() / spec.temperature_predicates, la.double() / spec.temperature_actions],
            dim=1,
        )
        y = torch.cat([y_p, y_a], dim=1)
        aps = [average_precision(s, t) for s, t in zip(z, y, strict=True)]
        kept = [a for a in aps if not math.isnan(a)]
        exact = [bool(torch.equal(s > 0.0, t > 0.5)) for s, t in zip(z, y, strict=True)]
        out[task] = TaskScores(
            task,
            len(group),
            sum(kept) / len(kept) if kept else math.nan,
            sum(exact) / len(exact),
            Calibration(
                CalibrationMetrics.of(lp, y_p),
                CalibrationMetrics.of(lp, y_p, spec.temperature_predicates),
            ),
            Calibration(
                CalibrationMetrics.of(la, y_a),
                CalibrationMetrics.of(la, y_a, spec.temperature_actions),
            ),
        )
    return out
