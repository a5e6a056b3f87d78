"""Training a behaviour-cloning policy of one task from a dataset's demonstrations.

``train_bc(root, "basic-train@1.0.0", BCTrainConfig(task="stacking", variant="logical"))`` opens
and verifies the version, takes the task's state–action pairs (:mod:`~dominfer.models.bc.pairs`),
sets aside a validation share of the *episodes* (so no step of a held-out demonstration is seen),
and minimises the cross-entropy of the action's name plus that of each argument with Adam, one
epoch over the training pairs at a time. Early stopping keeps the weights of the best epoch —
first one that fits its training pairs (``fit_accuracy``), then the most held-out steps right,
then the most training steps right, then a training loss lower by ``min_loss_drop``
(``_better``) — and stops when no epoch has been better for ``patience`` epochs. The same
config, dataset and seed give the same weights. Accuracy is the share of pairs whose decoded
ground action (:meth:`BCPolicy.decode`) equals the demonstrated one, name and every argument.
"""

from __future__ import annotations

import copy
import random
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import torch
from torch_geometric.data import Batch, Data
from torch_geometric.loader import DataLoader

from dominfer.datasets.dataset import Dataset
from dominfer.errors import ModelError, UnknownNameError
from dominfer.logic.task_catalogue import task_info
from dominfer.logic.vocabulary import Vocabulary
from dominfer.models.bc.features import GraphLayout, Variant
from dominfer.models.bc.pairs import Pair, task_pairs
from dominfer.models.bc.policy import BCPolicy


@dataclass(frozen=True)
class BCTrainConfig:
    """How one policy is trained."""

    task: str  # the task whose demonstrations it imitates (policies are per task)
    variant: Variant = Variant.LOGICAL  # which encoding of the current scene it reads
    max_epochs: int = 300  # upper bound on passes over the training pairs
    patience: int = 40  # epochs without a better score (see _better) before stopping
    min_loss_drop: float = 0.02  # the share by which the training loss must fall to count
    fit_accuracy: float = 0.95  # training accuracy from which held-out accuracy decides
    batch_size: int = 32
    learning_rate: float = 3e-3
    weight_decay: float = 1e-5
    validation_fraction: float = 0.2  # share of the task's episodes held out (at least one)
    seed: int = 0  # split, initialisation and batch order
    hidden: int = 64  # width of the network's embeddings
    heads: int = 4  # attention heads per GAT layer
    layers: int = 3  # GAT layers
    dropout: float = 0.0

    def __post_init__(self) -> None:
        task_info(self.task)  # an unknown name lists the known ones
        if self.variant not in tuple(Variant):
            raise UnknownNameError("variant", str(self.variant), (v.value for v in Variant))
        object.__setattr__(self, "variant", Variant(self.variant))
        if self.max_epochs < 1 or self.patience < 1 or self.batch_size < 1:
            raise ModelError("max_epochs, patience and batch_size must be >= 1")
        if not self.learning_rate > 0 or self.weight_decay < 0:
            raise ModelError("learning_rate must be > 0 and weight_decay >= 0")
        if not 0.0 <= self.fit_accuracy <= 1.0:
            raise ModelError(f"fit_accuracy must lie in [0, 1], got {self.fit_accuracy}")
        if not 0.0 <= self.min_loss_drop < 1.0:
            raise ModelError(f"min_loss_drop must lie in [0, 1), got {self.min_loss_drop}")
        if not 0.0 <= self.validation_fraction < 1.0:
            raise ModelError(
                f"validation_fraction must lie in [0, 1), got {self.validation_fraction}"
            )


@dataclass(frozen=True)
class EpochStats:
    """One epoch: losses and accuracies (validation ones None when nothing is held out)."""

    epoch: int
    train_loss: float  # mean over the epoch's batches, while the weights moved
    train_accuracy: float  # with the weights at the epoch's end
    validation_loss: float | None
    validation_accuracy: float | None


@dataclass(frozen=True)
class BCTrainResult:
    """A trained policy and what its training measured."""

    policy: BCPolicy
    dataset: str  # name@version
    train_episodes: tuple[int, ...]
    validation_episodes: tuple[int, ...]
    train_pairs: int
    validation_pairs: int
    train_accuracy: float  # on the training pairs, with the kept weights
    validation_accuracy: float | None  # on the held-out pairs (None without any)
    best_epoch: int
    epochs: int  # epochs run
    time_s: float
    history: tuple[EpochStats, ...] = field(repr=False, default=())

    def summary(self) -> dict[str, object]:
        """What ``config.json`` records of the training."""
        return {
            "dataset": self.dataset,
            "train_episodes": list(self.train_episodes),
            "validation_episodes": list(self.validation_episodes),
            "train_pairs": self.train_pairs,
            "validation_pairs": self.validation_pairs,
            "train_accuracy": self.train_accuracy,
            "validation_accuracy": self.validation_accuracy,
            "best_epoch": self.best_epoch,
            "epochs": self.epochs,
            "time_s": round(self.time_s, 3),
        }


Progress = Callable[[EpochStats, int], None]  # (the epoch just run, max_epochs)


def split_episodes(
    episodes: Sequence[int], fraction: float, seed: int
) -> tuple[tuple[int, ...], tuple[int, ...]]:
    """(train, validation) episode indices: a seeded shuffle, ``fraction`` of them (at least
    one when there are two or more, none when ``fraction`` is 0) held out."""
    ordered = sorted(set(episodes))
    held = 0 if fraction == 0 or len(ordered) < 2 else max(1, round(fraction * len(ordered)))
    shuffled = list(ordered)
    random.Random(f"bc-split/{seed}").shuffle(shuffled)
    validation = set(shuffled[:held])
    return (
        tuple(e for e in ordered if e not in validation),
        tuple(e for e in ordered if e in validation),
    )


def train_bc(
    root: str | Path,
    ref: str,
    config: BCTrainConfig,
    *,
    vocabulary: Vocabulary | None = None,
    progress: Progress | None = None,
) -> BCTrainResult:
    """Train a policy of ``config.task`` on dataset ``ref`` under ``root`` (module docstring)."""
    started = time.perf_counter()
    vocab = vocabulary or Vocabulary.default()
    dataset = Dataset.open(root, ref)
    if dataset.manifest.vocabulary_fingerprint != vocab.fingerprint():
        raise ModelError(
            "the dataset was built with another vocabulary",
            file=dataset.path / "manifest.json",
            field="vocabulary_fingerprint",
            hint="train with the vocabulary it was built with, or rebuild it",
        )
    pairs = task_pairs(dataset, config.task, continuous=config.variant.continuous)
    if not pairs:
        raise ModelError(
            f"dataset {dataset.ref} has no demonstrated steps of task {config.task!r}",
            file=dataset.path,
        )
    train_eps, val_eps = split_episodes(
        [p.episode_index for p in pairs], config.validation_fraction, config.seed
    )
    _seed_everything(config.seed)
    policy = BCPolicy.create(
        GraphLayout.of(config.variant, vocab),
        vocab,
        config.task,
        hidden=config.hidden,
        heads=config.heads,
        layers=config.layers,
        dropout=config.dropout,
    )
    train = _graphs(policy, [p for p in pairs if p.episode_index in set(train_eps)])
    validation = _graphs(policy, [p for p in pairs if p.episode_index in set(val_eps)])
    optimiser = torch.optim.Adam(
        policy.net.parameters(), lr=config.learning_rate, weight_decay=config.weight_decay
    )
    loader = DataLoader(
        train,
        batch_size=config.batch_size,
        shuffle=True,
        generator=torch.Generator().manual_seed(config.seed),
    )
    best: EpochStats | None = None
    best_epoch = 0
    best_state = copy.deepcopy(policy.net.state_dict())
    history = []
    epoch = 0
    for epoch in range(1, config.max_epochs + 1):
        policy.net.train()
        total, count = 0.0, 0
        for batch in loader:
            optimiser.zero_grad()
            loss = policy.loss(batch)
            loss.backward()  # type: ignore[no-untyped-call]
            optimiser.step()
            total += float(loss.detach()) * batch.num_graphs
            count += batch.num_graphs
        val_loss = _mean_loss(policy, validation) if validation else None
        val_accuracy = accuracy(policy, validation) if validation else None
        stats = EpochStats(epoch, total / count, accuracy(policy, train), val_loss, val_accuracy)
        history.append(stats)
        if progress is not None:
            progress(stats, config.max_epochs)
        if _better(stats, best, config):
            best, best_epoch = stats, epoch
            best_state = copy.deepcopy(policy.net.state_dict())
        elif epoch - best_epoch >= config.patience:
            break
    policy.net.load_state_dict(best_state)
    policy.net.eval()
    return BCTrainResult(
        policy,
        dataset.ref,
        train_eps,
        val_eps,
        len(train),
        len(validation),
        accuracy(policy, train),
        accuracy(policy, validation) if validation else None,
        best_epoch,
        epoch,
        time.perf_counter() - started,
        tuple(history),
    )


def _better(stats: EpochStats, best: EpochStats | None, config: BCTrainConfig) -> bool:
    """True when the weights after ``stats``' epoch beat those after ``best``'s.

    In this order: having learned what it was shown (training accuracy at least
    ``config.fit_accuracy``), then more held-out steps right, then more training steps right;
    with all three equal, a training loss lower by the share ``config.min_loss_drop``, also once
    every training step is right: the first epoch that gets them all right does so by a hair (its
    joint log-probabilities were near uniform, about -2.7 on two-block stacking) and chose the
    wrong block on fresh problems. Held-out accuracy decides only among policies that fit their
    training pairs, and the held-out loss not at all: the demonstrator's arbitrary choices (the
    planner's tie-breaks and detours) make it rise, and a handful of held-out steps is noisy,
    either of which would stop training long before the policy has learned its demonstrations.
    """
    if best is None:
        return True

    def key(s: EpochStats) -> tuple[bool, float, float]:
        return (
            s.train_accuracy >= config.fit_accuracy,
            s.validation_accuracy or 0.0,
            s.train_accuracy,
        )

    if key(stats) != key(best):
        return key(stats) > key(best)
    return stats.train_loss < best.train_loss * (1.0 - config.min_loss_drop)


def _seed_everything(seed: int) -> None:
    random.seed(seed)
    np.random.seed(seed)
    torch.manual_seed(seed)


def _graphs(policy: BCPolicy, pairs: Sequence[Pair]) -> list[Data]:
    return [policy.graph(p.decision, p.action) for p in pairs]


@torch.no_grad()
def _mean_loss(policy: BCPolicy, graphs: Sequence[Data], batch_size: int = 256) -> float:
    policy.net.eval()
    total = 0.0
    for start in range(0, len(graphs), batch_size):
        batch = Batch.from_data_list(list(graphs[start : start + batch_size]))
        total += float(policy.loss(batch)) * batch.num_graphs
    return total / len(graphs)


def accuracy(policy: BCPolicy, graphs: Sequence[Data], batch_size: int = 256) -> float:
    """Share of ``graphs`` whose decoded action equals their target, name and arguments."""
    if not graphs:
        raise ModelError("accuracy of no pairs")
    policy.net.eval()
    right = 0
    for start in range(0, len(graphs), batch_size):
        part = list(graphs[start : start + batch_size])
        for graph, choice in zip(part, policy.decode(Batch.from_data_list(part)), strict=True):
            arity = policy.layout.arities[choice.action]
            gold = tuple(int(i) for i in graph.y_args[0, :arity])
            right += choice.action == int(graph.y_action[0]) and choice.args == gold
    return right / len(graphs)
