"""The element estimators: shared weights over element features score any vocabulary."""

from __future__ import annotations

import torch
from torch_geometric.loader import DataLoader

from dominfer.datasets.element_graphs import element_graphs
from dominfer.logic.tasks import sample_problem
from dominfer.logic.vocabulary import Vocabulary
from dominfer.models.element_estimator import ElementEstimator
from dominfer.models.estimator import EstimatorConfig
from dominfer.models.scene_encoder import EncoderConfig
from tests.datasets.test_element_graphs import extended
from tests.models.conftest import symbolic_demo

SMALL = EstimatorConfig(EncoderConfig(hidden=16, layers=2, heads=2), mlp_hidden=16)


def _graphs(vocabulary: Vocabulary, name: str, n: int = 3) -> list[object]:
    out = []
    for seed in range(2):
        problem = sample_problem(name, n, seed)
        objects = [(o.name, o.type) for o in problem.objects]
        demos = (symbolic_demo(name, n, seed),)
        initial = problem.initial_state(vocabulary)
        out.append(element_graphs(objects, initial, problem.goal, vocabulary, demos))
    return out


def test_both_estimators_score_every_element_of_every_problem(vocabulary: Vocabulary) -> None:
    torch.manual_seed(0)
    model = ElementEstimator(SMALL).eval()
    batch = next(
        iter(DataLoader(_graphs(vocabulary, "stacking") + _graphs(vocabulary, "hanoi"), 4))
    )
    lp, la = model(batch)
    assert lp.shape == (4, len(vocabulary.predicate_names))
    assert la.shape == (4, len(vocabulary.action_names))
    assert torch.isfinite(lp).all() and torch.isfinite(la).all()
    alone = ElementEstimator(EstimatorConfig(SMALL.encoder, 16, context=False))
    assert alone.encoder is None and alone(batch)[0].shape == lp.shape
    assert sum(p.numel() for p in alone.parameters()) < sum(p.numel() for p in model.parameters())


def test_the_weights_are_shared_so_a_new_element_changes_no_other_score(
    vocabulary: Vocabulary,
) -> None:
    torch.manual_seed(0)
    model = ElementEstimator(SMALL).eval()
    bigger = extended()  # and the problem states nothing of the plugin's elements
    lp, la = model(next(iter(DataLoader(_graphs(vocabulary, "washing"), 2))))
    lp2, la2 = model(next(iter(DataLoader(_graphs(bigger, "washing"), 2))))
    keep_p = [bigger.predicate_names.index(n) for n in vocabulary.predicate_names]
    keep_a = [bigger.action_names.index(n) for n in vocabulary.action_names]
    torch.testing.assert_close(lp2[:, keep_p], lp)
    torch.testing.assert_close(la2[:, keep_a], la)
    assert lp2.shape[1] == lp.shape[1] + 1 and la2.shape[1] == la.shape[1] + 1
    # elements alike in every feature score alike: push, rotate and inspect (never demonstrated)
    push, rotate = vocabulary.action_names.index("push"), vocabulary.action_names.index("rotate")
    torch.testing.assert_close(la[:, push], la[:, rotate])
    # and a problem that says something of an element changes its score
    pick = vocabulary.action_names.index("pick")
    assert not torch.allclose(la[:, pick], la[:, push])
