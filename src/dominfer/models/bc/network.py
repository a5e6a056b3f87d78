"""The GAT policy network: an action head over A and one pointer head per argument position.

Paper: Huang et al., "Automated Planning Domain Inference for Task and Motion Planning" (the
behaviour-cloning baselines). The graph attention layers are the estimators' scene-graph encoder
(:class:`dominfer.models.scene_encoder.SceneGraphEncoder`: GAT layers of Veličković et al. that
also read the edge features, residual, ELU), here over the policy graph of
:mod:`dominfer.models.bc.features`; the graph embedding is the mean and the maximum of the node
embeddings, mapped to ``hidden``. The action head scores every action from the graph embedding.
Pointer head k scores every node as argument k of an action from the node's embedding, the
graph's, the action's (learned, one per action) and the sum of the embeddings of the arguments
already chosen, so ``stack(o, u)`` picks ``u`` knowing ``o``.

Shapes (B graphs, ΣN nodes, N the most nodes of a graph, M actions scored per graph):
``encode(x [ΣN, node_dim], edge_index [2, E], edge_attr [E, edge_dim], batch [ΣN])`` →
``h`` [ΣN, hidden], ``g`` [B, hidden]; ``action_logits(g)`` → [B, A];
``pointer_logits(k, h_dense [B, N, hidden], g, actions [B, M], context [B, M, hidden])`` →
[B, M, N].
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import Any

import torch
from torch import nn
from torch_geometric.nn import global_max_pool, global_mean_pool

from dominfer.errors import ModelError
from dominfer.models.scene_encoder import EncoderConfig, SceneGraphEncoder


@dataclass(frozen=True)
class NetConfig:
    """The sizes of a policy network (saved in the checkpoint's config.json)."""

    node_dim: int  # width of the input node features
    edge_dim: int  # width of the input edge features
    num_actions: int  # A
    max_arity: int  # K, the number of pointer heads
    encoder: EncoderConfig = field(default_factory=EncoderConfig)  # hidden width, layers, heads

    def __post_init__(self) -> None:
        if self.node_dim < 1 or self.edge_dim < 1 or self.num_actions < 1 or self.max_arity < 0:
            raise ModelError(
                "node_dim, edge_dim and num_actions must be >= 1 and max_arity >= 0, got "
                f"{self.node_dim}, {self.edge_dim}, {self.num_actions}, {self.max_arity}"
            )

    def to_dict(self) -> dict[str, Any]:
        """The config as a JSON value."""
        return {**asdict(self), "encoder": self.encoder.to_dict()}

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> NetConfig:
        """The config from :meth:`to_dict`'s value."""
        return cls(
            int(data["node_dim"]),
            int(data["edge_dim"]),
            int(data["num_actions"]),
            int(data["max_arity"]),
            EncoderConfig.from_dict(data["encoder"]),
        )


class PolicyNet(nn.Module):
    """Scene-graph encoder with an action head and K pointer heads (module docstring).

    Args:
        config: the sizes (:class:`NetConfig`).
    """

    def __init__(self, config: NetConfig) -> None:
        super().__init__()
        self.config = config
        h = config.encoder.hidden
        self.encoder = SceneGraphEncoder(config.node_dim, config.edge_dim, config.encoder)
        self.readout = nn.Sequential(nn.Linear(self.encoder.out_dim, h), nn.ELU())
        self.action_head = nn.Sequential(
            nn.Linear(h, h), nn.ELU(), nn.Linear(h, config.num_actions)
        )
        self.action_embedding = nn.Embedding(config.num_actions, h)
        k = max(config.max_arity, 1)
        # Pointer heads as a sum of one linear map per input part: the same function as one
        # linear layer over their concatenation, without building the [B, M, N, 4h] tensor.
        self.ptr_node = nn.ModuleList(nn.Linear(h, h) for _ in range(k))
        self.ptr_graph = nn.ModuleList(nn.Linear(h, h, bias=False) for _ in range(k))
        self.ptr_action = nn.ModuleList(nn.Linear(h, h, bias=False) for _ in range(k))
        self.ptr_context = nn.ModuleList(nn.Linear(h, h, bias=False) for _ in range(k))
        self.ptr_out = nn.ModuleList(
            nn.Sequential(nn.ELU(), nn.Linear(h, h), nn.ELU(), nn.Linear(h, 1)) for _ in range(k)
        )

    def encode(
        self,
        x: torch.Tensor,
        edge_index: torch.Tensor,
        edge_attr: torch.Tensor,
        batch: torch.Tensor,
    ) -> tuple[torch.Tensor, torch.Tensor]:
        """Node embeddings h [ΣN, hidden] and graph embeddings g [B, hidden]."""
        h: torch.Tensor = self.encoder.nodes(x, edge_index, edge_attr)
        g = self.readout(torch.cat([global_mean_pool(h, batch), global_max_pool(h, batch)], 1))
        return h, g

    def action_logits(self, g: torch.Tensor) -> torch.Tensor:
        """Scores of every action [B, A]."""
        out: torch.Tensor = self.action_head(g)
        return out

    def pointer_logits(
        self,
        k: int,
        h_dense: torch.Tensor,
        g: torch.Tensor,
        actions: torch.Tensor,
        context: torch.Tensor,
    ) -> torch.Tensor:
        """Scores [B, M, N] of every node as argument ``k`` of each of M actions per graph."""
        node = self.ptr_node[k](h_dense)[:, None, :, :]  # [B, 1, N, h]
        rest = (
            self.ptr_graph[k](g)[:, None, :]
            + self.ptr_action[k](self.action_embedding(actions))
            + self.ptr_context[k](context)
        )  # [B, M, h]
        out: torch.Tensor = self.ptr_out[k](node + rest[:, :, None, :]).squeeze(-1)
        return out
