"""The predicate and action estimators of Huang et al.: graph attention over a problem's initial
state and goal, pooled, an MLP, one relevance score per element of the vocabulary.

How the two graphs are combined: one :class:`~dominfer.models.scene_encoder.SceneGraphEncoder`
per estimator reads both the initial-state graph and the goal graph (shared weights), and the MLP
reads the two pooled vectors concatenated, ``[h_init ‖ h_goal]``. Sharing the encoder is right
because both graphs use the same node and edge features for the same predicates over the same
objects, and it halves the parameters a 270-problem training set must fit; the order of the
concatenation tells the MLP which state is which. One graph with init/goal edge types was the
alternative: it would let attention compare a block's initial and goal relations directly, but
most of a goal graph is nodes without edges (``cleaned(o)`` is a node feature), so the goal would
speak mostly through node features that such a graph has to merge with the initial ones.

The predicate and the action estimator are separate networks, as in the paper; they train
together (the loss is the sum of their binary cross-entropies) and are saved as one model.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import torch
from torch import Tensor, nn

from dominfer.errors import ModelError
from dominfer.models.scene_encoder import EncoderConfig, SceneGraphEncoder


@dataclass(frozen=True)
class EstimatorConfig:
    """The shape of both estimators."""

    encoder: EncoderConfig = field(default_factory=EncoderConfig)
    mlp_hidden: int = 64  # width of the MLP's hidden layer

    def __post_init__(self) -> None:
        if self.mlp_hidden < 1:
            raise ModelError(f"mlp_hidden must be >= 1, got {self.mlp_hidden}")

    def to_dict(self) -> dict[str, Any]:
        """The config as a JSON value."""
        return {"encoder": self.encoder.to_dict(), "mlp_hidden": self.mlp_hidden}

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> EstimatorConfig:
        """The config from :meth:`to_dict`'s value."""
        return cls(EncoderConfig.from_dict(data["encoder"]), int(data["mlp_hidden"]))


class RelevanceEstimator(nn.Module):
    """One estimator: logits of the relevance of ``outputs`` elements (predicates or actions).

    Huang et al., "Automated Planning Domain Inference for Task and Motion Planning": a shared
    :class:`SceneGraphEncoder` pools the initial-state and the goal graph of each problem, and an
    MLP maps ``[h_init ‖ h_goal]`` to one logit per element; ``sigmoid(logit)`` is u_e.

    Args:
        node_dim, edge_dim: feature widths of the scene graphs (``FeatureLayout``).
        outputs: number of elements scored (P or A).
        config: the encoder and MLP widths.

    Shapes: a batch of B :class:`~dominfer.datasets.graphs.ProblemGraphs` (``x_init`` [N,
    node_dim], ``edge_index_init`` [2, E], ``edge_attr_init`` [E, edge_dim], the same with
    ``_goal``, ``batch`` [N]) gives logits [B, outputs].
    """

    def __init__(
        self, node_dim: int, edge_dim: int, outputs: int, config: EstimatorConfig | None = None
    ) -> None:
        super().__init__()
        cfg = config or EstimatorConfig()
        if outputs < 1:
            raise ModelError(f"an estimator needs at least one output, got {outputs}")
        self.encoder = SceneGraphEncoder(node_dim, edge_dim, cfg.encoder)
        self.head = nn.Sequential(
            nn.Linear(2 * self.encoder.out_dim, cfg.mlp_hidden),
            nn.ReLU(),
            nn.Dropout(cfg.encoder.dropout),
            nn.Linear(cfg.mlp_hidden, outputs),
        )

    def forward(self, batch: Any) -> Tensor:
        """Logits [B, outputs] of a batch of problem graphs."""
        # Both graphs go through the shared encoder in one call, as one disjoint union: the goal
        # graphs' nodes follow the initial ones' and count as graphs B … 2B − 1.
        graphs = int(batch.num_graphs)
        nodes = int(batch.x_init.shape[0])
        pooled = self.encoder(
            torch.cat([batch.x_init, batch.x_goal]),
            torch.cat([batch.edge_index_init, batch.edge_index_goal + nodes], dim=1),
            torch.cat([batch.edge_attr_init, batch.edge_attr_goal]),
            torch.cat([batch.batch, batch.batch + graphs]),
            2 * graphs,
        )
        logits: Tensor = self.head(torch.cat([pooled[:graphs], pooled[graphs:]], dim=1))
        return logits


class DomainEstimator(nn.Module):
    """The predicate estimator and the action estimator of one vocabulary, side by side.

    Args:
        node_dim, edge_dim: feature widths of the scene graphs.
        predicates, actions: P and A, the numbers of predicates and actions scored.
        config: the shape of both estimators.

    Shapes: a batch of B problem graphs gives (logits_p [B, P], logits_a [B, A]).
    """

    def __init__(
        self,
        node_dim: int,
        edge_dim: int,
        predicates: int,
        actions: int,
        config: EstimatorConfig | None = None,
    ) -> None:
        super().__init__()
        self.config = config or EstimatorConfig()
        self.predicates = RelevanceEstimator(node_dim, edge_dim, predicates, self.config)
        self.actions = RelevanceEstimator(node_dim, edge_dim, actions, self.config)

    def forward(self, batch: Any) -> tuple[Tensor, Tensor]:
        """(logits_p [B, P], logits_a [B, A])."""
        return self.predicates(batch), self.actions(batch)
