from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import pytest
import torch

from dominfer.errors import InferenceError, ModelError, UnknownNameError
from dominfer.inference.evidence import DEMONSTRATED, GOAL, NONE, PRECONDITION
from dominfer.inference.pipeline import InferConfig
from dominfer.inference.priors import (
    DemoStates,
    GatPrior,
    PriorQuery,
    ProblemStates,
    consumed_preconditions,
    make_prior,
)
from dominfer.inference.scoring import action, predicate, top_domain_set
from dominfer.logic.atoms import Atom
from dominfer.logic.tasks import sample_problem
from dominfer.logic.terms import Type, TypeHierarchy
from dominfer.logic.vocabulary import Vocabulary
from dominfer.models.estimator import EstimatorConfig
from dominfer.models.scene_encoder import EncoderConfig
from dominfer.models.training import TrainConfig, train_estimator
from tests.datasets.test_element_graphs import extended
from tests.models.conftest import labelled_problems, symbolic_demo

VOCAB = Vocabulary.default()
SMALL = EstimatorConfig(EncoderConfig(hidden=32, layers=2, heads=2), mlp_hidden=32)


@pytest.fixture(scope="module")
def model(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A model trained on stacking, washing and sorting problems."""
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    graphs = labelled_problems(("stacking", "washing", "sorting"), 8, VOCAB)
    config = TrainConfig(epochs=40, patience=40, lr=1e-2, model=SMALL)
    folder = train_estimator(graphs, VOCAB, config).estimator.save(
        tmp_path_factory.mktemp("gat") / "model"
    )
    torch.set_num_threads(threads)
    return folder


def _query(name: str, seeds: range = range(100, 102)) -> PriorQuery:
    """Problems of task ``name`` and a demonstration of its first (:func:`symbolic_demo`)."""
    problems = []
    for seed in seeds:
        p = sample_problem(name, 3, seed)
        objects = tuple((o.name, o.type) for o in p.objects)
        problems.append(ProblemStates(objects, p.initial_state(VOCAB), p.goal))
    trace = symbolic_demo(name, 3, seeds[0])
    steps = trace.steps
    demo = DemoStates(trace.objects, steps[0].pre, steps[-1].post, steps)
    return PriorQuery(name, (demo,), tuple(problems))


def test_the_gat_prior_scores_a_trained_task_s_elements_high(model: Path) -> None:
    scores = GatPrior(model).scores(VOCAB, _query("washing"))
    assert len(scores) == len(VOCAB.predicate_names) + len(VOCAB.action_names)
    omega = top_domain_set(scores)
    assert {predicate("cleaned"), predicate("in_sink"), action("wash"), action("pick")} <= set(
        omega.elements
    )
    assert predicate("on") not in omega and action("stack") not in omega
    assert all(0.0 <= u <= 1.0 for u in scores.values())


def test_demonstrations_are_read_with_the_goal_s_predicates(model: Path) -> None:
    p = sample_problem("stacking", 3, 5)
    objects = tuple((o.name, o.type) for o in p.objects)
    initial = p.initial_state(VOCAB)
    # a demo's final state: the goal and atoms that merely hold at the end
    final = frozenset(p.goal | {a for a in initial if a.predicate in ("near", "on_table")})
    demo = DemoStates(objects, initial, final)
    prior = GatPrior(model, use_evidence=False)
    # with a validation goal stated in `on`, the demo counts as the problem (initial, goal)
    problem = ProblemStates(objects, initial, p.goal)
    assert prior.scores(VOCAB, PriorQuery("stacking", (demo,), (problem,))) == prior.scores(
        VOCAB, PriorQuery("stacking", (), (problem, problem))
    )
    # alone, its goal is what it changed
    alone = prior.scores(VOCAB, PriorQuery("stacking", (demo,)))
    assert predicate("on") in top_domain_set(alone)
    with pytest.raises(InferenceError, match="neither"):
        prior.scores(VOCAB, PriorQuery("stacking"))


def test_priors_by_name_and_their_models(model: Path) -> None:
    assert make_prior("gat", model).name == "gat"
    assert make_prior("uniform").name == "uniform"
    with pytest.raises(UnknownNameError, match="known priors: gat, oracle, uniform"):
        make_prior("learned")
    with pytest.raises(InferenceError, match="reads no model"):
        make_prior("uniform", model)
    with pytest.raises(InferenceError, match="reads none"):
        InferConfig(prior="oracle", model=model)
    assert InferConfig(prior="gat", model=str(model)).model == model  # type: ignore[arg-type]


def test_it_scores_a_vocabulary_it_was_not_trained_on(model: Path) -> None:
    other = VOCAB.with_params("near", max_distance=0.5)
    assert GatPrior(model).scores(other, _query("washing")) == GatPrior(model).scores(
        VOCAB, _query("washing")
    )
    bigger = extended()  # a plugin's type mug, predicate filled(mug) and action pour(mug, sink)
    scores = GatPrior(model, use_evidence=False).scores(bigger, _query("washing"))
    assert {predicate("filled"), action("pour")} <= set(scores)
    same = GatPrior(model, use_evidence=False).scores(VOCAB, _query("washing"))
    assert all(scores[e] == pytest.approx(u, abs=1e-6) for e, u in same.items())
    robot = TypeHierarchy((*VOCAB.types.types, Type("robot", "object")))
    with pytest.raises(ModelError, match="type 'robot' descends from none"):
        GatPrior(model).scores(Vocabulary(robot, VOCAB.specs, VOCAB.actions), _query("washing"))


def test_the_evidence_bounds_what_the_network_may_say(model: Path) -> None:
    query = _query("washing")
    plain = GatPrior(model).network_scores(VOCAB, query)
    assert GatPrior(model, use_evidence=False).scores(VOCAB, query) == plain
    evidence = {
        predicate("near"): (GOAL, 0.3),  # as if a goal stated it
        action("stack"): (DEMONSTRATED, 0.0),  # as if the demo stacked
        predicate("on"): (PRECONDITION, 0.1),
        action("wash"): (NONE, 0.0),  # as if the demo never washed
    }
    with_evidence = PriorQuery("washing", query.demos, query.problems, evidence)
    bounded = GatPrior(model).scores(VOCAB, with_evidence)
    assert plain[action("wash")] > 0.5 and bounded[action("wash")] <= GatPrior.USELESS
    assert bounded[predicate("near")] >= GatPrior.CERTAIN  # a goal predicate is needed
    assert plain[action("stack")] < 0.45 and bounded[action("stack")] == 0.45 < 0.5  # lifted
    assert bounded[predicate("on")] == GatPrior.FLOORS[PRECONDITION]
    assert bounded[predicate("cleaned")] == plain[predicate("cleaned")]
    assert GatPrior(model, use_evidence=False).scores(VOCAB, with_evidence) == plain


def test_a_resource_an_action_uses_up_is_needed_and_its_stand_ins_are_not(model: Path) -> None:
    query = _query("washing")  # its demo picks each food from the table: hand_empty is used up
    resources, stand_ins = consumed_preconditions(query.demos)
    assert resources == {"hand_empty"} and "on_table" in stand_ins
    plain = GatPrior(model).network_scores(VOCAB, query)
    bounded = GatPrior(model).scores(VOCAB, query)
    assert bounded[predicate("hand_empty")] >= GatPrior.CERTAIN
    assert bounded[predicate("on_table")] == min(plain[predicate("on_table")], 0.3)
    assert bounded[predicate("cleaned")] == plain[predicate("cleaned")]
    # a nullary predicate some instance keeps is no resource of the action
    steps = list(query.demos[0].steps)
    kept = replace(steps[0], post=steps[0].post | {Atom("hand_empty")})
    demo = replace(query.demos[0], steps=(kept, *steps[1:]))
    assert "hand_empty" not in consumed_preconditions((demo,))[0]


def test_infer_with_the_shipped_model(tmp_path: Path) -> None:
    from dominfer.inference.pipeline import infer
    from dominfer.rollout.demonstrator import record_demo

    demo = record_demo("washing", 3, 0, tmp_path / "washing.mcap")
    result = infer([demo.path], InferConfig(prior="gat", validation=2))
    assert result.success and result.report.prior == "gat"
    assert {"pick", "put_in_sink", "wash"} <= result.domain.action_names
    # the shipped model puts the task's elements into ω_top: the search starts there
    assert {"action:wash", "predicate:cleaned"} <= set(result.report.omega_top)
    uniform = infer([demo.path], InferConfig(prior="uniform", validation=2))
    assert uniform.report.omega_top == () and uniform.success
    # both find a smallest domain that solves Q_v (washing has two: on_table or in_sink)
    assert len(uniform.report.omega) == len(result.report.omega)
    # report.json says which model scored, and only for the prior that reads one
    from dominfer.inference.report import InferenceReport
    from dominfer.models.trained import default_model_path

    card = json.loads((default_model_path() / "config.json").read_text())
    model = result.report.model
    assert model["folder"] == "default" and model["weights_sha256"] == card["weights"]["sha256"]
    assert model["dataset"].startswith("basic-train@") and len(model["dataset_fingerprint"]) > 8
    again = InferenceReport.from_value(result.report.to_value())
    assert again.model == model and uniform.report.model == {}
    assert "model" not in uniform.report.to_value()
