"""Training the estimators: ``train_estimator(graphs, vocabulary, TrainConfig)``.

The graphs are of the form the config's estimator reads (``TrainConfig.model.form``): element
graphs for the default element estimators, the vocabulary's graph pairs for the paper's
(:func:`dominfer.datasets.training.load_training_view` gives either).

Binary cross-entropy of both estimators against a problem's label vectors (their sum; for the
element estimators, an element of the task's reference domain that the label left out has the
target ``TrainConfig.reference_target``), AdamW,
a validation split, early stopping on the validation loss (the best epoch's weights are kept),
then a temperature per estimator fitted on the validation split
(:mod:`dominfer.models.calibration`). The loop, its seeding and its threads are every model's
(:func:`dominfer.models.fit.fit`): the same graphs and config give the same weights bit for bit.

:func:`train_on_dataset` is the same on a dataset version's training view, leaving out the composed
tasks (never trained on) and the tasks held out.

The validation split is fixed by each problem's id (a hash salted with the seed), not by the
order of the graphs: adding problems to a dataset moves none of the old ones across.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import torch
from torch import Tensor
from torch_geometric.loader import DataLoader

from dominfer import __version__
from dominfer.datasets.element_graphs import FEATURES_FORMAT, ElementGraphs, generic_roots
from dominfer.datasets.graphs import FeatureLayout, ProblemGraphs
from dominfer.datasets.splits import seed_fraction
from dominfer.errors import ModelError
from dominfer.logic.tasks import is_composed, task_info
from dominfer.logic.vocabulary import Vocabulary
from dominfer.models.calibration import Calibration, CalibrationMetrics, average_precision
from dominfer.models.checkpoint import DatasetRef, ModelCard
from dominfer.models.element_estimator import ElementEstimator
from dominfer.models.estimator import DomainEstimator, EstimatorConfig, mention_columns
from dominfer.models.fit import EpochStats, FitConfig, OnEpoch, fit, lower_val_loss
from dominfer.models.trained import (
    ElementEstimatorSpec,
    EstimatorCard,
    EstimatorSpec,
    TrainedEstimator,
)

Graphs = ProblemGraphs | ElementGraphs


@dataclass(frozen=True, kw_only=True)
class TrainConfig(FitConfig):
    """How the estimators are trained: :class:`~dominfer.models.fit.FitConfig`'s fields (epochs,
    patience, batch size, AdamW's lr and weight decay, validation share, seed, threads) and
    these."""

    patience: int = 20  # epochs without a lower validation loss before training stops
    weight_decay: float = 1e-4  # AdamW's
    min_delta: float = 1e-4  # how much lower the validation loss must be to count as lower
    calibrate: bool = True  # fit the temperatures (False: T = 1)
    # The smallest temperature the fit may choose. The validation split comes from the training
    # tasks, which the network fits almost perfectly, so a free fit sharpens (T = 0.11 for the
    # element estimators' predicates): it turns the soft reference_target into 0 and makes the
    # network surer on a new task than anything it was trained on. 1: calibration may only
    # soften; 0: free (README, "Learned prior").
    min_temperature: float = 1.0
    # The paper's estimator (model.kind "paper"): per training problem and step, the chance
    # that both graphs lose their object types: the types alone tell the training tasks apart
    # (food and a sink: washing), and a model that reads nothing else cannot score a new task's
    # goal; 0: never. The element estimators read no type by name and need none.
    type_dropout: float = 0.5
    # The element estimators' target, in [0, 1), for an element of the task's reference
    # domain that a problem's label left out (the labeller's greedy removal, in name order,
    # dropped it before others that could stand in for it: ``clear`` and ``hand_empty`` on
    # some stacking problems); 0: the labels as they are. Below 1/2, so that such an element
    # stays out of ω_top but ahead of the distractors in L (README, "Learned prior").
    reference_target: float = 0.4
    model: EstimatorConfig = field(default_factory=EstimatorConfig)

    def __post_init__(self) -> None:
        super().__post_init__()
        if not 0.0 <= self.reference_target < 1.0:
            raise ModelError(f"reference_target must lie in [0, 1), got {self.reference_target}")
        if not self.min_temperature >= 0.0:
            raise ModelError(f"min_temperature must be >= 0, got {self.min_temperature}")
        if self.min_delta < 0.0:
            raise ModelError(f"min_delta must be >= 0, got {self.min_delta}")
        if not 0.0 <= self.type_dropout < 1.0:
            raise ModelError(f"type_dropout must lie in [0, 1), got {self.type_dropout}")
        if not self.val_fraction > 0.0:
            raise ModelError(
                f"val_fraction must lie in (0, 1), got {self.val_fraction}",
                hint="the estimators stop early and are calibrated on the validation split",
            )

    def to_dict(self) -> dict[str, Any]:
        """The config as a JSON value (for the model's card)."""
        value = asdict(self)
        value["model"] = self.model.to_dict()
        return value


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


Network = DomainEstimator | ElementEstimator


def _loss(model: Network, batch: Any, reference: float = 0.0) -> Tensor:
    lp, la = model(batch)
    y_p, y_a = batch.y_p, batch.y_a
    if reference and "ref_p" in batch:
        y_p = torch.maximum(y_p, reference * batch.ref_p)
        y_a = torch.maximum(y_a, reference * batch.ref_a)
    bce = torch.nn.functional.binary_cross_entropy_with_logits
    return bce(lp, y_p) + bce(la, y_a)


def _evaluate(model: Network, loader: DataLoader) -> tuple[float, Tensor, Tensor]:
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


def _calibrate(logits: Tensor, labels: Tensor, fit: bool, least: float) -> Calibration:
    if fit:
        return Calibration.fit(logits, labels, least)
    unscaled = CalibrationMetrics.of(logits, labels)
    return Calibration(unscaled, unscaled)


def _label_support(graphs: Sequence[Graphs], layout: FeatureLayout) -> dict[str, dict[str, int]]:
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


class _Estimators:
    """The estimators as the loop's learner (:class:`dominfer.models.fit.Learner`)."""

    def __init__(self, layout: FeatureLayout, val: Sequence[Graphs], cfg: TrainConfig) -> None:
        self.model: Network
        if cfg.model.kind == "paper":
            self.model = DomainEstimator(
                layout.node_dim,
                layout.edge_dim,
                layout.num_predicates,
                layout.num_actions,
                cfg.model,
                mention_columns(layout.node_columns(), layout.relations, layout.predicates),
            )
        else:
            self.model = ElementEstimator(cfg.model)
        self.types = len(layout.types) if cfg.model.kind == "paper" else 0
        self.val_loader = DataLoader(list(val), cfg.batch_size, shuffle=False)
        self.cfg = cfg

    @property
    def module(self) -> torch.nn.Module:
        return self.model

    def loss(self, batch: Any) -> Tensor:
        if self.types and self.cfg.type_dropout:
            _drop_types(batch, self.types, self.cfg.type_dropout)
        return _loss(self.model, batch, self.cfg.reference_target)

    def measure(self, epoch: int, train_loss: float) -> EpochStats:
        val_loss, _, _ = _evaluate(self.model, self.val_loader)
        return EpochStats(epoch, train_loss, val_loss)

    def better(self, stats: EpochStats, best: EpochStats | None) -> bool:
        return lower_val_loss(stats, best, self.cfg.min_delta)


def train_estimator(
    graphs: Sequence[Graphs],
    vocabulary: Vocabulary,
    config: TrainConfig | None = None,
    *,
    dataset: DatasetRef | None = None,
    extra: dict[str, Any] | None = None,
    on_epoch: OnEpoch | None = None,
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
    _check_graphs(labelled[:1], layout, cfg.model)
    started = time.perf_counter()
    fitted = fit(
        lambda: _Estimators(layout, val, cfg), train, cfg, torch.optim.AdamW, on_epoch=on_epoch
    )
    model, history, best_epoch = fitted.learner.model, fitted.history, fitted.best_epoch
    val_loader = DataLoader(val, cfg.batch_size, shuffle=False)
    val_loss, logits, labels = _evaluate(model, val_loader)
    train_loss, _, _ = _evaluate(model, DataLoader(train, cfg.batch_size, shuffle=False))
    p = layout.num_predicates
    cal_p = _calibrate(logits[:, :p], labels[:, :p], cfg.calibrate, cfg.min_temperature)
    cal_a = _calibrate(logits[:, p:], labels[:, p:], cfg.calibrate, cfg.min_temperature)
    took = time.perf_counter() - started
    probs = torch.cat(
        [
            torch.sigmoid(logits[:, :p] / cal_p.temperature),
            torch.sigmoid(logits[:, p:] / cal_a.temperature),
        ],
        dim=1,
    )
    tasks = sorted({str(getattr(g, "task", "")) for g in train if getattr(g, "task", None)})
    facts: dict[str, Any] = {
        "vocabulary_fingerprint": vocabulary.fingerprint(),
        "plugins": vocabulary.plugins(),
        "dataset": dataset,
        "training": {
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
        "metrics": {
            "train_loss": train_loss,
            "val_loss": val_loss,
            "val_average_precision": _mean_ap(probs, labels),
            "calibration": {"predicates": cal_p.to_dict(), "actions": cal_a.to_dict()},
        },
    }
    card: EstimatorCard
    if cfg.model.kind == "paper":
        paper = EstimatorSpec(
            config=cfg.model,
            node_dim=layout.node_dim,
            edge_dim=layout.edge_dim,
            node_columns=layout.node_columns(),
            relations=layout.relations,
            predicates=layout.predicates,
            actions=layout.actions,
            temperature_predicates=cal_p.temperature,
            temperature_actions=cal_a.temperature,
        )
        card = ModelCard(spec=paper, **facts)
    else:
        elements = ElementEstimatorSpec(
            config=cfg.model,
            features=FEATURES_FORMAT,
            generic_types=tuple(generic_roots(vocabulary.types).items()),
            predicates=layout.predicates,
            actions=layout.actions,
            temperature_predicates=cal_p.temperature,
            temperature_actions=cal_a.temperature,
        )
        card = ModelCard(spec=elements, **facts)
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


def _check_graphs(graphs: Sequence[Graphs], layout: FeatureLayout, model: EstimatorConfig) -> None:
    """Raise :class:`ModelError` unless ``graphs`` are of the form ``model`` reads, for the
    vocabulary of ``layout``."""
    for g in graphs:
        if model.kind == "paper":
            fits = isinstance(g, ProblemGraphs) and g.x_init.shape[1] == layout.node_dim
        else:
            fits = isinstance(g, ElementGraphs) and g.f_p.shape[0] == layout.num_predicates
        if not fits or g.y_p.shape[1] != layout.num_predicates:
            raise ModelError(
                f"the graphs are not the {model.form} graphs of this vocabulary that a "
                f"{model.kind} estimator reads",
                hint=f"build them with load_training_view(..., form={model.form!r}) or "
                "dominfer.datasets for the same vocabulary",
            )


def train_on_dataset(
    root: str | Path,
    ref: str,
    config: TrainConfig | None = None,
    *,
    holdout_tasks: Sequence[str] = (),
    vocabulary: Vocabulary | None = None,
    on_epoch: OnEpoch | None = None,
) -> TrainResult:
    """Train on the labelled problems of dataset ``ref`` (``NAME@VERSION`` or ``NAME``) under
    ``root``, except those of composed tasks and of ``holdout_tasks``."""
    from dominfer.datasets.dataset import Dataset
    from dominfer.datasets.training import load_training_view

    vocab = vocabulary or Vocabulary.default()
    for name in holdout_tasks:
        task_info(name)  # an unknown name lists the known ones
    dataset = Dataset.open(root, ref)
    cfg = config or TrainConfig()
    graphs = load_training_view(root, dataset.ref, "all", vocab, cfg.model.form)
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
        cfg,
        dataset=DatasetRef(manifest.name, manifest.version, manifest.fingerprint),
        extra={"holdout_tasks": sorted(held)},
        on_epoch=on_epoch,
    )
