"""Training the estimators: ``train_estimator(graphs, vocabulary, TrainConfig)``.

Binary cross-entropy of both estimators against a problem's label vectors (their sum), AdamW,
a validation split, early stopping on the validation loss (the best epoch's weights are kept),
then a temperature per estimator fitted on the validation split
(:mod:`dominfer.models.calibration`). CPU by default; the same graphs and config give the same
weights bit for bit: the run draws every random number (initial weights, dropout, shuffling)
from generators seeded by ``TrainConfig.seed`` and leaves the global random state as it was.

:func:`train_on_dataset` is the same on a dataset version's training view, leaving out the composed
tasks (never trained on) and the tasks held out.

The validation split is fixed by each problem's id (a hash salted with the seed), not by the
order of the graphs: adding problems to a dataset moves none of the old ones across.
"""

from __future__ import annotations

import copy
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import torch
from torch import Tensor
from torch_geometric.loader import DataLoader

from dominfer import __version__
from dominfer.datasets.graphs import FeatureLayout, ProblemGraphs
from dominfer.datasets.splits import seed_fraction
from dominfer.errors import ModelError
from dominfer.logic.task_catalogue import is_composed, task_info
from dominfer.logic.vocabulary import Vocabulary
from dominfer.models.calibration import Calibration, CalibrationMetrics, average_precision
from dominfer.models.checkpoint import DatasetRef, EstimatorCard
from dominfer.models.estimator import DomainEstimator, EstimatorConfig, mention_columns
from dominfer.models.trained import TrainedEstimator


@dataclass(frozen=True)
class TrainConfig:
    """How the estimators are trained."""

    epochs: int = 300  # at most; early stopping usually ends the run sooner
    batch_size: int = 32
    lr: float = 3e-3  # AdamW's learning rate
    weight_decay: float = 1e-4
    patience: int = 20  # epochs without a lower validation loss before training stops
    min_delta: float = 1e-4  # how much lower the validation loss must be to count as lower
    val_fraction: float = 0.2  # share of the problems held out for validation and calibration
    seed: int = 0  # initial weights, dropout, shuffling and the validation split
    calibrate: bool = True  # fit the temperatures (False: T = 1)
    # CPU threads of torch while training (restored after): scene graphs of a few objects are
    # too small to split, and more threads only wait on each other (15x slower on a busy
    # two-core machine).
    threads: int = 1
    # Per training problem and step, the chance that both graphs lose their object types: the
    # types alone tell the training tasks apart (food and a sink: washing), and a model that
    # reads nothing else cannot score a new task's goal; 0: never.
    type_dropout: float = 0.5
    model: EstimatorConfig = field(default_factory=EstimatorConfig)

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
        if self.min_delta < 0.0:
            raise ModelError(f"min_delta must be >= 0, got {self.min_delta}")
        if not 0.0 <= self.type_dropout < 1.0:
            raise ModelError(f"type_dropout must lie in [0, 1), got {self.type_dropout}")
        if not 0.0 < self.val_fraction < 1.0:
            raise ModelError(f"val_fraction must lie in (0, 1), got {self.val_fraction}")

    def to_dict(self) -> dict[str, Any]:
        """The config as a JSON value (for the model's card)."""
        value = asdict(self)
        value["model"] = self.model.to_dict()
        return value


@dataclass(frozen=True)
class EpochStats:
    """The losses after one epoch."""

    epoch: int  # 1-based
    train_loss: float  # mean over the training problems, predicates + actions
    val_loss: float
    best: bool  # the lowest validation loss so far


@dataclass(frozen=True)
class TrainResult:
    """A trained estimator and how its training went."""

    estimator: TrainedEstimator
    history: tuple[EpochStats, ...]
    best_epoch: int
    train_problems: tuple[str, ...]
    val_problems: tuple[str, ...]
    calibration_predicates: Calibration
    calibration_actions: Calibration
    time_s: float

    @property
    def stopped_early(self) -> bool:
        """True when the validation loss stopped improving before the last epoch allowed."""
        return self.history[-1].epoch < int(self.estimator.card.training["config"]["epochs"])


def problem_id(graph: ProblemGraphs, index: int) -> str:
    """The id the validation split hashes: the graph's ``problem`` attribute, else its index."""
    name = getattr(graph, "problem", None)
    return str(name) if name is not None else f"#{index}"


def split_validation(
    graphs: Sequence[ProblemGraphs], fraction: float, seed: int
) -> tuple[list[ProblemGraphs], list[ProblemGraphs]]:
    """(train, validation) by a hash of each problem's id salted with ``seed``: a problem is
    validated on when its hash falls below ``fraction``. Of two or more problems, each side gets
    at least one (the lowest hash validates, the highest trains)."""
    keyed = sorted(
        (seed_fraction(problem_id(g, i), f"validation/{seed}"), i) for i, g in enumerate(graphs)
    )
    val_index = {i for f, i in keyed if f < fraction}
    if len(keyed) >= 2:
        val_index.add(keyed[0][1])
        val_index.discard(keyed[-1][1])
    train = [g for i, g in enumerate(graphs) if i not in val_index]
    val = [g for i, g in enumerate(graphs) if i in val_index]
    return train, val


def _loss(model: DomainEstimator, batch: Any) -> Tensor:
    lp, la = model(batch)
    bce = torch.nn.functional.binary_cross_entropy_with_logits
    return bce(lp, batch.y_p) + bce(la, batch.y_a)


def _evaluate(model: DomainEstimator, loader: DataLoader) -> tuple[float, Tensor, Tensor]:
    """Mean loss, logits and labels ([n, P + A] each, predicates first) over ``loader``."""
    model.eval()
    total, count = 0.0, 0
    logits, labels = [], []
    with torch.no_grad():
        for batch in loader:
            lp, la = model(batch)
            bce = torch.nn.functional.binary_cross_entropy_with_logits
            loss = bce(lp, batch.y_p) + bce(la, batch.y_a)
            total += float(loss) * batch.num_graphs
            count += batch.num_graphs
            logits.append(torch.cat([lp, la], dim=1))
            labels.append(torch.cat([batch.y_p, batch.y_a], dim=1))
    return total / max(count, 1), torch.cat(logits), torch.cat(labels)


def _calibrate(logits: Tensor, labels: Tensor, fit: bool) -> Calibration:
    if fit:
        return Calibration.fit(logits, labels)
    unscaled = CalibrationMetrics.of(logits, labels)
    return Calibration(unscaled, unscaled)


def _label_support(
    graphs: Sequence[ProblemGraphs], layout: FeatureLayout
) -> dict[str, dict[str, int]]:
    """Per predicate and action, how many training problems need it (for the card: where it is
    0, the model has only ever seen the element unneeded)."""
    y_p = torch.cat([g.y_p for g in graphs]).sum(dim=0)
    y_a = torch.cat([g.y_a for g in graphs]).sum(dim=0)
    return {
        "predicates": {n: int(c) for n, c in zip(layout.predicates, y_p, strict=True)},
        "actions": {n: int(c) for n, c in zip(layout.actions, y_a, strict=True)},
    }


def _mean_ap(scores: Tensor, labels: Tensor) -> float:
    values = [average_precision(s, y) for s, y in zip(scores, labels, strict=True)]
    kept = [v for v in values if not math.isnan(v)]
    return sum(kept) / len(kept) if kept else math.nan


def _drop_types(batch: Any, types: int, p: float) -> None:
    """Zero the type columns of both graphs of a random share ``p`` of the batch's problems."""
    dropped = torch.rand(int(batch.num_graphs)) < p
    keep = (~dropped[batch.batch]).to(batch.x_init.dtype).unsqueeze(1)
    for key in ("x_init", "x_goal"):
        x = batch[key].clone()
        x[:, :types] = x[:, :types] * keep
        batch[key] = x


def _fit(
    train: Sequence[ProblemGraphs],
    val: Sequence[ProblemGraphs],
    layout: FeatureLayout,
    cfg: TrainConfig,
    on_epoch: Callable[[EpochStats], None] | None,
) -> tuple[DomainEstimator, list[EpochStats], int]:
    """The training loop: the network with the best epoch's weights, the epochs, the best one."""
    history: list[EpochStats] = []
    with torch.random.fork_rng(devices=[]):
        torch.manual_seed(cfg.seed)
        model = DomainEstimator(
            layout.node_dim,
            layout.edge_dim,
            layout.num_predicates,
            layout.num_actions,
            cfg.model,
            mention_columns(layout.node_columns(), layout.relations, layout.predicates),
        )
        shuffle = torch.Generator().manual_seed(cfg.seed)
        train_loader = DataLoader(train, cfg.batch_size, shuffle=True, generator=shuffle)
        val_loader = DataLoader(val, cfg.batch_size, shuffle=False)
        optimizer = torch.optim.AdamW(model.parameters(), lr=cfg.lr, weight_decay=cfg.weight_decay)
        best_loss, best_epoch, best_state = math.inf, 0, copy.deepcopy(model.state_dict())
        for epoch in range(1, cfg.epochs + 1):
            model.train()
            total = 0.0
            for batch in train_loader:
                if cfg.type_dropout:
                    _drop_types(batch, len(layout.types), cfg.type_dropout)
                optimizer.zero_grad()
                loss = _loss(model, batch)
                loss.backward()  # type: ignore[no-untyped-call]
                optimizer.step()
                total += float(loss.detach()) * batch.num_graphs
            val_loss, _, _ = _evaluate(model, val_loader)
            better = val_loss < best_loss - cfg.min_delta
            if better:
                best_loss, best_epoch = val_loss, epoch
                best_state = copy.deepcopy(model.state_dict())
            stats = EpochStats(epoch, total / len(train), val_loss, better)
            history.append(stats)
            if on_epoch is not None:
                on_epoch(stats)
            if epoch - best_epoch >= cfg.patience:
                break
        model.load_state_dict(best_state)
    return model, history, best_epoch


def train_estimator(
    graphs: Sequence[ProblemGraphs],
    vocabulary: Vocabulary,
    config: TrainConfig | None = None,
    *,
    dataset: DatasetRef | None = None,
    extra: dict[str, Any] | None = None,
    on_epoch: Callable[[EpochStats], None] | None = None,
) -> TrainResult:
    """Train the predicate and action estimators on the labelled ``graphs`` (module docstring).

    ``dataset`` names where the graphs came from and ``extra`` adds facts to the card's
    ``training`` record (the tasks held out, say); ``on_epoch`` sees every epoch's losses.
    """
    cfg = config or TrainConfig()
    layout = FeatureLayout.of(vocabulary)
    labelled = [g for g in graphs if bool(getattr(g, "labelled", True))]
    ids = {id(g): problem_id(g, i) for i, g in enumerate(labelled)}
    train, val = split_validation(labelled, cfg.val_fraction, cfg.seed)
    if not train or not val:
        raise ModelError(
            f"{len(labelled)} labelled problems give {len(train)} to train on and {len(val)} to "
            "validate on",
            hint="give more problems, or another val_fraction or seed",
        )
    for g in labelled[:1]:
        if g.x_init.shape[1] != layout.node_dim or g.y_p.shape[1] != layout.num_predicates:
            raise ModelError(
                "the graphs were not built with this vocabulary's feature layout",
                hint="build them with dominfer.datasets.graphs for the same vocabulary",
            )
    started = time.perf_counter()
    threads = torch.get_num_threads()
    torch.set_num_threads(cfg.threads)
    try:
        model, history, best_epoch = _fit(train, val, layout, cfg, on_epoch)
    finally:
        torch.set_num_threads(threads)
    val_loader = DataLoader(val, cfg.batch_size, shuffle=False)
    val_loss, logits, labels = _evaluate(model, val_loader)
    train_loss, _, _ = _evaluate(model, DataLoader(train, cfg.batch_size, shuffle=False))
    p = layout.num_predicates
    cal_p = _calibrate(logits[:, :p], labels[:, :p], cfg.calibrate)
    cal_a = _calibrate(logits[:, p:], labels[:, p:], cfg.calibrate)
    took = time.perf_counter() - started
    probs = torch.cat(
        [
            torch.sigmoid(logits[:, :p] / cal_p.temperature),
            torch.sigmoid(logits[:, p:] / cal_a.temperature),
        ],
        dim=1,
    )
    tasks = sorted({str(getattr(g, "task", "")) for g in train if getattr(g, "task", None)})
    card = EstimatorCard(
        config=cfg.model,
        node_dim=layout.node_dim,
        edge_dim=layout.edge_dim,
        node_columns=layout.node_columns(),
        relations=layout.relations,
        predicates=layout.predicates,
        actions=layout.actions,
        vocabulary_fingerprint=vocabulary.fingerprint(),
        temperature_predicates=cal_p.temperature,
        temperature_actions=cal_a.temperature,
        dataset=dataset,
        training={
            "config": cfg.to_dict(),
            "train_tasks": tasks,
            "train_problems": len(train),
            "val_problems": len(val),
            "label_support": _label_support(train, layout),
            "epochs_run": len(history),
            "best_epoch": best_epoch,
            "time_s": round(took, 2),
            "dominfer_version": __version__,
            "torch_version": torch.__version__,
            **(extra or {}),
        },
        metrics={
            "train_loss": train_loss,
            "val_loss": val_loss,
            "val_average_precision": _mean_ap(probs, labels),
            "calibration": {"predicates": cal_p.to_dict(), "actions": cal_a.to_dict()},
        },
    )
    return TrainResult(
        TrainedEstimator(model, card),
        tuple(history),
        best_epoch,
        tuple(ids[id(g)] for g in train),
        tuple(ids[id(g)] for g in val),
        cal_p,
        cal_a,
        took,
    )


def train_on_dataset(
    root: str | Path,
    ref: str,
    config: TrainConfig | None = None,
    *,
    holdout_tasks: Sequence[str] = (),
    vocabulary: Vocabulary | None = None,
    on_epoch: Callable[[EpochStats], None] | None = None,
) -> TrainResult:
    """Train on the labelled problems of dataset ``ref`` (``NAME@VERSION`` or ``NAME``) under
    ``root``, except those of composed tasks and of ``holdout_tasks``."""
    from dominfer.datasets.dataset import Dataset
    from dominfer.datasets.training import load_training_view

    vocab = vocabulary or Vocabulary.default()
    for name in holdout_tasks:
        task_info(name)  # an unknown name lists the known ones
    dataset = Dataset.open(root, ref)
    graphs = load_training_view(root, dataset.ref, "all", vocab)
    held = set(holdout_tasks)
    kept = [g for g in graphs if not is_composed(g.task) and g.task not in held]
    if not kept:
        raise ModelError(
            f"{dataset.ref} has no labelled problems of a basic task left to train on",
            file=dataset.path,
            hint="generate one with `dominfer dataset generate NAME --task TASK ...`",
        )
    manifest = dataset.manifest
    return train_estimator(
        kept,
        vocab,
        config,
        dataset=DatasetRef(manifest.name, manifest.version, manifest.fingerprint),
        extra={"holdout_tasks": sorted(held)},
        on_epoch=on_epoch,
    )
