from __future__ import annotations

import pytest
import torch
from torch_geometric.loader import DataLoader

from dominfer.datasets.graphs import FeatureLayout, ProblemGraphs, problem_graphs
from dominfer.errors import ModelError
from dominfer.logic.tasks import sample_problem
from dominfer.logic.vocabulary import Vocabulary
from dominfer.models.estimator import (
    DomainEstimator,
    EstimatorConfig,
    Mentions,
    mention_columns,
)


def _pairs(vocabulary: Vocabulary, name: str = "stacking", n: int = 3) -> list[ProblemGraphs]:
    pairs = []
    for seed in range(2):
        problem = sample_problem(name, n, seed)
        objects = [(o.name, o.type) for o in problem.objects]
        pairs.append(
            problem_graphs(objects, problem.initial_state(vocabulary), problem.goal, vocabulary)
        )
    return pairs


def test_both_estimators_score_every_element_of_every_problem(vocabulary: Vocabulary) -> None:
    layout = FeatureLayout.of(vocabulary)
    columns = mention_columns(layout.node_columns(), layout.relations, layout.predicates)
    model = DomainEstimator(
        layout.node_dim,
        layout.edge_dim,
        layout.num_predicates,
        layout.num_actions,
        mentions=columns,
    )
    batch = next(
        iter(DataLoader(_pairs(vocabulary) + _pairs(vocabulary, "hanoi", 4), batch_size=4))
    )
    lp, la = model(batch)
    assert lp.shape == (4, layout.num_predicates) and la.shape == (4, layout.num_actions)
    with pytest.raises(ModelError, match="feature columns"):
        DomainEstimator(layout.node_dim, layout.edge_dim, 3, 3, EstimatorConfig(mentions=True))
    assert EstimatorConfig.from_dict(EstimatorConfig().to_dict()) == EstimatorConfig()


def test_mentions_say_what_the_goal_and_the_initial_state_state(vocabulary: Vocabulary) -> None:
    layout = FeatureLayout.of(vocabulary)
    problem = sample_problem("stacking", 3, 0)
    objects = [(o.name, o.type) for o in problem.objects]
    pair = problem_graphs(objects, problem.initial_state(vocabulary), problem.goal, vocabulary)
    columns = mention_columns(layout.node_columns(), layout.relations, layout.predicates)
    m = Mentions(columns)(next(iter(DataLoader([pair, pair], batch_size=2))))
    assert m.shape == (2, layout.num_predicates, 3)
    at = {name: i for i, name in enumerate(layout.predicates)}
    assert m[0, at["on"]].tolist() == [1.0, 0.0, 0.0]  # the goal stacks, nothing is stacked yet
    assert m[0, at["on_table"]].tolist() == [0.0, 1.0, 0.0]
    assert m[0, at["hand_empty"]].tolist() == [0.0, 1.0, 0.0]  # nullary: on every node
    assert m[0, at["cleaned"]].tolist() == [0.0, 0.0, 0.0]
    torch.testing.assert_close(m[0], m[1])
