"""The predicate and action estimators of Huang et al.: graph attention over a problem's initial
state and goal, pooled, an MLP, one relevance score per element of the vocabulary.

This is the paper's estimator, ``EstimatorConfig(kind="paper")``, kept to compare with: it reads
the vocabulary's feature layout (:mod:`dominfer.datasets.graphs`) and scores that vocabulary
only. dominfer's default, ``kind="elements"``, scores each element from its own features with
shared weights, so that it scores predicates and actions it never saw
(:mod:`dominfer.models.element_estimator`).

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

**Mentions** (``EstimatorConfig.mentions``, our addition to the paper): the predicate estimator's
logit of p also gets ``w · m_p``, with m_p = (p holds somewhere in the goal, p holds somewhere in
the initial state, both) read off the two graphs and w three weights shared by every predicate.
The MLP's per-predicate outputs learn "this task needs p" only for the predicates some training
task needed; the shared weights learn "a predicate the goal states is needed" once and carry it
to predicates and tasks never trained on (leave-one-task-out: ``drawn`` for painting).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import torch
from torch import Tensor, nn
from torch_geometric.utils import scatter

from dominfer.errors import ModelError
from dominfer.models.scene_encoder import EncoderConfig, SceneGraphEncoder

KINDS = ("elements", "paper")
"""The estimator architectures: shared weights over element features, or the paper's."""


def _element_encoder() -> EncoderConfig:
    # half the paper's width, two layers: as precise leave-one-task-out on basic-train, and
    # trains in a third of the time (README, "Learned prior")
    return EncoderConfig(hidden=32, layers=2, heads=2)


@dataclass(frozen=True)
class EstimatorConfig:
    """The shape of both estimators (:meth:`paper` for the paper's estimator)."""

    encoder: EncoderConfig = field(default_factory=_element_encoder)
    mlp_hidden: int = 64  # width of the MLP's hidden layer(s)
    # kind "paper": add the shared-weight term of what the goal and initial state say of each
    # predicate to its logit (module docstring); False: the paper's estimator as it is.
    mentions: bool = True
    # "elements": one network per estimator scoring each element from its features, so any
    # vocabulary (dominfer.models.element_estimator); "paper": one output per element of the
    # vocabulary trained on (this module).
    kind: str = "elements"
    # kind "elements": read the object–atom graph's context beside the element features
    # (False: the element features alone, no graph attention).
    context: bool = True

    def __post_init__(self) -> None:
        if self.mlp_hidden < 1:
            raise ModelError(f"mlp_hidden must be >= 1, got {self.mlp_hidden}")
        if self.kind not in KINDS:
            raise ModelError(
                f"unknown estimator kind {self.kind!r}", hint=f"known kinds: {', '.join(KINDS)}"
            )

    @classmethod
    def paper(cls) -> EstimatorConfig:
        """The paper's estimator as dominfer shipped it before the element estimators: a
        3-layer, 4-head, 64 wide encoder, with mentions."""
        return cls(EncoderConfig(), 64, mentions=True, kind="paper")

    @property
    def form(self) -> str:
        """The graph form the estimator reads (``dominfer.datasets.training.FORMS``)."""
        return "layout" if self.kind == "paper" else "elements"

    def to_dict(self) -> dict[str, Any]:
        """The config as a JSON value."""
        return {
            "kind": self.kind,
            "encoder": self.encoder.to_dict(),
            "mlp_hidden": self.mlp_hidden,
            "mentions": self.mentions,
            "context": self.context,
        }

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> EstimatorConfig:
        """The config from :meth:`to_dict`'s value (without ``kind``: a paper estimator, as
        every card before the element estimators)."""
        return cls(
            EncoderConfig.from_dict(data["encoder"]),
            int(data["mlp_hidden"]),
            bool(data.get("mentions", False)),
            str(data.get("kind", "paper")),
            bool(data.get("context", True)),
        )


def mention_columns(
    node_columns: Sequence[str], relations: Sequence[str], predicates: Sequence[str]
) -> tuple[tuple[int, int], ...]:
    """Per predicate, its column in the node features and in the edge features (-1: none),
    from the names of :class:`~dominfer.datasets.graphs.FeatureLayout`'s columns."""
    node = {name: i for i, name in enumerate(node_columns)}
    edge = {name: i for i, name in enumerate(relations)}
    return tuple((node.get(p, -1), edge.get(p, -1)) for p in predicates)


class Mentions(nn.Module):
    """m_p per graph: whether predicate p holds of some node (unary, nullary) or edge (binary
    and wider) of the goal graph, of the initial graph, and of both; [B, P, 3].

    Args:
        columns: per predicate, (node-feature column, edge-feature column), -1 where none
            (:func:`mention_columns`).
    """

    node: Tensor  # buffers: per predicate, its node and edge column, and which it has
    edge: Tensor
    is_node: Tensor
    is_edge: Tensor

    def __init__(self, columns: Sequence[tuple[int, int]]) -> None:
        super().__init__()
        node = torch.tensor([max(n, 0) for n, _ in columns], dtype=torch.long)
        edge = torch.tensor([max(e, 0) for _, e in columns], dtype=torch.long)
        self.register_buffer("node", node, persistent=False)
        self.register_buffer("edge", edge, persistent=False)
        self.register_buffer(
            "is_node", torch.tensor([n >= 0 for n, _ in columns]), persistent=False
        )
        self.register_buffer(
            "is_edge", torch.tensor([e >= 0 for _, e in columns]), persistent=False
        )

    def holds(
        self, x: Tensor, edge_index: Tensor, edge_attr: Tensor, batch: Tensor, b: int
    ) -> Tensor:
        """[B, P]: 1 where the predicate holds somewhere in the graph."""
        on_nodes = scatter(x[:, self.node], batch, dim=0, dim_size=b, reduce="sum")
        if edge_attr.shape[0] and edge_attr.shape[1]:
            on_edges = scatter(
                edge_attr[:, self.edge], batch[edge_index[0]], dim=0, dim_size=b, reduce="sum"
            )
        else:
            on_edges = torch.zeros_like(on_nodes)
        found = torch.where(self.is_node, on_nodes, torch.where(self.is_edge, on_edges, 0.0))
        return (found > 0).to(x.dtype)

    def forward(self, batch: Any) -> Tensor:
        """[B, P, 3]: (in the goal, in the initial state, in both)."""
        b = int(batch.num_graphs)
        goal = self.holds(batch.x_goal, batch.edge_index_goal, batch.edge_attr_goal, batch.batch, b)
        init = self.holds(batch.x_init, batch.edge_index_init, batch.edge_attr_init, batch.batch, b)
        return torch.stack([goal, init, goal * init], dim=2)


class RelevanceEstimator(nn.Module):
    """One estimator: logits of the relevance of ``outputs`` elements (predicates or actions).

    Huang et al., "Automated Planning Domain Inference for Task and Motion Planning": a shared
    :class:`SceneGraphEncoder` pools the initial-state and the goal graph of each problem, and an
    MLP maps ``[h_init ‖ h_goal]`` to one logit per element; ``sigmoid(logit)`` is u_e.

    Args:
        node_dim, edge_dim: feature widths of the scene graphs (``FeatureLayout``).
        outputs: number of elements scored (P or A).
        config: the encoder and MLP widths.
        mentions: for a predicate estimator with mentions, each predicate's feature columns
            (:func:`mention_columns`); None: none.

    Shapes: a batch of B :class:`~dominfer.datasets.graphs.ProblemGraphs` (``x_init`` [N,
    node_dim], ``edge_index_init`` [2, E], ``edge_attr_init`` [E, edge_dim], the same with
    ``_goal``, ``batch`` [N]) gives logits [B, outputs].
    """

    def __init__(
        self,
        node_dim: int,
        edge_dim: int,
        outputs: int,
        config: EstimatorConfig | None = None,
        mentions: Sequence[tuple[int, int]] | None = None,
    ) -> None:
        super().__init__()
        cfg = config or EstimatorConfig()
        if outputs < 1:
            raise ModelError(f"an estimator needs at least one output, got {outputs}")
        if mentions is not None and len(mentions) != outputs:
            raise ModelError(f"{len(mentions)} mention columns for {outputs} outputs")
        self.mentions = None if mentions is None else Mentions(mentions)
        self.mention_weights = None if mentions is None else nn.Linear(3, 1, bias=False)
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
        if self.mentions is not None and self.mention_weights is not None:
            logits = logits + self.mention_weights(self.mentions(batch)).squeeze(2)
        return logits


class DomainEstimator(nn.Module):
    """The predicate estimator and the action estimator of one vocabulary, side by side.

    Args:
        node_dim, edge_dim: feature widths of the scene graphs.
        predicates, actions: P and A, the numbers of predicates and actions scored.
        config: the shape of both estimators.
        mentions: each predicate's feature columns (:func:`mention_columns`); needed when
            ``config.mentions``.

    Shapes: a batch of B problem graphs gives (logits_p [B, P], logits_a [B, A]).
    """

    def __init__(
        self,
        node_dim: int,
        edge_dim: int,
        predicates: int,
        actions: int,
        config: EstimatorConfig | None = None,
        mentions: Sequence[tuple[int, int]] | None = None,
    ) -> None:
        super().__init__()
        self.config = config or EstimatorConfig()
        if self.config.mentions and mentions is None:
            raise ModelError("an estimator with mentions needs the predicates' feature columns")
        self.predicates = RelevanceEstimator(
            node_dim,
            edge_dim,
            predicates,
            self.config,
            mentions if self.config.mentions else None,
        )
        self.actions = RelevanceEstimator(node_dim, edge_dim, actions, self.config)

    def forward(self, batch: Any) -> tuple[Tensor, Tensor]:
        """(logits_p [B, P], logits_a [B, A])."""
        return self.predicates(batch), self.actions(batch)
