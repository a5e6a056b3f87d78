from __future__ import annotations

import pytest
import torch

from dominfer.datasets.element_graphs import (
    ACTION_DEMO,
    ACTION_PROBLEM,
    PREDICATE_DEMO,
    PREDICATE_PROBLEM,
    SIGNATURE_FEATURES,
    ElementGraphs,
)
from dominfer.errors import ModelError
from dominfer.logic.action_names import skill_name
from dominfer.logic.tasks import TASKS
from dominfer.logic.vocabulary import Vocabulary
from dominfer.models.estimator import EstimatorConfig
from dominfer.models.scene_encoder import EncoderConfig
from dominfer.models.training import TrainConfig, TrainResult, split_validation, train_estimator
from tests.models.conftest import labelled_problems

TASKS_SEEN = ("stacking", "washing", "table_cleaning", "painting")
SMALL = EstimatorConfig(EncoderConfig(hidden=32, layers=2, heads=2), mlp_hidden=32)
QUICK = TrainConfig(epochs=40, patience=40, lr=1e-2, model=SMALL)


@pytest.fixture(scope="module")
def graphs(vocabulary: Vocabulary) -> list[ElementGraphs]:
    return labelled_problems(TASKS_SEEN, 6, vocabulary)


@pytest.fixture(scope="module")
def trained(graphs: list[ElementGraphs], vocabulary: Vocabulary) -> TrainResult:
    torch.set_num_threads(1)
    return train_estimator(graphs, vocabulary, QUICK)


def _distractors(vocabulary: Vocabulary) -> tuple[set[str], set[str]]:
    """The predicates and actions no task's reference domain uses."""
    preds, acts = set(vocabulary.predicate_names), set(vocabulary.action_names)
    for t in TASKS.values():
        domain = t.reference_domain()
        preds -= set(domain.predicate_names)
        acts -= {skill_name(a) for a in domain.action_names}
    return preds, acts


def test_training_lowers_the_loss(trained: TrainResult) -> None:
    first, best = trained.history[0], trained.history[trained.best_epoch - 1]
    assert best.val_loss < first.val_loss / 4
    assert trained.history[-1].train_loss < first.train_loss / 4
    assert trained.estimator.card.training["train_tasks"] == sorted(TASKS_SEEN)


def _column(names: tuple[str, ...], part: str) -> int:
    return len(SIGNATURE_FEATURES) + names.index(part)


def _demo(part: str) -> int:
    return len(SIGNATURE_FEATURES) + len(PREDICATE_PROBLEM) + PREDICATE_DEMO.index(part)


def test_a_task_s_elements_rank_above_the_distractors(
    trained: TrainResult, graphs: list[ElementGraphs], vocabulary: Vocabulary
) -> None:
    distractor_p, distractor_a = _distractors(vocabulary)
    assert distractor_p and distractor_a
    demonstrated = ACTION_DEMO.index("demonstrated")
    estimator = trained.estimator
    u_p, u_a = estimator.probabilities(graphs)
    for g, row_p, row_a in zip(graphs, u_p, u_a, strict=True):
        scores = {**dict(zip(estimator.predicates, row_p.tolist(), strict=True))}
        scores.update({f"!{a}": u for a, u in zip(estimator.actions, row_a.tolist(), strict=True)})
        # the needed elements the problem and its demo show (the labels are the reference
        # domain's, whose actions a small problem's plan may not use: unseen, they read as
        # the distractors do)
        shown_p = g.f_p[:, _column(PREDICATE_PROBLEM, "goal")] + g.f_p[:, _demo("changes")]
        shown_a = g.f_a[:, len(SIGNATURE_FEATURES) + len(ACTION_PROBLEM) + demonstrated]
        needed = [
            n for n, y, s in zip(estimator.predicates, g.y_p[0], shown_p, strict=True) if y and s
        ]
        needed += [
            f"!{n}" for n, y, s in zip(estimator.actions, g.y_a[0], shown_a, strict=True) if y and s
        ]
        others = [*distractor_p, *(f"!{a}" for a in distractor_a)]
        assert min(scores[n] for n in needed) > max(scores[n] for n in others), g.problem
    assert estimator.card.metrics["val_average_precision"] > 0.95


def test_the_same_seed_gives_the_same_weights_and_another_seed_others(
    graphs: list[ElementGraphs], vocabulary: Vocabulary, trained: TrainResult
) -> None:
    short = TrainConfig(epochs=3, patience=3, model=SMALL)
    a = train_estimator(graphs, vocabulary, short).estimator.model.state_dict()
    b = train_estimator(graphs, vocabulary, short).estimator.model.state_dict()
    c = train_estimator(graphs, vocabulary, TrainConfig(epochs=3, patience=3, model=SMALL, seed=1))
    assert all(torch.equal(a[k], b[k]) for k in a)
    assert not all(torch.equal(a[k], v) for k, v in c.estimator.model.state_dict().items())


def test_early_stopping_keeps_the_best_epoch(
    graphs: list[ElementGraphs], vocabulary: Vocabulary
) -> None:
    # a learning rate far too high: the validation loss soon stops improving
    run = train_estimator(
        graphs, vocabulary, TrainConfig(epochs=200, patience=3, lr=0.5, min_delta=0.0, model=SMALL)
    )
    assert run.stopped_early
    assert len(run.history) == run.best_epoch + 3
    best = min(e.val_loss for e in run.history)
    assert run.estimator.card.metrics["val_loss"] == pytest.approx(best, rel=1e-4)


def test_the_validation_split_follows_the_problem_ids(graphs: list[ElementGraphs]) -> None:
    train, val = split_validation(graphs, 0.25, seed=0)
    _, again_val = split_validation(list(reversed(graphs)), 0.25, seed=0)
    assert {g.problem for g in val} == {g.problem for g in again_val}
    assert {g.problem for g in train}.isdisjoint({g.problem for g in val})
    _, other = split_validation(graphs, 0.25, seed=1)
    assert {g.problem for g in val} != {g.problem for g in other}


def test_too_few_problems_are_refused(graphs: list[ElementGraphs], vocabulary: Vocabulary) -> None:
    with pytest.raises(ModelError, match="to validate on"):
        train_estimator(graphs[:1], vocabulary, QUICK)


def test_the_paper_s_estimator_trains_on_its_graph_pairs(vocabulary: Vocabulary) -> None:
    pairs = labelled_problems(("stacking", "washing"), 4, vocabulary, form="layout")
    paper = EstimatorConfig(SMALL.encoder, SMALL.mlp_hidden, kind="paper")
    run = train_estimator(pairs, vocabulary, TrainConfig(epochs=3, patience=3, model=paper))
    assert run.estimator.card.spec.KIND == "gat-relevance" and run.estimator.form == "layout"
    u_p, u_a = run.estimator.probabilities(pairs)
    assert u_p.shape == (8, len(vocabulary.predicate_names))
    assert u_a.shape == (8, len(vocabulary.action_names))
    with pytest.raises(ModelError, match="not the elements graphs"):
        train_estimator(pairs, vocabulary, QUICK)
