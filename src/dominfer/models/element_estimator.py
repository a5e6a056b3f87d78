"""The estimators that score any vocabulary: one network with shared weights for every predicate,
one for every action, each reading an element's own features.

Huang et al. ("Automated Planning Domain Inference for Task and Motion Planning") pool a GAT over
the initial-state and the goal scene graph and map the pooled pair, through an MLP, to one logit
per element of the vocabulary: [B, 2·2H] → [B, P] and [B, A]. Its input columns are the types and
predicates by name, its output columns the elements by name, so a trained model scores nothing
else (:mod:`dominfer.models.estimator`, ``EstimatorConfig(kind="paper")``). Here an element is a
row of features, not a column: the predicate estimator maps each predicate's row to one logit,
with the same weights for every predicate, so a plugin's predicate gets a score from what the
problem and the demonstrations say of it, as ``cleaned`` does.

Per problem (an :class:`~dominfer.datasets.element_graphs.ElementGraphs` of N nodes):

1. a :class:`~dominfer.models.scene_encoder.SceneGraphEncoder` over the object–atom graph gives
   node embeddings h [N, H] (types and predicates enter as descriptors, never as names);
2. the context of predicate p: the mean embedding of its goal atoms and of its initial atoms
   ([2H], zeros where it has none), and of the whole graph (mean ‖ max, [2H]); of action a: the
   mean embedding of the objects fitting its first and its second parameter ([2H]) and the graph;
3. ``logit_p = MLP_P([f_p ‖ context_p])``, ``logit_a = MLP_A([f_a ‖ context_a])``: f_p
   [PREDICATE_FEATURES] and f_a [ACTION_FEATURES] are the element's descriptor, what the pair
   says of it and what the demonstrations show (:mod:`dominfer.datasets.element_graphs`).

Shapes: a batch of B graphs with P predicates and A actions (one vocabulary) gives
(logits_p [B, P], logits_a [B, A]). A predicate or action added to the vocabulary adds a row
and changes no other row's logit unless the problem states its atoms (they are nodes of the
graph; the graph's context sees them).

``EstimatorConfig(context=False)`` drops steps 1–2: the MLPs read the element features alone.
"""

from __future__ import annotations

from typing import Any

import torch
from torch import Tensor, nn
from torch_geometric.nn import global_max_pool, global_mean_pool
from torch_geometric.utils import scatter

from dominfer.datasets.element_graphs import (
    ACTION_FEATURES,
    EDGE_FEATURES,
    NODE_FEATURES,
    PREDICATE_FEATURES,
)
from dominfer.models.estimator import EstimatorConfig
from dominfer.models.scene_encoder import SceneGraphEncoder


def _mlp(inputs: int, hidden: int, dropout: float) -> nn.Sequential:
    return nn.Sequential(
        nn.Linear(inputs, hidden),
        nn.ReLU(),
        nn.Dropout(dropout),
        nn.Linear(hidden, hidden),
        nn.ReLU(),
        nn.Linear(hidden, 1),
    )


class ElementEstimator(nn.Module):
    """The predicate and the action estimator over element features (module docstring).

    Args:
        config: the encoder's shape, the MLPs' width, whether the graph context is read.

    Shapes: a batch of B :class:`~dominfer.datasets.element_graphs.ElementGraphs` (``x`` [N,
    NODE_FEATURES], ``edge_index`` [2, E], ``edge_attr`` [E, EDGE_FEATURES], ``atom_of`` [N],
    ``fits`` [N, A, 2], ``f_p`` [B·P, PREDICATE_FEATURES], ``f_a`` [B·A, ACTION_FEATURES],
    ``batch`` [N]) gives (logits_p [B, P], logits_a [B, A]).
    """

    def __init__(self, config: EstimatorConfig | None = None) -> None:
        super().__init__()
        self.config = config or EstimatorConfig()
        cfg = self.config
        hidden = cfg.encoder.hidden
        self.encoder = (
            SceneGraphEncoder(NODE_FEATURES, EDGE_FEATURES, cfg.encoder) if cfg.context else None
        )
        context = 4 * hidden if cfg.context else 0
        self.predicates = _mlp(PREDICATE_FEATURES + context, cfg.mlp_hidden, cfg.encoder.dropout)
        self.actions = _mlp(ACTION_FEATURES + context, cfg.mlp_hidden, cfg.encoder.dropout)

    def forward(self, batch: Any) -> tuple[Tensor, Tensor]:
        """(logits_p [B, P], logits_a [B, A]) of a batch of element graphs."""
        b = int(batch.num_graphs)
        f_p = batch.f_p.reshape(b, -1, PREDICATE_FEATURES)
        f_a = batch.f_a.reshape(b, -1, ACTION_FEATURES)
        if self.encoder is not None:
            context_p, context_a = _context(self.encoder, batch, b, f_p.shape[1], f_a.shape[1])
            f_p = torch.cat([f_p, context_p], dim=2)
            f_a = torch.cat([f_a, context_a], dim=2)
        return self.predicates(f_p).squeeze(2), self.actions(f_a).squeeze(2)


def _context(
    encoder: SceneGraphEncoder, batch: Any, b: int, p: int, a: int
) -> tuple[Tensor, Tensor]:
    """The predicates' [B, P, 4H] and the actions' [B, A, 4H] context (module docstring)."""
    h = encoder.nodes(batch.x, batch.edge_index, batch.edge_attr)
    hidden = h.shape[1]
    graph = torch.cat(
        [global_mean_pool(h, batch.batch, b), global_max_pool(h, batch.batch, b)], dim=1
    )
    atoms = batch.atom_of >= 0
    index = (batch.batch * p + batch.atom_of)[atoms]
    parts = []
    for column in (-1, -2):  # goal atoms, initial atoms
        weight = batch.x[atoms, column].unsqueeze(1)
        total = scatter(h[atoms] * weight, index, dim=0, dim_size=b * p, reduce="sum")
        count = scatter(weight, index, dim=0, dim_size=b * p, reduce="sum")
        parts.append((total / count.clamp(min=1.0)).reshape(b, p, hidden))
    context_p = torch.cat([*parts, graph.unsqueeze(1).expand(b, p, 2 * hidden)], dim=2)
    fits = batch.fits.reshape(-1, a * 2)  # [N, A·2]
    total = scatter(fits.unsqueeze(2) * h.unsqueeze(1), batch.batch, dim=0, dim_size=b)
    count = scatter(fits, batch.batch, dim=0, dim_size=b, reduce="sum").unsqueeze(2)
    slots = (total / count.clamp(min=1.0)).reshape(b, a, 2 * hidden)
    context_a = torch.cat([slots, graph.unsqueeze(1).expand(b, a, 2 * hidden)], dim=2)
    return context_p, context_a
