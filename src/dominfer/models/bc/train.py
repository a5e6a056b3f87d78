"""Training a behaviour-cloning policy of one task from a dataset's demonstrations.

``train_bc(root, "basic-train@1.0.0", BCTrainConfig(task="stacking", variant="logical"))`` opens
and verifies the version, takes the task's state–action pairs (:mod:`~dominfer.models.bc.pairs`),
sets aside a validation share of the *episodes* (so no step of a held-out demonstration is seen),
and minimises the cross-entropy of the action's name plus that of each argument with Adam, one
epoch over the training pairs at a time, in every model's loop (:func:`dominfer.models.fit.fit`:
seeding, threads, early stopping). Early stopping keeps the weights of the best epoch — first
one that fits its training pairs (``fit_accuracy``), then the most held-out steps right, then the
most training steps right, then a training loss lower by ``min_loss_drop`` (``_better``) — and
stops when no epoch has been better for ``patience`` epochs. The same config, dataset and seed
give the same weights. Accuracy is the share of pairs whose decoded ground action
(:meth:`BCPolicy.decode`) equals the demonstrated one, name and every argument.
"""

from __future__ import annotations

import random
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import torch
from torch_geometric.data import Batch, Data

from dominfer.datasets.dataset import Dataset
from dominfer.errors import ModelError, UnknownNameError
from dominfer.logic.tasks import task_info
from dominfer.logic.vocabulary import Vocabulary
from dominfer.models.bc.features import GraphLayout, Variant
from dominfer.models.bc.pairs import Pair, task_pairs
from dominfer.models.bc.policy import BCPolicy, training_graph
from dominfer.models.checkpoint import DatasetRef
from dominfer.models.fit import EpochStats, FitConfig, OnEpoch, fit


@dataclass(frozen=True)
class BCTrainConfig(FitConfig):
    """How one policy is trained: :class:`~dominfer.models.fit.FitConfig`'s fields (epochs,
    patience, batch size, Adam's lr and weight decay, the share of episodes held out, seed,
    threads) and these."""

    task: str  # the task whose demonstrations it imitates (policies are per task)
    variant: Variant = Variant.LOGICAL  # which encoding of the current scene it reads
    patience: int = field(default=40, kw_only=True)  # epochs without a better one (_better)
    weight_decay: float = field(default=1e-5, kw_only=True)  # Adam's
    min_loss_drop: float = 0.02  # the share by which the training loss must fall to count
    fit_accuracy: float = 0.95  # training accuracy from which held-out accuracy decides
    hidden: int = 64  # width of the network's embeddings
    heads: int = 4  # attention heads per GAT layer
    layers: int = 3  # GAT layers
    dropout: float = 0.0

    def __post_init__(self) -> None:
        super().__post_init__()
        task_info(self.task)  # an unknown name lists the known ones
        if self.variant not in tuple(Variant):
            raise UnknownNameError("variant", str(self.variant), (v.value for v in Variant))
        object.__setattr__(self, "variant", Variant(self.variant))
        if not 0.0 <= self.fit_accuracy <= 1.0:
            raise ModelError(f"fit_accuracy must lie in [0, 1], got {self.fit_accuracy}")
        if not 0.0 <= self.min_loss_drop < 1.0:
            raise ModelError(f"min_loss_drop must lie in [0, 1), got {self.min_loss_drop}")


@dataclass(frozen=True)
class BCTrainResult:
    """A trained policy and what its training measured."""

    policy: BCPolicy
    dataset: DatasetRef  # the version it learned from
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
            "dataset": str(self.dataset),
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
    on_epoch: OnEpoch | None = None,
) -> BCTrainResult:
    """Train a policy of ``config.task`` on dataset ``ref`` under ``root`` (module docstring);
    ``on_epoch`` sees every epoch's losses and accuracies."""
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
        [p.episode_index for p in pairs], config.val_fraction, config.seed
    )
    layout = GraphLayout.of(config.variant, vocab)
    train = _graphs(layout, vocab, [p for p in pairs if p.episode_index in set(train_eps)])
    validation = _graphs(layout, vocab, [p for p in pairs if p.episode_index in set(val_eps)])

    def make() -> _Policy:
        policy = BCPolicy.create(
            layout,
            vocab,
            config.task,
            hidden=config.hidden,
            heads=config.heads,
            layers=config.layers,
            dropout=config.dropout,
        )
        return _Policy(policy, train, validation, config)

    fitted = fit(make, train, config, torch.optim.Adam, on_epoch=on_epoch)
    policy = fitted.learner.policy
    return BCTrainResult(
        policy,
        DatasetRef(dataset.manifest.name, dataset.manifest.version, dataset.manifest.fingerprint),
        train_eps,
        val_eps,
        len(train),
        len(validation),
        accuracy(policy, train),
        accuracy(policy, validation) if validation else None,
        fitted.best_epoch,
        fitted.epochs,
        time.perf_counter() - started,
        fitted.history,
    )


class _Policy:
    """A policy being trained, as the loop's learner (:class:`dominfer.models.fit.Learner`)."""

    def __init__(
        self,
        policy: BCPolicy,
        train: Sequence[Data],
        validation: Sequence[Data],
        config: BCTrainConfig,
    ) -> None:
        self.policy = policy
        self.train = train
        self.validation = validation
        self.config = config

    @property
    def module(self) -> torch.nn.Module:
        return self.policy.net

    def loss(self, batch: Any) -> torch.Tensor:
        return self.policy.loss(batch)

    def measure(self, epoch: int, train_loss: float) -> EpochStats:
        held = self.validation
        return EpochStats(
            epoch,
            train_loss,
            _mean_loss(self.policy, held) if held else None,
            accuracy(self.policy, self.train),
            accuracy(self.policy, held) if held else None,
        )

    def better(self, stats: EpochStats, best: EpochStats | None) -> bool:
        return _better(stats, best, self.config)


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
        fits = s.train_accuracy or 0.0
        return (fits >= config.fit_accuracy, s.val_accuracy or 0.0, fits)

    if key(stats) != key(best):
        return key(stats) > key(best)
    return stats.train_loss < best.train_loss * (1.0 - config.min_loss_drop)


def _graphs(layout: GraphLayout, vocabulary: Vocabulary, pairs: Sequence[Pair]) -> list[Data]:
    return [training_graph(layout, vocabulary, p.decision, p.action) for p in pairs]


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
