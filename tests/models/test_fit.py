"""The one training loop: seeding, threads, early stopping, the best epoch's weights."""

from __future__ import annotations

from typing import Any

import pytest
import torch
from torch_geometric.data import Data

from dominfer.errors import ModelError
from dominfer.models.fit import EpochStats, FitConfig, fit, lower_val_loss


class Line:
    """A linear fit of y = 2x with a noisy first layer, validated on held-out points."""

    def __init__(self, val: list[Data], worse_after: int | None = None) -> None:
        self.net = torch.nn.Sequential(torch.nn.Linear(1, 4), torch.nn.Dropout(0.2))
        self.head = torch.nn.Linear(4, 1)
        self.both = torch.nn.ModuleList([self.net, self.head])
        self.val = val
        self.worse_after = worse_after
        self.states: dict[int, dict[str, torch.Tensor]] = {}  # the weights after each epoch

    @property
    def module(self) -> torch.nn.Module:
        return self.both

    def loss(self, batch: Any) -> torch.Tensor:
        out: torch.Tensor = self.head(self.net(batch.x))
        return torch.nn.functional.mse_loss(out, batch.y)

    def measure(self, epoch: int, train_loss: float) -> EpochStats:
        with torch.no_grad():
            losses = [float(self.loss(d)) for d in self.val]
        val = sum(losses) / len(losses)
        if self.worse_after is not None:  # falls until then, rises after
            val = 10.0 - epoch if epoch <= self.worse_after else 10.0 + epoch
        self.states[epoch] = {k: v.clone() for k, v in self.both.state_dict().items()}
        return EpochStats(epoch, train_loss, val)

    def better(self, stats: EpochStats, best: EpochStats | None) -> bool:
        return lower_val_loss(stats, best, 0.0)


def points(n: int, offset: float = 0.0) -> list[Data]:
    xs = [offset + i / n for i in range(n)]
    return [Data(x=torch.tensor([[x]]), y=torch.tensor([[2 * x]]), num_nodes=1) for x in xs]


TRAIN, VAL = points(16), points(4, 0.03)


def test_the_same_seed_gives_the_same_weights_and_leaves_the_global_state() -> None:
    torch.manual_seed(123)
    before = torch.get_rng_state()
    threads = torch.get_num_threads()
    config = FitConfig(epochs=6, batch_size=4, seed=3, threads=1)
    a = fit(lambda: Line(VAL), TRAIN, config, torch.optim.Adam).learner.module.state_dict()
    b = fit(lambda: Line(VAL), TRAIN, config, torch.optim.Adam).learner.module.state_dict()
    other = FitConfig(epochs=6, batch_size=4, seed=4, threads=1)
    c = fit(lambda: Line(VAL), TRAIN, other, torch.optim.Adam).learner.module.state_dict()
    assert all(torch.equal(a[k], b[k]) for k in a)
    assert not all(torch.equal(a[k], c[k]) for k in a)
    assert torch.equal(torch.get_rng_state(), before) and torch.get_num_threads() == threads


def test_training_stops_after_patience_and_keeps_the_best_epoch() -> None:
    seen: list[EpochStats] = []
    config = FitConfig(epochs=50, patience=3, batch_size=4)
    fitted = fit(lambda: Line(VAL, worse_after=4), TRAIN, config, torch.optim.Adam, seen.append)
    assert fitted.best_epoch == 4 and fitted.epochs == 7 == len(seen)
    assert list(fitted.history) == seen
    assert [s.epoch for s in seen if s.best] == [1, 2, 3, 4]
    learner = fitted.learner
    assert not learner.module.training  # left in eval mode
    kept, fourth, last = learner.module.state_dict(), learner.states[4], learner.states[7]
    assert all(torch.equal(kept[k], fourth[k]) for k in kept)
    assert not all(torch.equal(kept[k], last[k]) for k in kept)


def test_the_config_checks_its_fields() -> None:
    with pytest.raises(ModelError, match="patience"):
        FitConfig(patience=0)
    with pytest.raises(ModelError, match="lr must be > 0"):
        FitConfig(lr=0.0)
    with pytest.raises(ModelError, match=r"val_fraction must lie in \[0, 1\)"):
        FitConfig(val_fraction=1.0)
    with pytest.raises(ModelError, match="no training examples"):
        fit(lambda: Line(VAL), [], FitConfig(), torch.optim.Adam)
