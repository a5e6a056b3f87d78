"""The scene-graph encoder: graph attention over a logical state, pooled to one vector per graph.

Shared by every model that reads scene graphs (the relevance estimators here, the behaviour
cloning policies that come later): it takes the graphs of
:mod:`dominfer.datasets.graphs` as they are — one node per object, Boolean node features (type,
unary and nullary predicates), one-hot edge features (binary and wider predicates) — and knows
nothing of predicates, actions or labels.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

import torch
from torch import Tensor, nn
from torch_geometric.nn import GATConv, global_max_pool, global_mean_pool

from dominfer.errors import ModelError


@dataclass(frozen=True)
class EncoderConfig:
    """The shape of a :class:`SceneGraphEncoder`."""

    hidden: int = 64  # width of the node embeddings
    layers: int = 3  # GATConv layers
    heads: int = 4  # attention heads per layer, concatenated (hidden must divide by heads)
    dropout: float = 0.1  # dropout on the attention coefficients and between layers

    def __post_init__(self) -> None:
        if self.hidden < 1 or self.layers < 1 or self.heads < 1:
            raise ModelError(
                f"hidden, layers and heads must be >= 1, got {self.hidden}, {self.layers}, "
                f"{self.heads}"
            )
        if self.hidden % self.heads:
            raise ModelError(
                f"hidden ({self.hidden}) must be a multiple of heads ({self.heads})",
                hint="each head gives hidden / heads channels, concatenated",
            )
        if not 0.0 <= self.dropout < 1.0:
            raise ModelError(f"dropout must lie in [0, 1), got {self.dropout}")

    def to_dict(self) -> dict[str, Any]:
        """The config as a JSON value."""
        return asdict(self)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> EncoderConfig:
        """The config from :meth:`to_dict`'s value."""
        return cls(
            hidden=int(data["hidden"]),
            layers=int(data["layers"]),
            heads=int(data["heads"]),
            dropout=float(data["dropout"]),
        )


class SceneGraphEncoder(nn.Module):
    r"""Graph attention layers over a scene graph, mean- and max-pooled per graph.

    The operator of Veličković et al., "Graph Attention Networks" (ICLR 2018), as the estimators
    of Huang et al., "Automated Planning Domain Inference for Task and Motion Planning", use it:
    a linear embedding of the node features, then ``layers`` :class:`~torch_geometric.nn.GATConv`
    layers whose attention also reads the edge features (the relation an edge stands for), each
    with a residual connection and ELU, then mean ‖ max pooling. Mean pooling keeps the vector
    independent of the number of objects (trained on 2–4, used on up to 9); max pooling keeps
    what a single object says (the one peg, the one pen).

    Args:
        node_dim: width of the node features ``x`` (``FeatureLayout.node_dim``).
        edge_dim: width of the edge features ``edge_attr`` (``FeatureLayout.edge_dim``; 0 for
            none).
        config: hidden width, layers, heads, dropout.

    Shapes:
        - ``x`` [N, node_dim], ``edge_index`` [2, E], ``edge_attr`` [E, edge_dim],
          ``batch`` [N] (graph of each node), ``num_graphs`` B;
        - :meth:`nodes` gives [N, hidden]; :meth:`forward` gives [B, 2 · hidden].
    """

    def __init__(self, node_dim: int, edge_dim: int, config: EncoderConfig | None = None) -> None:
        super().__init__()
        cfg = config or EncoderConfig()
        if node_dim < 1 or edge_dim < 0:
            raise ModelError(f"node_dim must be >= 1 and edge_dim >= 0, got {node_dim}, {edge_dim}")
        self.config = cfg
        self.node_dim = node_dim
        self.edge_dim = edge_dim
        self.embed = nn.Linear(node_dim, cfg.hidden)
        self.convs = nn.ModuleList(
            GATConv(
                cfg.hidden,
                cfg.hidden // cfg.heads,
                heads=cfg.heads,
                dropout=cfg.dropout,
                edge_dim=edge_dim or None,
            )
            for _ in range(cfg.layers)
        )
        self.dropout = nn.Dropout(cfg.dropout)

    @property
    def out_dim(self) -> int:
        """Width of the pooled vector: 2 · hidden."""
        return 2 * self.config.hidden

    def nodes(self, x: Tensor, edge_index: Tensor, edge_attr: Tensor | None) -> Tensor:
        """Node embeddings [N, hidden]."""
        h = torch.relu(self.embed(x))
        attr = edge_attr if self.edge_dim else None
        for conv in self.convs:
            h = h + nn.functional.elu(conv(self.dropout(h), edge_index, attr))
        return h

    def forward(
        self,
        x: Tensor,
        edge_index: Tensor,
        edge_attr: Tensor | None,
        batch: Tensor,
        num_graphs: int,
    ) -> Tensor:
        """One vector [B, 2 · hidden] per graph: mean ‖ max of its node embeddings."""
        h = self.nodes(x, edge_index, edge_attr)
        return torch.cat(
            [global_mean_pool(h, batch, num_graphs), global_max_pool(h, batch, num_graphs)], dim=1
        )
