"""The one training loop of every model: epochs, early stopping, seeding, torch threads.

``fit(make, train, config, optimizer)`` builds the model (``make()``, a :class:`Learner`) and
fits it to ``train`` one epoch at a time: batches of ``config.batch_size`` in an order shuffled
by a generator seeded with ``config.seed``, the optimiser's step on each batch's loss, then the
learner's measures of the epoch (:class:`EpochStats`). The learner says whether an epoch's
weights beat the best so far; those are kept, and training stops after ``config.patience``
epochs without a better one, or after ``config.epochs``. The model leaves with the best epoch's
weights, in eval mode.

Every random number of the run (initial weights, dropout, augmentation, shuffling) comes from
torch's generator seeded with ``config.seed`` inside a fork of the global random state, which is
left as it was, and torch runs on ``config.threads`` CPU threads (restored after): the same
model, data and config give the same weights bit for bit.

:class:`FitConfig` is the vocabulary every model's training config shares (its own config adds
the rest): ``epochs``, ``patience``, ``batch_size``, ``lr``, ``weight_decay``, ``val_fraction``,
``seed``, ``threads``.
"""

from __future__ import annotations

import copy
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from typing import Any, Generic, Protocol, TypeVar

import torch
from torch import Tensor
from torch_geometric.loader import DataLoader

from dominfer.errors import ModelError


@dataclass(frozen=True, kw_only=True)
class FitConfig:
    """How a model is fitted: the fields every model's training config shares."""

    epochs: int = 300  # at most; early stopping usually ends the run sooner
    patience: int = 20  # epochs without a better one before training stops
    batch_size: int = 32  # training examples per optimiser step
    lr: float = 3e-3  # the optimiser's learning rate
    weight_decay: float = 0.0  # the optimiser's weight decay
    val_fraction: float = 0.2  # share of the examples held out for validation
    seed: int = 0  # initial weights, dropout, shuffling and the validation split
    # CPU threads of torch while training (restored after): the graphs are too small to split,
    # and more threads only wait on each other (15x slower on a busy two-core machine).
    threads: int = 1

    def __post_init__(self) -> None:
        if self.epochs < 1 or self.batch_size < 1 or self.patience < 1 or self.threads < 1:
            raise ModelError(
                f"epochs, batch_size, patience and threads must be >= 1, got {self.epochs}, "
                f"{self.batch_size}, {self.patience}, {self.threads}"
            )
        if not (self.lr > 0.0 and self.weight_decay >= 0.0):
            raise ModelError(
                f"lr must be > 0 and weight_decay >= 0, got {self.lr}, {self.weight_decay}"
            )
        if not 0.0 <= self.val_fraction < 1.0:
            raise ModelError(f"val_fraction must lie in [0, 1), got {self.val_fraction}")


@dataclass(frozen=True)
class EpochStats:
    """One epoch: its losses and, for models that measure them, accuracies (the validation ones
    None when nothing is held out)."""

    epoch: int  # 1-based
    train_loss: float  # mean over the training examples, while the weights moved
    val_loss: float | None = None
    train_accuracy: float | None = None  # with the weights at the epoch's end
    val_accuracy: float | None = None
    best: bool = False  # the best weights so far: the ones kept unless a later epoch beats them


OnEpoch = Callable[[EpochStats], None]
"""Called after every epoch with its stats (a progress bar, a log)."""


class Learner(Protocol):
    """What the loop fits: a module, the loss of a training batch, the measures of an epoch and
    which epoch is better."""

    @property
    def module(self) -> torch.nn.Module:
        """The network whose parameters the optimiser moves."""
        ...

    def loss(self, batch: Any) -> Tensor:
        """The training loss of ``batch`` (the module in training mode)."""
        ...

    def measure(self, epoch: int, train_loss: float) -> EpochStats:
        """The stats after ``epoch``, whose mean training loss was ``train_loss``."""
        ...

    def better(self, stats: EpochStats, best: EpochStats | None) -> bool:
        """True when the weights after ``stats``' epoch beat those of ``best`` (None: none yet)."""
        ...


L = TypeVar("L", bound=Learner)
Optimizer = Callable[..., torch.optim.Optimizer]
"""An optimiser class (or factory) called as ``(parameters, lr=..., weight_decay=...)``."""


@dataclass(frozen=True)
class Fitted(Generic[L]):
    """A fitted learner, with the best epoch's weights, and how its training went."""

    learner: L
    history: tuple[EpochStats, ...]  # every epoch run
    best_epoch: int  # 1-based; 0 when no epoch was better than none (a NaN loss)

    @property
    def epochs(self) -> int:
        """Epochs run."""
        return len(self.history)


def lower_val_loss(stats: EpochStats, best: EpochStats | None, min_delta: float) -> bool:
    """True when ``stats``' validation loss is lower than ``best``'s by more than ``min_delta``:
    the estimators' notion of a better epoch."""
    if stats.val_loss is None:
        return False
    floor = math.inf if best is None or best.val_loss is None else best.val_loss
    return stats.val_loss < floor - min_delta


def fit(
    make: Callable[[], L],
    train: Sequence[Any],
    config: FitConfig,
    optimizer: Optimizer,
    on_epoch: OnEpoch | None = None,
) -> Fitted[L]:
    """Fit the learner ``make()`` builds to ``train`` (module docstring); ``on_epoch`` sees every
    epoch's stats."""
    if not train:
        raise ModelError("no training examples to fit")
    threads = torch.get_num_threads()
    torch.set_num_threads(config.threads)
    try:
        with torch.random.fork_rng(devices=[]):
            torch.manual_seed(config.seed)
            learner = make()
            history, best_epoch = _epochs(learner, train, config, optimizer, on_epoch)
    finally:
        torch.set_num_threads(threads)
    return Fitted(learner, history, best_epoch)


def _epochs(
    learner: Learner,
    train: Sequence[Any],
    config: FitConfig,
    optimizer: Optimizer,
    on_epoch: OnEpoch | None,
) -> tuple[tuple[EpochStats, ...], int]:
    module = learner.module
    shuffle = torch.Generator().manual_seed(config.seed)
    loader = DataLoader(list(train), config.batch_size, shuffle=True, generator=shuffle)
    step = optimizer(module.parameters(), lr=config.lr, weight_decay=config.weight_decay)
    best: EpochStats | None = None
    best_epoch, best_state = 0, copy.deepcopy(module.state_dict())
    history: list[EpochStats] = []
    for epoch in range(1, config.epochs + 1):
        module.train()
        total = 0.0
        for batch in loader:
            step.zero_grad()
            loss = learner.loss(batch)
            loss.backward()  # type: ignore[no-untyped-call]
            step.step()
            total += float(loss.detach()) * batch.num_graphs
        stats = learner.measure(epoch, total / len(train))
        if learner.better(stats, best):
            stats = replace(stats, best=True)
            best, best_epoch = stats, epoch
            best_state = copy.deepcopy(module.state_dict())
        history.append(stats)
        if on_epoch is not None:
            on_epoch(stats)
        if epoch - best_epoch >= config.patience:
            break
    module.load_state_dict(best_state)
    module.eval()
    return tuple(history), best_epoch
