from __future__ import annotations

import pytest
import torch

from dominfer.datasets.graphs import FeatureLayout, scene_graph
from dominfer.errors import ModelError
from dominfer.logic.tasks import sample_problem
from dominfer.logic.vocabulary import Vocabulary
from dominfer.models.scene_encoder import EncoderConfig, SceneGraphEncoder


def _graph(vocabulary: Vocabulary, reverse: bool = False) -> torch.Tensor:
    problem = sample_problem("stacking", 3, 0)
    objects = [(o.name, o.type) for o in problem.objects]
    if reverse:
        objects.reverse()
    g = scene_graph(objects, problem.initial_state(vocabulary), vocabulary)
    layout = FeatureLayout.of(vocabulary)
    torch.manual_seed(0)
    encoder = SceneGraphEncoder(layout.node_dim, layout.edge_dim, EncoderConfig(dropout=0.0))
    encoder.eval()
    batch = torch.zeros(g.num_nodes, dtype=torch.long)
    out: torch.Tensor = encoder(g.x, g.edge_index, g.edge_attr, batch, 1)
    return out


def test_one_vector_per_graph_whatever_the_order_of_the_objects(vocabulary: Vocabulary) -> None:
    out = _graph(vocabulary)
    assert out.shape == (1, 2 * EncoderConfig().hidden)
    torch.testing.assert_close(out, _graph(vocabulary, reverse=True))


def test_the_edges_change_the_embedding(vocabulary: Vocabulary) -> None:
    problem = sample_problem("unstacking", 3, 0)
    objects = [(o.name, o.type) for o in problem.objects]
    state = problem.initial_state(vocabulary)
    layout = FeatureLayout.of(vocabulary)
    torch.manual_seed(0)
    encoder = SceneGraphEncoder(layout.node_dim, layout.edge_dim, EncoderConfig(dropout=0.0))
    full = scene_graph(objects, state, vocabulary)
    no_on = scene_graph(objects, {a for a in state if a.predicate != "on"}, vocabulary)
    batch = torch.zeros(full.num_nodes, dtype=torch.long)
    a = encoder(full.x, full.edge_index, full.edge_attr, batch, 1)
    b = encoder(no_on.x, no_on.edge_index, no_on.edge_attr, batch, 1)
    assert not torch.allclose(a, b)


def test_bad_shapes_are_refused() -> None:
    with pytest.raises(ModelError, match="multiple of heads"):
        EncoderConfig(hidden=10, heads=4)
    with pytest.raises(ModelError, match="node_dim"):
        SceneGraphEncoder(0, 3)
