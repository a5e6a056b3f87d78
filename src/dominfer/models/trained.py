"""A trained estimator ready to score: the network, its card, its temperatures.

:class:`TrainedEstimator` is what training returns, what :func:`load_estimator` reads back and
what the ``gat`` prior calls. Its scores are calibrated probabilities: ``sigmoid(logit / T)``
with the temperatures fitted on the validation split (:mod:`dominfer.models.calibration`).
Its card is every model's (:class:`~dominfer.models.checkpoint.ModelCard`) with the spec of its
kind:

- :class:`ElementEstimatorSpec` (kind ``gat-elements``, the default): the architecture, the
  element features' format, the generic types with their ancestors, the predicates and actions
  it was trained on (a record: it scores any vocabulary whose types descend from those generic
  types, its fingerprint decides nothing), and the temperatures;
- :class:`EstimatorSpec` (kind ``gat-relevance``, the paper's estimator, and every
  ``dominfer.estimator/1`` card): the architecture, the node-feature, relation, predicate and
  action columns it was built for, and the temperatures; it scores its training vocabulary only.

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

from dominfer.datasets.element_graphs import (
    FEATURES_FORMAT,
    DemoTrace,
    ElementGraphs,
    check_generic_types,
    element_graphs,
)
from dominfer.datasets.graphs import FeatureLayout, ProblemGraphs, problem_graphs
from dominfer.errors import DatasetError, ModelError
from dominfer.logic.action import State
from dominfer.logic.vocabulary import Vocabulary
from dominfer.models.checkpoint import (
    ModelCard,
    card_kind,
    load_weights,
    read_card,
    save_checkpoint,
)
from dominfer.models.element_estimator import ElementEstimator
from dominfer.models.estimator import DomainEstimator, EstimatorConfig, mention_columns

DEFAULT_MODEL = "default"  # folder of the shipped model inside dominfer.models
ARCHITECTURE = "gat-relevance"  # shared GAT encoder over init and goal, concatenated, MLP
ELEMENTS = "gat-elements"  # GAT over the object–atom graph, shared-weight element scorers

Pair = tuple[Sequence[tuple[str, str]], State, State]
"""A problem as the estimators read it: its objects (name, type), initial state and goal."""


@dataclass(frozen=True)
class EstimatorSpec:
    """The estimators' part of a card: architecture, columns, temperatures."""

    KIND: ClassVar[str] = ARCHITECTURE
    WHAT: ClassVar[str] = "domain estimator"
    WEIGHTS_FORMAT: ClassVar[str] = "dominfer.estimator/1"
    OPEN_VOCABULARY: ClassVar[bool] = False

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


@dataclass(frozen=True)
class ElementEstimatorSpec:
    """The element estimators' part of a card (module docstring)."""

    KIND: ClassVar[str] = ELEMENTS
    WHAT: ClassVar[str] = "domain estimator"
    WEIGHTS_FORMAT: ClassVar[str] = "dominfer.element-estimator/1"
    OPEN_VOCABULARY: ClassVar[bool] = True

    config: EstimatorConfig
    features: str  # FEATURES_FORMAT of the element features it was trained on
    generic_types: tuple[tuple[str, tuple[str, ...]], ...]  # (root, its ancestors), by root
    predicates: tuple[str, ...]  # the predicates it was trained on (a record)
    actions: tuple[str, ...]  # the actions it was trained on (a record)
    temperature_predicates: float = 1.0
    temperature_actions: float = 1.0

    def __post_init__(self) -> None:
        for name in ("temperature_predicates", "temperature_actions"):
            t = getattr(self, name)
            if not (isinstance(t, int | float) and 0.0 < t < float("inf")):
                raise ModelError(f"{name} must be a positive number, got {t!r}", field=name)
        if self.config.kind != "elements":
            raise ModelError(f"an element estimator's config has kind {self.config.kind!r}")
        roots = tuple(sorted((str(k), tuple(map(str, v))) for k, v in self.generic_types))
        object.__setattr__(self, "generic_types", roots)

    def build(self) -> ElementEstimator:
        """A fresh (untrained) network of this architecture."""
        return ElementEstimator(self.config)

    def to_dict(self) -> dict[str, Any]:
        """The spec as a JSON value."""
        return {
            "config": self.config.to_dict(),
            "features": self.features,
            "generic_types": {k: list(v) for k, v in self.generic_types},
            "predicates": list(self.predicates),
            "actions": list(self.actions),
            "temperature": {
                "predicates": self.temperature_predicates,
                "actions": self.temperature_actions,
            },
        }

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> ElementEstimatorSpec:
        """The spec from :meth:`to_dict`'s value."""
        return cls(
            config=EstimatorConfig.from_dict(data["config"]),
            features=str(data["features"]),
            generic_types=tuple(
                (str(k), tuple(map(str, v))) for k, v in data["generic_types"].items()
            ),
            predicates=tuple(map(str, data["predicates"])),
            actions=tuple(map(str, data["actions"])),
            temperature_predicates=float(data["temperature"]["predicates"]),
            temperature_actions=float(data["temperature"]["actions"]),
        )

    def check_layout(self, vocabulary: Vocabulary, source: Path) -> None:
        """Raise :class:`ModelError` unless the network can describe ``vocabulary``: the element
        features are this dominfer's and every type descends from the generic types it knows."""
        if self.features != FEATURES_FORMAT:
            raise ModelError(
                f"the model reads element features {self.features!r}, this dominfer writes "
                f"{FEATURES_FORMAT!r}",
                file=source,
                field="spec.features",
                hint="train it again with this dominfer (dominfer train estimator)",
            )
        try:
            check_generic_types(vocabulary.types, dict(self.generic_types))
        except DatasetError as exc:
            raise ModelError(
                f"this model scores vocabularies whose types descend from "
                f"{', '.join(r for r, _ in self.generic_types)}, and this one's do not: "
                f"{exc.what}",
                file=source,
                field="spec.generic_types",
                hint=exc.hint,
            ) from None

    @classmethod
    def upgrade(cls, data: Mapping[str, Any], source: str | Path) -> dict[str, Any]:
        """No legacy format holds an element estimator."""
        raise ModelError("not an element estimator's card", file=source)


EstimatorCard = ModelCard[EstimatorSpec] | ModelCard[ElementEstimatorSpec]
"""The card of a trained estimator, of either kind."""


def default_model_path() -> Path:
    """The folder of the model that ships with dominfer (trained on the nine basic tasks)."""
    return Path(str(resources.files("dominfer.models") / DEFAULT_MODEL))


class TrainedEstimator:
    """The predicate and action estimators, with their card.

    Args:
        model: the network (put in eval mode here).
        card: its architecture, vocabulary fingerprint, temperatures and metrics.
    """

    def __init__(self, model: DomainEstimator | ElementEstimator, card: EstimatorCard) -> None:
        self.model = model.eval()
        self.card = card

    @property
    def form(self) -> str:
        """The graph form it reads (``dominfer.datasets.training.FORMS``)."""
        return self.card.spec.config.form

    @property
    def predicates(self) -> tuple[str, ...]:
        """The predicates it was trained on (for the paper's estimator, its columns)."""
        return self.card.spec.predicates

    @property
    def actions(self) -> tuple[str, ...]:
        """The actions it was trained on (for the paper's estimator, its columns)."""
        return self.card.spec.actions

    def graphs(
        self,
        vocabulary: Vocabulary,
        pairs: Sequence[Pair],
        demos: Sequence[DemoTrace] = (),
    ) -> list[ProblemGraphs] | list[ElementGraphs]:
        """The inputs of ``pairs`` of a task of ``vocabulary`` (and its demonstrations, which the
        element estimators read), in the form this estimator reads."""
        if self.form == "layout":
            return [problem_graphs(o, i, g, vocabulary) for o, i, g in pairs]
        return [element_graphs(o, i, g, vocabulary, demos) for o, i, g in pairs]

    def logits(self, graphs: Sequence[ProblemGraphs | ElementGraphs]) -> tuple[Tensor, Tensor]:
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

    def probabilities(
        self, graphs: Sequence[ProblemGraphs | ElementGraphs]
    ) -> tuple[Tensor, Tensor]:
        """Calibrated scores u_p [B, P] and u_a [B, A] of ``graphs`` (one row per problem, the
        columns the vocabulary's sorted predicates and actions), in float64: float32 rounds
        sigmoid(z) to 1.0 from z ≈ 17, and the search orders what it removes by these scores."""
        lp, la = self.logits(graphs)
        return (
            torch.sigmoid(lp.double() / self.card.spec.temperature_predicates),
            torch.sigmoid(la.double() / self.card.spec.temperature_actions),
        )

    def save(self, folder: str | Path) -> Path:
        """Write ``model.safetensors`` and ``config.json`` into ``folder``; the folder."""
        return save_checkpoint(folder, self.model, self.card)


def load_estimator(folder: str | Path | None, vocabulary: Vocabulary) -> TrainedEstimator:
    """The estimator saved in ``folder`` (None: the shipped default), of either kind, checked
    against ``vocabulary``; raises :class:`ModelError` for a vocabulary it cannot score or
    damaged files."""
    path = default_model_path() if folder is None else Path(folder)
    if card_kind(path) == ELEMENTS:
        elements = read_card(path, ElementEstimatorSpec, vocabulary)
        return TrainedEstimator(load_weights(path, elements, elements.spec.build()), elements)
    card = read_card(path, EstimatorSpec, vocabulary)
    return TrainedEstimator(load_weights(path, card, card.spec.build()), card)
