"""How far the estimators' scores can be read as probabilities, and a temperature that helps.

Eq. 1 multiplies the scores as if each u_e were the probability that the task needs e, so the
scores should be calibrated, not merely ranked well. Temperature scaling (Guo et al., "On
Calibration of Modern Neural Networks", ICML 2017) divides the logits by one T > 0 per estimator,
fitted on the validation split by minimising the binary cross-entropy; it keeps the ranking and
moves the scores towards (T > 1) or away from (T < 1) one half.

Metrics, over every (problem, element) score of a split: the Brier score (mean squared error of
the probability), the expected calibration error (ECE: the mean |accuracy − confidence| over equal
width confidence bins, weighted by the bins' counts), the cross-entropy, and the average
precision of the scores against the 0/1 labels.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import torch
from torch import Tensor

from dominfer.errors import ModelError

ECE_BINS = 10
# log T is searched on this grid: T from e^-3 ≈ 0.05 to e^3 ≈ 20 in steps of 1 %.
_LOG_T = torch.linspace(-3.0, 3.0, 601, dtype=torch.float64)


def _flat(values: Tensor, labels: Tensor) -> tuple[Tensor, Tensor]:
    if values.shape != labels.shape:
        raise ModelError(f"scores {tuple(values.shape)} and labels {tuple(labels.shape)} differ")
    return values.detach().reshape(-1).double(), labels.detach().reshape(-1).double()


def brier(probs: Tensor, labels: Tensor) -> float:
    """Mean squared difference of the probabilities and the 0/1 labels."""
    p, y = _flat(probs, labels)
    return float(((p - y) ** 2).mean()) if p.numel() else math.nan


def expected_calibration_error(probs: Tensor, labels: Tensor, bins: int = ECE_BINS) -> float:
    """ECE over ``bins`` equal-width bins of the probability of class 1 (the element is needed).

    Each bin's gap is |mean label − mean probability|; the gaps are weighted by the bins' shares.
    """
    p, y = _flat(probs, labels)
    if not p.numel():
        return math.nan
    index = torch.clamp((p * bins).long(), max=bins - 1)
    total = 0.0
    for b in range(bins):
        mask = index == b
        count = int(mask.sum())
        if count:
            total += count * abs(float(y[mask].mean()) - float(p[mask].mean()))
    return total / p.numel()


def cross_entropy(logits: Tensor, labels: Tensor, temperature: float = 1.0) -> float:
    """Mean binary cross-entropy of ``sigmoid(logits / temperature)`` against the labels."""
    z, y = _flat(logits, labels)
    if not z.numel():
        return math.nan
    return float(torch.nn.functional.binary_cross_entropy_with_logits(z / temperature, y))


def average_precision(scores: Tensor, labels: Tensor) -> float:
    """The mean, over the positive labels, of the precision among the scores ranked at or above
    it (ties count against: they rank above). NaN when no label is positive."""
    s, y = _flat(scores, labels)
    positives = int(y.sum())
    if positives == 0:
        return math.nan
    total = 0.0
    for score in s[y > 0.5]:
        above = s >= score
        total += float(y[above].sum()) / int(above.sum())
    return total / positives


def fit_temperature(logits: Tensor, labels: Tensor, least: float = 0.0) -> float:
    """The T > 0, and at least ``least``, minimising the cross-entropy of
    ``sigmoid(logits / T)`` on ``labels`` (1.0 when there is nothing to fit on)."""
    z, y = _flat(logits, labels)
    if not z.numel():
        return 1.0
    temps = torch.exp(_LOG_T).clamp(min=least)  # the grid below ``least`` is ``least``
    scaled = z.unsqueeze(0) / temps.unsqueeze(1)  # [grid, n]
    targets = y.unsqueeze(0).expand_as(scaled)
    losses = torch.nn.functional.binary_cross_entropy_with_logits(
        scaled, targets, reduction="none"
    ).mean(dim=1)
    return float(temps[int(torch.argmin(losses))])


@dataclass(frozen=True)
class CalibrationMetrics:
    """The calibration of one estimator's scores on one split at one temperature."""

    temperature: float
    brier: float
    ece: float
    cross_entropy: float

    @classmethod
    def of(cls, logits: Tensor, labels: Tensor, temperature: float = 1.0) -> CalibrationMetrics:
        """The metrics of ``sigmoid(logits / temperature)`` against ``labels``."""
        probs = torch.sigmoid(logits.double() / temperature)
        return cls(
            temperature,
            brier(probs, labels),
            expected_calibration_error(probs, labels),
            cross_entropy(logits, labels, temperature),
        )

    def to_dict(self) -> dict[str, float]:
        """The metrics as a JSON value."""
        return {
            "temperature": self.temperature,
            "brier": self.brier,
            "ece": self.ece,
            "cross_entropy": self.cross_entropy,
        }

    @classmethod
    def from_dict(cls, data: dict[str, float]) -> CalibrationMetrics:
        """The metrics from :meth:`to_dict`'s value."""
        return cls(
            float(data["temperature"]),
            float(data["brier"]),
            float(data["ece"]),
            float(data["cross_entropy"]),
        )


@dataclass(frozen=True)
class Calibration:
    """One estimator's fitted temperature, with its calibration before (T = 1) and after."""

    before: CalibrationMetrics
    after: CalibrationMetrics

    @property
    def temperature(self) -> float:
        """The fitted T."""
        return self.after.temperature

    @classmethod
    def fit(cls, logits: Tensor, labels: Tensor, least: float = 0.0) -> Calibration:
        """Fit T (at least ``least``) on ``logits`` and ``labels`` and measure both sides."""
        return cls(
            CalibrationMetrics.of(logits, labels),
            CalibrationMetrics.of(logits, labels, fit_temperature(logits, labels, least)),
        )

    def to_dict(self) -> dict[str, dict[str, float]]:
        """Both sides as a JSON value."""
        return {"before": self.before.to_dict(), "after": self.after.to_dict()}

    @classmethod
    def from_dict(cls, data: dict[str, dict[str, float]]) -> Calibration:
        """The calibration from :meth:`to_dict`'s value."""
        return cls(
            CalibrationMetrics.from_dict(data["before"]),
            CalibrationMetrics.from_dict(data["after"]),
        )
