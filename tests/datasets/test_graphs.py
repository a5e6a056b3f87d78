"""Scene graphs: the feature layout, one graph, problem pairs and their batches."""

from __future__ import annotations

import pytest
import torch
from torch_geometric.loader import DataLoader

from dominfer.datasets.graphs import (
    FeatureLayout,
    label_vectors,
    problem_graphs,
    scene_graph,
)
from dominfer.errors import DatasetError
from dominfer.logic.atoms import Atom
from dominfer.logic.vocabulary import Vocabulary

VOCAB = Vocabulary.default()
LAYOUT = FeatureLayout.of(VOCAB)
OBJECTS = [("table", "table"), ("a", "block"), ("b", "block")]


def atoms(*texts: str) -> frozenset[Atom]:
    return frozenset(Atom.parse(t) for t in texts)


def test_layout_sizes_cover_the_vocabulary() -> None:
    arity = {p.name: p.arity for p in VOCAB.predicates}
    assert LAYOUT.node_dim == len(VOCAB.types.names) + len(LAYOUT.unary) + len(LAYOUT.nullary)
    assert set(LAYOUT.unary) == {n for n, k in arity.items() if k == 1}
    assert set(LAYOUT.relations) == {n for n, k in arity.items() if k >= 2}
    assert LAYOUT.edge_dim == len(LAYOUT.relations)
    assert LAYOUT.predicates == VOCAB.predicate_names and LAYOUT.actions == VOCAB.action_names
    assert len(LAYOUT.node_columns()) == LAYOUT.node_dim
    assert "hand_empty" in LAYOUT.nullary


def test_scene_graph_features_follow_the_layout() -> None:
    state = atoms("on(a,b)", "clear(a)", "on_table(b)", "hand_empty()")
    g = scene_graph(OBJECTS, state, VOCAB)
    columns = LAYOUT.node_columns()
    assert g.x.shape == (3, LAYOUT.node_dim) and g.num_nodes == 3
    a = g.x[1]
    assert a[columns.index("type:block")] == 1 and a.sum() == 3  # block, clear, hand_empty
    assert g.x[0, columns.index("type:table")] == 1
    assert g.x[2, columns.index("on_table")] == 1 and g.x[2, columns.index("clear")] == 0
    assert torch.all(g.x[:, columns.index("hand_empty")] == 1) and g.u.tolist() == [[1.0]]
    assert g.edge_index.tolist() == [[1], [2]]  # a → b
    assert g.edge_attr.shape == (1, LAYOUT.edge_dim)
    assert g.edge_attr[0, LAYOUT.relations.index("on")] == 1 and g.edge_attr.sum() == 1


def test_an_empty_state_has_no_edges_and_only_types() -> None:
    g = scene_graph(OBJECTS, frozenset(), VOCAB)
    assert g.edge_index.shape == (2, 0) and g.edge_attr.shape == (0, LAYOUT.edge_dim)
    assert g.x.sum() == 3  # the three type one-hots


def test_atoms_outside_the_scene_or_vocabulary_are_refused() -> None:
    with pytest.raises(DatasetError, match="not in the scene"):
        scene_graph(OBJECTS, atoms("on(a,zz)"), VOCAB)
    with pytest.raises(DatasetError, match="outside the vocabulary"):
        scene_graph(OBJECTS, atoms("glued(a,b)"), VOCAB)
    with pytest.raises(DatasetError, match="not in the vocabulary"):
        scene_graph([("a", "spaceship")], frozenset(), VOCAB)


def test_label_vectors_mark_the_named_elements_in_vocabulary_order() -> None:
    y_p, y_a = label_vectors({"on", "clear"}, {"stack"}, VOCAB)
    assert y_p.shape == (1, len(VOCAB.predicate_names))
    assert [VOCAB.predicate_names[i] for i in y_p[0].nonzero().flatten()] == ["clear", "on"]
    assert [VOCAB.action_names[i] for i in y_a[0].nonzero().flatten()] == ["stack"]
    with pytest.raises(DatasetError, match="not in the vocabulary"):
        label_vectors({"nope"}, set(), VOCAB)


def test_problem_pairs_batch_with_offsets_and_stacked_labels() -> None:
    y_p, y_a = label_vectors({"on"}, {"stack", "pick"}, VOCAB)
    first = problem_graphs(
        OBJECTS, atoms("on(a,b)"), atoms("on(b,a)"), VOCAB, y_p, y_a, task="stacking"
    )
    second = problem_graphs(
        OBJECTS[:2], atoms("clear(a)"), atoms("holding(a)"), VOCAB, y_p, y_a, task="t2"
    )
    assert first.labelled and first.goal_graph().edge_index.tolist() == [[2], [1]]
    batch = next(iter(DataLoader([first, second, first], batch_size=3)))
    assert batch.y_p.shape == (3, LAYOUT.num_predicates)
    assert batch.y_a.shape == (3, LAYOUT.num_actions)
    assert batch.x_init.shape[0] == batch.x_goal.shape[0] == 3 + 2 + 3
    assert batch.batch.tolist() == [0, 0, 0, 1, 1, 2, 2, 2]
    # the third graph's edge a → b is offset by the five nodes before it
    assert batch.edge_index_init.tolist() == [[1, 6], [2, 7]]
    assert batch.task == ["stacking", "t2", "stacking"]


def test_unlabelled_pairs_have_zero_labels_and_refuse_half_labels() -> None:
    pair = problem_graphs(OBJECTS, frozenset(), atoms("on(a,b)"), VOCAB)
    assert not pair.labelled and pair.y_p.sum() == 0
    y_p, _ = label_vectors({"on"}, set(), VOCAB)
    with pytest.raises(DatasetError, match="both"):
        problem_graphs(OBJECTS, frozenset(), frozenset(), VOCAB, y_p=y_p)
