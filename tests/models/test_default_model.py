"""The model that ships with dominfer: trained on the nine basic tasks, loadable, small, and able
to score predicates and actions it never saw."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from dominfer.datasets.element_graphs import DemoTrace, element_graphs
from dominfer.errors import ModelError
from dominfer.ingest.atoms.trajectory import TrajectoryStep
from dominfer.logic.action import Action, GroundAction
from dominfer.logic.atoms import Atom, Predicate
from dominfer.logic.classifiers import PredicateSpec
from dominfer.logic.tasks import TASKS, sample_problem
from dominfer.logic.terms import Parameter, Type, TypeHierarchy
from dominfer.logic.vocabulary import Vocabulary
from dominfer.models.checkpoint import CONFIG, WEIGHTS
from dominfer.models.trained import ELEMENTS, default_model_path, load_estimator
from tests.models.conftest import symbolic_demo

BASIC = sorted(t.name for t in TASKS.values() if not t.composed)


def test_the_shipped_model_is_small_and_says_how_it_was_made(vocabulary: Vocabulary) -> None:
    folder = default_model_path()
    assert (folder / WEIGHTS).stat().st_size < 400_000
    card = load_estimator(None, vocabulary).card
    assert card.spec.KIND == ELEMENTS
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
    demo = symbolic_demo(name, 3, 100)
    graph = element_graphs(objects, problem.initial_state(vocabulary), problem.goal, vocabulary)
    with_demo = element_graphs(
        objects, problem.initial_state(vocabulary), problem.goal, vocabulary, (demo,)
    )
    u_p, u_a = estimator.probabilities([graph, with_demo])
    top_p = {n for n, u in zip(vocabulary.predicate_names, u_p[1], strict=True) if u > 0.5}
    top_a = {n for n, u in zip(vocabulary.action_names, u_a[1], strict=True) if u > 0.5}
    goal = {a.predicate for a in problem.goal}
    assert goal <= top_p and "holding" in top_p
    assert top_a == ACTIONS[name]
    assert not torch.equal(u_a[0], u_a[1])  # the demonstration counts


def _never(scene: object, args: np.ndarray) -> np.ndarray:
    """Never holds (a plugin's predicate, for the test)."""
    return np.zeros((1, len(args)), dtype=np.bool_)


def test_it_scores_a_plugin_s_type_predicate_and_action_it_never_saw(
    vocabulary: Vocabulary,
) -> None:
    """A vocabulary with a new movable type (``mug``), a new fixture type (``tap``), a new
    predicate (``filled(mug)``) and a new action (``fill(mug, tap)``), as a plugin adds them,
    scored by the shipped model without retraining."""
    types = TypeHierarchy((*vocabulary.types.types, Type("mug", "movable"), Type("tap", "fixture")))
    filled = PredicateSpec(Predicate("filled", (Parameter("m", "mug"),)), _never)
    fill = Action("fill", (Parameter("m", "mug"), Parameter("t", "tap")))
    plugin = Vocabulary(types, (*vocabulary.specs, filled), (*vocabulary.actions, fill))
    estimator = load_estimator(None, plugin)  # no fingerprint decides: it can describe them

    # a washing problem, which states nothing of the plugin's elements
    problem = sample_problem("washing", 3, 100)
    objects = [(o.name, o.type) for o in problem.objects]
    initial = problem.initial_state(vocabulary)
    demos = (symbolic_demo("washing", 3, 100),)
    known = estimator.probabilities(
        [element_graphs(objects, initial, problem.goal, vocabulary, demos)]
    )
    both = estimator.probabilities([element_graphs(objects, initial, problem.goal, plugin, demos)])
    keep_p = [plugin.predicate_names.index(n) for n in vocabulary.predicate_names]
    keep_a = [plugin.action_names.index(n) for n in vocabulary.action_names]
    torch.testing.assert_close(both[0][:, keep_p], known[0])  # the known scores are unchanged
    torch.testing.assert_close(both[1][:, keep_a], known[1])

    # the plugin's task: fill the mugs at the tap; its demonstration picks a mug and fills it
    scene = [("table", "table"), ("tap", "tap"), ("mug0", "mug"), ("mug1", "mug")]
    start = frozenset(
        {Atom("on_table", ("mug0",)), Atom("on_table", ("mug1",)), Atom("hand_empty")}
    )
    goal = frozenset({Atom("filled", ("mug0",)), Atom("filled", ("mug1",))})
    held = frozenset({Atom("holding", ("mug0",)), Atom("on_table", ("mug1",))})
    done = held | {Atom("filled", ("mug0",))}
    steps = (
        TrajectoryStep(GroundAction("pick", ("mug0",)), 0, 1, start, held),
        TrajectoryStep(GroundAction("fill", ("mug0", "tap")), 1, 2, held, done),
    )
    graph = element_graphs(scene, start, goal, plugin, (DemoTrace(tuple(scene), steps),))
    u_p, u_a = estimator.probabilities([graph])
    p = dict(zip(plugin.predicate_names, u_p[0].tolist(), strict=True))
    a = dict(zip(plugin.action_names, u_a[0].tolist(), strict=True))
    assert p["filled"] > 0.5 and a["fill"] > 0.5  # the goal's predicate, the action achieving it
    assert a["fill"] > a["push"] and p["filled"] > p["near"]
    assert len({round(u, 4) for u in [*p.values(), *a.values()]}) > 2  # not all equal


def test_a_vocabulary_beyond_the_generic_types_is_refused(vocabulary: Vocabulary) -> None:
    types = TypeHierarchy((*vocabulary.types.types, Type("robot", "object")))
    with pytest.raises(ModelError, match="descend from fixture, movable, support"):
        load_estimator(None, Vocabulary(types, vocabulary.specs, vocabulary.actions))
