"""A trained estimator on disk: ``model.safetensors`` and ``config.json`` in one folder.

``config.json`` is owned by :class:`EstimatorCard`: the format version, the architecture (its
widths, the node-feature, relation, predicate and action columns it was built for), the
vocabulary fingerprint, the dataset it learned from (name, version, content fingerprint), the
training run, the fitted temperatures, the metrics, and the sha256 of the weights file. The
weights are a flat safetensors state dict: loading reads tensors, never a pickle.

Loading checks, before any tensor is read, that the model was trained for the vocabulary it is
about to score (same fingerprint, same columns), and that the weights are the ones the card
names; any mismatch is a :class:`~dominfer.errors.ModelError` that says what differs.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import torch
from safetensors import SafetensorError
from safetensors.torch import load_file, save_file

from dominfer.atomic import atomic_folder
from dominfer.datasets.graphs import FeatureLayout
from dominfer.errors import ModelError
from dominfer.logic.vocabulary import Vocabulary
from dominfer.models.estimator import DomainEstimator, EstimatorConfig, mention_columns

ESTIMATOR_FORMAT = "dominfer.estimator/1"
CONFIG = "config.json"
WEIGHTS = "model.safetensors"
ARCHITECTURE = "gat-relevance"  # shared GAT encoder over init and goal, concatenated, MLP


@dataclass(frozen=True)
class DatasetRef:
    """The dataset version a model learned from."""

    name: str
    version: str
    fingerprint: str  # the version's content fingerprint (manifest.json)

    def __str__(self) -> str:
        return f"{self.name}@{self.version}"


@dataclass(frozen=True)
class EstimatorCard:
    """What ``config.json`` says about a trained estimator (module docstring)."""

    config: EstimatorConfig
    node_dim: int
    edge_dim: int
    node_columns: tuple[str, ...]  # FeatureLayout.node_columns() of the vocabulary
    relations: tuple[str, ...]  # its edge-feature columns
    predicates: tuple[str, ...]  # the columns of u_p
    actions: tuple[str, ...]  # the columns of u_a
    vocabulary_fingerprint: str
    temperature_predicates: float = 1.0  # the logits are divided by these before the sigmoid
    temperature_actions: float = 1.0
    dataset: DatasetRef | None = None  # None: trained on graphs given in memory
    training: Mapping[str, Any] = field(default_factory=dict)  # config, tasks, time, versions
    metrics: Mapping[str, Any] = field(default_factory=dict)  # losses, calibration, precision
    weights_sha256: str = ""  # of model.safetensors; filled in by save()

    def __post_init__(self) -> None:
        for name in ("temperature_predicates", "temperature_actions"):
            t = getattr(self, name)
            if not (isinstance(t, int | float) and 0.0 < t < float("inf")):
                raise ModelError(f"{name} must be a positive number, got {t!r}", field=name)

    def build(self) -> DomainEstimator:
        """A fresh (untrained) network of this architecture."""
        return DomainEstimator(
            self.node_dim,
            self.edge_dim,
            len(self.predicates),
            len(self.actions),
            self.config,
            mention_columns(self.node_columns, self.relations, self.predicates),
        )

    def to_json(self) -> str:
        """``config.json``'s text."""
        value = {
            "format": ESTIMATOR_FORMAT,
            "architecture": {
                "kind": ARCHITECTURE,
                "config": self.config.to_dict(),
                "node_dim": self.node_dim,
                "edge_dim": self.edge_dim,
                "node_columns": list(self.node_columns),
                "relations": list(self.relations),
                "predicates": list(self.predicates),
                "actions": list(self.actions),
            },
            "vocabulary_fingerprint": self.vocabulary_fingerprint,
            "temperature": {
                "predicates": self.temperature_predicates,
                "actions": self.temperature_actions,
            },
            "dataset": None
            if self.dataset is None
            else {
                "name": self.dataset.name,
                "version": self.dataset.version,
                "fingerprint": self.dataset.fingerprint,
            },
            "training": dict(self.training),
            "metrics": dict(self.metrics),
            "weights": {"file": WEIGHTS, "sha256": self.weights_sha256},
        }
        return json.dumps(value, indent=2, allow_nan=False) + "\n"

    @classmethod
    def from_json(cls, text: str, source: str | Path = CONFIG) -> EstimatorCard:
        """The card from ``config.json``'s text; errors name ``source``."""
        try:
            data = json.loads(text)
        except json.JSONDecodeError as exc:
            raise ModelError(f"not JSON: {exc.msg} (line {exc.lineno})", file=source) from None
        if not isinstance(data, dict) or data.get("format") != ESTIMATOR_FORMAT:
            found = data.get("format") if isinstance(data, dict) else None
            raise ModelError(
                f"not a dominfer estimator config (format {found!r})",
                file=source,
                field="format",
                hint=f"expected {ESTIMATOR_FORMAT}; train one with `dominfer train estimator`",
            )
        try:
            arch = data["architecture"]
            if arch["kind"] != ARCHITECTURE:
                raise ModelError(
                    f"unknown architecture {arch['kind']!r}",
                    file=source,
                    field="architecture.kind",
                    hint=f"this dominfer reads {ARCHITECTURE}",
                )
            ds = data["dataset"]
            return cls(
                config=EstimatorConfig.from_dict(arch["config"]),
                node_dim=int(arch["node_dim"]),
                edge_dim=int(arch["edge_dim"]),
                node_columns=tuple(map(str, arch["node_columns"])),
                relations=tuple(map(str, arch["relations"])),
                predicates=tuple(map(str, arch["predicates"])),
                actions=tuple(map(str, arch["actions"])),
                vocabulary_fingerprint=str(data["vocabulary_fingerprint"]),
                temperature_predicates=float(data["temperature"]["predicates"]),
                temperature_actions=float(data["temperature"]["actions"]),
                dataset=None
                if ds is None
                else DatasetRef(str(ds["name"]), str(ds["version"]), str(ds["fingerprint"])),
                training=dict(data.get("training", {})),
                metrics=dict(data.get("metrics", {})),
                weights_sha256=str(data["weights"]["sha256"]),
            )
        except (KeyError, TypeError, ValueError) as exc:
            if isinstance(exc, ModelError):
                raise
            raise ModelError(f"malformed estimator config: {exc!r}", file=source) from None

    def check_vocabulary(self, vocabulary: Vocabulary, source: str | Path = CONFIG) -> None:
        """Raise :class:`ModelError` unless this model was trained for ``vocabulary``."""
        mine = vocabulary.fingerprint()
        if mine != self.vocabulary_fingerprint:
            raise ModelError(
                f"the model was trained for vocabulary {self.vocabulary_fingerprint[:12]}…, "
                f"this one is {mine[:12]}…",
                file=source,
                field="vocabulary_fingerprint",
                hint="its scores would name other predicates or classifiers; train a model on a "
                "dataset of this vocabulary (dominfer train estimator)",
            )
        layout = FeatureLayout.of(vocabulary)
        if (
            layout.node_columns() != self.node_columns
            or layout.relations != self.relations
            or layout.predicates != self.predicates
            or layout.actions != self.actions
        ):
            raise ModelError(
                "the model's feature or output columns differ from this vocabulary's layout",
                file=source,
                field="architecture",
                hint="the scene-graph layout changed since it was trained; train it again",
            )


def _sha256(path: Path) -> str:
    digest = hashlib.sha256()
    with path.open("rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            digest.update(chunk)
    return digest.hexdigest()


def save_checkpoint(folder: str | Path, model: DomainEstimator, card: EstimatorCard) -> Path:
    """Write ``model``'s weights and ``card`` into ``folder`` (both appear together, or neither
    does); the folder."""
    target = Path(folder)
    state = {k: v.detach().contiguous().cpu() for k, v in model.state_dict().items()}
    with atomic_folder(target, (CONFIG, WEIGHTS)) as stage:
        save_file(state, str(stage / WEIGHTS), metadata={"format": ESTIMATOR_FORMAT})
        sealed = replace(card, weights_sha256=_sha256(stage / WEIGHTS))
        (stage / CONFIG).write_text(sealed.to_json(), encoding="utf-8")
        # the staging files are private (0600); a model is data to share, like any output
        for name in (CONFIG, WEIGHTS):
            (stage / name).chmod(0o644)
    target.chmod(0o755)
    return target


def read_card(folder: str | Path) -> EstimatorCard:
    """The card of the model in ``folder``."""
    path = Path(folder) / CONFIG
    if not path.is_file():
        raise ModelError(
            "no estimator here",
            file=Path(folder),
            hint=f"a model folder holds {CONFIG} and {WEIGHTS} (dominfer train estimator)",
        )
    return EstimatorCard.from_json(path.read_text(encoding="utf-8"), path)


def load_checkpoint(
    folder: str | Path, vocabulary: Vocabulary
) -> tuple[DomainEstimator, EstimatorCard]:
    """The network (in eval mode) and card in ``folder``, checked against ``vocabulary``."""
    card = read_card(folder)
    card.check_vocabulary(vocabulary, Path(folder) / CONFIG)
    weights = Path(folder) / WEIGHTS
    if not weights.is_file():
        raise ModelError("the weights file is missing", file=weights)
    found = _sha256(weights)
    if card.weights_sha256 and found != card.weights_sha256:
        raise ModelError(
            f"the weights' sha256 is {found[:12]}…, the config names {card.weights_sha256[:12]}…",
            file=weights,
            hint="the file was changed or belongs to another model; copy the folder whole",
        )
    try:
        state = load_file(str(weights))
    except (SafetensorError, OSError) as exc:
        raise ModelError(f"cannot read the weights: {exc}", file=weights) from None
    model = card.build()
    try:
        model.load_state_dict(state, strict=True)
    except RuntimeError as exc:
        raise ModelError(
            f"the weights do not fit the architecture in {CONFIG}: {exc}", file=weights
        ) from None
    model.eval()
    return model, card


def count_parameters(model: torch.nn.Module) -> int:
    """Number of trainable numbers in ``model``."""
    return sum(p.numel() for p in model.parameters())
