from __future__ import annotations

import pytest
import torch

from dominfer.logic.atoms import Atom
from dominfer.logic.decision import ContinuousObject, Decision
from dominfer.logic.tasks import sample_problem
from dominfer.logic.vocabulary import Vocabulary
from dominfer.models.bc.features import (
    CONTINUOUS_EDGE_DIM,
    GraphLayout,
    Variant,
    continuous_node_dim,
    name_ranks,
    policy_graph,
)


def decision_of(task: str, n: int, seed: int, vocabulary: Vocabulary) -> Decision:
    problem = sample_problem(task, n, seed)
    continuous = {
        o.name: ContinuousObject(o.position, o.quaternion, o.size, dict(o.properties))
        for o in problem.objects
    }
    return Decision(
        tuple((o.name, o.type) for o in problem.objects),
        problem.initial_state(vocabulary),
        continuous,
        problem.goal,
    )


@pytest.mark.parametrize("variant", list(Variant))
def test_graph_widths_follow_the_layout(variant: Variant, vocabulary: Vocabulary) -> None:
    layout = GraphLayout.of(variant, vocabulary)
    decision = decision_of("washing", 3, 0, vocabulary)
    graph = policy_graph(decision, layout, vocabulary)
    n = len(decision.objects)
    assert graph.x.shape == (n, layout.node_dim)
    assert graph.edge_attr.shape == (graph.edge_index.shape[1], layout.edge_dim)
    assert graph.arg_mask.shape == (n, layout.num_actions * layout.max_arity)
    # Every variant ends with the goal's logical features; the current part is the variant's.
    logic = layout.logic
    incidences = 2 * logic.edge_dim
    logical_cols = len(logic.unary) + len(logic.nullary) + incidences
    expected = len(logic.types) + 2 + logic.node_dim + incidences
    expected += logical_cols * variant.logical + continuous_node_dim() * variant.continuous
    assert layout.node_dim == expected


def test_continuous_variant_sees_no_predicates(vocabulary: Vocabulary) -> None:
    """Two decisions that differ only in the logical state give the same continuous graph, and
    two that differ only in a pose give different ones; the logical variant the other way."""
    base = decision_of("stacking", 2, 0, vocabulary)
    other_state = Decision(base.objects, frozenset(), base.continuous, base.goal)
    moved = dict(base.continuous)
    block = moved["block0"]
    moved["block0"] = ContinuousObject(
        (block.position[0] + 0.05, block.position[1], block.position[2]),
        block.quaternion,
        block.size,
    )
    other_pose = Decision(base.objects, base.state, moved, base.goal)
    for variant, same, differs in (
        (Variant.CONTINUOUS, other_state, other_pose),
        (Variant.LOGICAL, other_pose, other_state),
    ):
        layout = GraphLayout.of(variant, vocabulary)
        g0, g_same, g_diff = (policy_graph(d, layout, vocabulary) for d in (base, same, differs))
        assert torch.equal(g0.x, g_same.x) and torch.equal(g0.edge_attr, g_same.edge_attr)
        assert not (
            torch.equal(g0.x, g_diff.x)
            and g0.edge_attr.shape == g_diff.edge_attr.shape
            and torch.equal(g0.edge_attr, g_diff.edge_attr)
        )


def test_logical_relations_run_both_ways(vocabulary: Vocabulary) -> None:
    layout = GraphLayout.of(Variant.LOGICAL, vocabulary)
    objects = (("table", "table"), ("a", "block"), ("b", "block"))
    decision = Decision(objects, frozenset({Atom("on", ("a", "b"))}), {}, frozenset())
    graph = policy_graph(decision, layout, vocabulary)
    on = layout.logic.relations.index("on")
    r = layout.logic.edge_dim
    edges = sorted(
        (int(s), int(t), row.nonzero().flatten().tolist())
        for (s, t), row in zip(graph.edge_index.T, graph.edge_attr, strict=True)
    )
    order = layout.edge_dim - 2  # a and b are next and previous by name, too
    assert edges == [(1, 2, [on]), (1, 2, [order]), (2, 1, [r + on]), (2, 1, [order + 1])]


def test_continuous_edges_join_every_pair_with_the_relative_pose(vocabulary: Vocabulary) -> None:
    layout = GraphLayout.of(Variant.CONTINUOUS, vocabulary)
    decision = decision_of("stacking", 3, 1, vocabulary)
    graph = policy_graph(decision, layout, vocabulary)
    n = len(decision.objects)
    geometric = graph.edge_attr[:, :CONTINUOUS_EDGE_DIM].abs().sum(1) > 0
    assert int(geometric.sum()) == n * (n - 1)
    names = [name for name, _ in decision.objects]
    src, dst = graph.edge_index[:, geometric]
    for s, t, row in zip(src, dst, graph.edge_attr[geometric], strict=True):
        a, b = decision.continuous[names[s]], decision.continuous[names[t]]
        offset = torch.tensor(b.position) - torch.tensor(a.position)
        assert torch.allclose(row[:3], offset.float() / 0.25, atol=1e-5)


def test_argument_masks_respect_parameter_types(vocabulary: Vocabulary) -> None:
    layout = GraphLayout.of(Variant.LOGICAL, vocabulary)
    decision = decision_of("washing", 2, 0, vocabulary)
    graph = policy_graph(decision, layout, vocabulary)
    actions = layout.logic.actions
    k = layout.max_arity
    types = [t for _, t in decision.objects]

    def fits(action: str, position: int) -> list[str]:
        column = graph.arg_mask[:, actions.index(action) * k + position]
        return sorted({types[i] for i in column.nonzero().flatten().tolist()})

    assert fits("wash", 0) == ["food"]
    assert fits("stack", 1) == ["food"]  # a support: movables and pegs, never the table or sink
    allowed = dict(zip(actions, graph.action_mask[0].tolist(), strict=True))
    assert allowed["wash"] and allowed["stack"]
    # No region, no pen, no peg in a washing scene: those actions cannot be grounded.
    assert not allowed["place"] and not allowed["draw"] and not allowed["place_on_peg"]


def test_one_object_of_a_type_cannot_fill_two_parameters(vocabulary: Vocabulary) -> None:
    layout = GraphLayout.of(Variant.LOGICAL, vocabulary)
    objects = (("table", "table"), ("a", "block"))
    graph = policy_graph(Decision(objects, frozenset(), {}, frozenset()), layout, vocabulary)
    allowed = dict(zip(layout.logic.actions, graph.action_mask[0].tolist(), strict=True))
    assert allowed["pick"] and not allowed["stack"]


def test_name_ranks_count_within_a_type() -> None:
    objects = [("table", "table"), ("b1", "block"), ("f0", "food"), ("b0", "block")]
    assert name_ranks(objects) == [0, 1, 0, 0]


def test_name_order_joins_each_object_to_the_next_of_its_type(vocabulary: Vocabulary) -> None:
    """Three foods in a washing scene: food0 → food1 → food2, first and last flagged, the same
    pattern whatever the number of foods."""
    layout = GraphLayout.of(Variant.CONTINUOUS, vocabulary)
    decision = decision_of("washing", 3, 0, vocabulary)
    graph = policy_graph(decision, layout, vocabulary)
    names = [name for name, _ in decision.objects]
    nxt = layout.edge_dim - 2
    pairs = {
        (names[s], names[t])
        for (s, t), row in zip(graph.edge_index.T, graph.edge_attr, strict=True)
        if row[nxt] == 1.0
    }
    assert pairs == {("food0", "food1"), ("food1", "food2")}
    t = len(layout.logic.types)
    flags = {names[i]: graph.x[i, t : t + 2].tolist() for i in range(len(names))}
    assert flags["food0"] == [1.0, 0.0] and flags["food1"] == [0.0, 0.0]
    assert flags["food2"] == [0.0, 1.0] and flags["sink"] == [1.0, 1.0]


def test_goal_incidences_tell_the_top_block_from_the_bottom_one(vocabulary: Vocabulary) -> None:
    """Blocks alike but for the direction of the goal's ``on`` get different node features."""
    layout = GraphLayout.of(Variant.LOGICAL, vocabulary)
    objects = (("table", "table"), ("a", "block"), ("b", "block"))
    state = frozenset({Atom("on_table", ("a",)), Atom("on_table", ("b",))})
    graph = policy_graph(
        Decision(objects, state, {}, frozenset({Atom("on", ("a", "b"))})), layout, vocabulary
    )
    order = len(layout.logic.types)
    a, b = graph.x[1].clone(), graph.x[2].clone()
    a[order : order + 2] = b[order : order + 2] = 0.0  # first and last by name differ too
    r = layout.logic.edge_dim
    on = layout.logic.relations.index("on")
    assert not torch.equal(a, b)
    assert a[-2 * r + on] == 1.0 and a[-r + on] == 0.0
    assert b[-2 * r + on] == 0.0 and b[-r + on] == 1.0
