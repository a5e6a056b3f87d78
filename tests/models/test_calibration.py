from __future__ import annotations

import math

import pytest
import torch

from dominfer.errors import ModelError
from dominfer.models.calibration import (
    Calibration,
    average_precision,
    brier,
    expected_calibration_error,
    fit_temperature,
)


def _labels_at_temperature(t: float, n: int = 20000) -> tuple[torch.Tensor, torch.Tensor]:
    g = torch.Generator().manual_seed(0)
    logits = torch.randn(n, generator=g, dtype=torch.float64) * 6.0
    labels = (torch.rand(n, generator=g, dtype=torch.float64) < torch.sigmoid(logits / t)).double()
    return logits, labels


@pytest.mark.parametrize("true_t", [0.5, 1.0, 3.0])
def test_the_fitted_temperature_is_the_one_that_drew_the_labels(true_t: float) -> None:
    logits, labels = _labels_at_temperature(true_t)
    assert fit_temperature(logits, labels) == pytest.approx(true_t, rel=0.1)


def test_a_least_temperature_keeps_the_fit_from_sharpening() -> None:
    logits, labels = _labels_at_temperature(0.5)  # the logits are 2x too small: T < 1 fits
    assert fit_temperature(logits, labels, least=1.0) == 1.0
    assert fit_temperature(logits, labels, least=0.25) == pytest.approx(0.5, rel=0.1)
    logits, labels = _labels_at_temperature(3.0)  # softening is left as it was
    assert fit_temperature(logits, labels, least=1.0) == pytest.approx(3.0, rel=0.1)


def test_temperature_scaling_improves_an_overconfident_model() -> None:
    logits, labels = _labels_at_temperature(3.0)  # the logits are 3x too large
    cal = Calibration.fit(logits, labels)
    assert cal.before.temperature == 1.0
    assert cal.after.ece < cal.before.ece / 2
    assert cal.after.brier < cal.before.brier
    assert cal.after.cross_entropy < cal.before.cross_entropy
    assert Calibration.from_dict(cal.to_dict()) == cal


def test_metrics_on_hand_counted_cases() -> None:
    probs = torch.tensor([0.9, 0.9, 0.1, 0.1])
    labels = torch.tensor([1.0, 0.0, 0.0, 0.0])
    assert brier(probs, labels) == pytest.approx((0.01 + 0.81 + 0.01 + 0.01) / 4)
    # bin 0.1: accuracy 0, confidence 0.1; bin 0.9: accuracy 0.5, confidence 0.9
    assert expected_calibration_error(probs, labels) == pytest.approx(0.5 * 0.1 + 0.5 * 0.4)
    # a tie at the top counts against the positive: precision 1/2
    assert average_precision(probs, labels) == pytest.approx(0.5)
    ranked = torch.tensor([0.8, 0.7, 0.6, 0.5])
    # positives at ranks 1 and 3: (1/1 + 2/3) / 2
    assert average_precision(ranked, torch.tensor([1.0, 0.0, 1.0, 0.0])) == pytest.approx(5 / 6)
    assert math.isnan(average_precision(ranked, torch.zeros(4)))


def test_mismatched_shapes_are_refused() -> None:
    with pytest.raises(ModelError, match="differ"):
        brier(torch.zeros(3), torch.zeros(4))
