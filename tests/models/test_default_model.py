"""The model that ships with dominfer: trained on the nine basic tasks, loadable, small."""

from __future__ import annotations

import pytest

from dominfer.datasets.graphs import problem_graphs
from dominfer.logic.tasks import TASKS, sample_problem
from dominfer.logic.vocabulary import Vocabulary
from dominfer.models.checkpoint import CONFIG, WEIGHTS
from dominfer.models.trained import default_model_path, load_estimator

BASIC = sorted(t.name for t in TASKS.values() if not t.composed)


def test_the_shipped_model_is_small_and_says_how_it_was_made(vocabulary: Vocabulary) -> None:
    folder = default_model_path()
    assert (folder / WEIGHTS).stat().st_size < 400_000
    card = load_estimator(None, vocabulary).card
    assert card.dataset is not None and str(card.dataset) == "basic-train@1.0.0"
    assert card.training["train_tasks"] == BASIC
    assert card.training["holdout_tasks"] == []
    assert (folder / CONFIG).is_file()


# The actions every problem of these tasks needed in basic-train@1.0.0 (dominfer dataset show).
ACTIONS = {
    "stacking": {"pick", "stack"},
    "sorting": {"pick", "place"},
    "cooking": {"cook", "pick", "put_in_sink", "put_on_stove", "wash"},
    "painting": {"draw", "pick"},
}


@pytest.mark.parametrize("name", sorted(ACTIONS))
def test_it_scores_a_trained_task_s_bigger_problems(name: str, vocabulary: Vocabulary) -> None:
    estimator = load_estimator(None, vocabulary)
    problem = sample_problem(name, 5, 100)  # trained on 2 to 4 objects
    objects = [(o.name, o.type) for o in problem.objects]
    pair = problem_graphs(objects, problem.initial_state(vocabulary), problem.goal, vocabulary)
    u_p, u_a = estimator.probabilities([pair])
    top_p = {n for n, u in zip(estimator.predicates, u_p[0], strict=True) if u > 0.5}
    top_a = {n for n, u in zip(estimator.actions, u_a[0], strict=True) if u > 0.5}
    goal = {a.predicate for a in problem.goal}
    assert goal <= top_p and "holding" in top_p
    assert top_a == ACTIONS[name]
