"""A trained estimator ready to score: the network, its card, its temperatures.

:class:`TrainedEstimator` is what training returns, what :func:`load_estimator` reads back and
what the ``gat`` prior calls. Its scores are calibrated probabilities: ``sigmoid(logit / T)``
with the temperatures fitted on the validation split (:mod:`dominfer.models.calibration`).
Its card is every model's (:class:`~dominfer.models.checkpoint.ModelCard`) with an
:class:`EstimatorSpec`: the architecture, the node-feature, relation, predicate and action
columns it was built for, and the temperatures.

The default model, trained on the nine basic tasks (README, "Learned prior"), ships inside the
package: :func:`default_model_path`.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any, ClassVar

import torch
from torch import Tensor
from torch_geometric.loader import DataLoader

from dominfer.datasets.graphs import FeatureLayout, ProblemGraphs
from dominfer.errors import ModelError
from dominfer.logic.vocabulary import Vocabulary
from dominfer.models.checkpoint import ModelCard, load_weights, read_card, save_checkpoint
from dominfer.models.estimator import DomainEstimator, EstimatorConfig, mention_columns

DEFAULT_MODEL = "default"  # folder of the shipped model inside dominfer.models
ARCHITECTURE = "gat-relevance"  # shared GAT encoder over init and goal, concatenated, MLP


@dataclass(frozen=True)
class EstimatorSpec:
    """The estimators' part of a card: architecture, columns, temperatures."""

    KIND: ClassVar[str] = ARCHITECTURE
    WHAT: ClassVar[str] = "domain estimator"
    WEIGHTS_FORMAT: ClassVar[str] = "dominfer.estimator/1"

    config: EstimatorConfig
    node_dim: int
    edge_dim: int
    node_columns: tuple[str, ...]  # FeatureLayout.node_columns() of the vocabulary
    relations: tuple[str, ...]  # its edge-feature columns
    predicates: tuple[str, ...]  # the columns of u_p
    actions: tuple[str, ...]  # the columns of u_a
    temperature_predicates: float = 1.0  # the logits are divided by these before the sigmoid
    temperature_actions: float = 1.0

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

    def to_dict(self) -> dict[str, Any]:
        """The spec as a JSON value."""
        return {
            "config": self.config.to_dict(),
            "node_dim": self.node_dim,
            "edge_dim": self.edge_dim,
            "node_columns": list(self.node_columns),
            "relations": list(self.relations),
            "predicates": list(self.predicates),
            "actions": list(self.actions),
            "temperature": {
                "predicates": self.temperature_predicates,
                "actions": self.temperature_actions,
            },
        }

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> EstimatorSpec:
        """The spec from :meth:`to_dict`'s value."""
        return cls(
            config=EstimatorConfig.from_dict(data["config"]),
            node_dim=int(data["node_dim"]),
            edge_dim=int(data["edge_dim"]),
            node_columns=tuple(map(str, data["node_columns"])),
            relations=tuple(map(str, data["relations"])),
            predicates=tuple(map(str, data["predicates"])),
            actions=tuple(map(str, data["actions"])),
            temperature_predicates=float(data["temperature"]["predicates"]),
            temperature_actions=float(data["temperature"]["actions"]),
        )

    def check_layout(self, vocabulary: Vocabulary, source: Path) -> None:
        """Raise :class:`ModelError` unless the columns are ``vocabulary``'s feature layout."""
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
                field="spec",
                hint="the scene-graph layout changed since it was trained; train it again",
            )

    @classmethod
    def upgrade(cls, data: Mapping[str, Any], source: str | Path) -> dict[str, Any]:
        """A ``dominfer.estimator/1`` card (architecture and temperature apart) as the current
        format's value."""
        arch = dict(data["architecture"])
        kind = arch.pop("kind")
        if kind != ARCHITECTURE:
            raise ModelError(
                f"unknown architecture {kind!r}",
                file=source,
                field="architecture.kind",
                hint=f"this dominfer reads {ARCHITECTURE}",
            )
        return {
            **data,
            "kind": ARCHITECTURE,
            "spec": {**arch, "temperature": data["temperature"]},
        }


EstimatorCard = ModelCard[EstimatorSpec]
"""The card of a trained estimator."""


def default_model_path() -> Path:
    """The folder of the model that ships with dominfer (trained on the nine basic tasks)."""
    return Path(str(resources.files("dominfer.models") / DEFAULT_MODEL))


class TrainedEstimator:
    """The predicate and action estimators of one vocabulary, with their card.

    Args:
        model: the network (put in eval mode here).
        card: its architecture, vocabulary fingerprint, temperatures and metrics.
    """

    def __init__(self, model: DomainEstimator, card: EstimatorCard) -> None:
        self.model = model.eval()
        self.card = card

    @property
    def predicates(self) -> tuple[str, ...]:
        """The predicates scored, in column order."""
        return self.card.spec.predicates

    @property
    def actions(self) -> tuple[str, ...]:
        """The actions scored, in column order."""
        return self.card.spec.actions

    def logits(self, graphs: Sequence[ProblemGraphs]) -> tuple[Tensor, Tensor]:
        """Raw logits ([B, P], [B, A]) of ``graphs``, before the temperatures."""
        if not graphs:
            raise ModelError("no problem graphs to score")
        parts_p, parts_a = [], []
        with torch.no_grad():
            for batch in DataLoader(list(graphs), batch_size=64, shuffle=False):
                lp, la = self.model(batch)
                parts_p.append(lp)
                parts_a.append(la)
        return torch.cat(parts_p), torch.cat(parts_a)

    def probabilities(self, graphs: Sequence[ProblemGraphs]) -> tuple[Tensor, Tensor]:
        """Calibrated scores u_p [B, P] and u_a [B, A] of ``graphs`` (one row per problem)."""
        lp, la = self.logits(graphs)
        return (
            torch.sigmoid(lp / self.card.spec.temperature_predicates),
            torch.sigmoid(la / self.card.spec.temperature_actions),
        )

    def save(self, folder: str | Path) -> Path:
        """Write ``model.safetensors`` and ``config.json`` into ``folder``; the folder."""
        return save_checkpoint(folder, self.model, self.card)


def load_estimator(folder: str | Path | None, vocabulary: Vocabulary) -> TrainedEstimator:
    """The estimator saved in ``folder`` (None: the shipped default), checked against
    ``vocabulary``; raises :class:`ModelError` for another vocabulary or damaged files."""
    path = default_model_path() if folder is None else Path(folder)
    card = read_card(path, EstimatorSpec, vocabulary)
    return TrainedEstimator(load_weights(path, card, card.spec.build()), card)
