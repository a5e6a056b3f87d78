from __future__ import annotations

import json
import pickle
from pathlib import Path

import pytest
import torch

from dominfer.datasets.element_graphs import FEATURES_FORMAT, ElementGraphs
from dominfer.datasets.graphs import ProblemGraphs
from dominfer.errors import ModelError, PluginError
from dominfer.logic.terms import Type, TypeHierarchy
from dominfer.logic.vocabulary import Vocabulary
from dominfer.models.checkpoint import (
    CONFIG,
    MODEL_FORMAT,
    WEIGHTS,
    DatasetRef,
    ModelCard,
    read_card,
)
from dominfer.models.estimator import EstimatorConfig
from dominfer.models.scene_encoder import EncoderConfig
from dominfer.models.trained import (
    ElementEstimatorSpec,
    EstimatorSpec,
    TrainedEstimator,
    default_model_path,
    load_estimator,
)
from dominfer.models.training import TrainConfig, train_estimator
from tests.models.conftest import labelled_problems

SMALL = EstimatorConfig(EncoderConfig(hidden=16, layers=1, heads=2), mlp_hidden=16)
PAPER = EstimatorConfig(SMALL.encoder, SMALL.mlp_hidden, kind="paper")
REF = DatasetRef("tiny", "1.0.0", "ab" * 32)


@pytest.fixture(scope="module")
def graphs(vocabulary: Vocabulary) -> list[ElementGraphs]:
    return labelled_problems(("stacking", "sorting"), 8, vocabulary)


@pytest.fixture(scope="module")
def estimator(graphs: list[ElementGraphs], vocabulary: Vocabulary) -> TrainedEstimator:
    torch.set_num_threads(1)
    config = TrainConfig(epochs=5, patience=5, model=SMALL)
    return train_estimator(graphs, vocabulary, config, dataset=REF).estimator


@pytest.fixture(scope="module")
def pairs(vocabulary: Vocabulary) -> list[ProblemGraphs]:
    return labelled_problems(("stacking", "sorting"), 8, vocabulary, form="layout")


@pytest.fixture(scope="module")
def paper(pairs: list[ProblemGraphs], vocabulary: Vocabulary) -> TrainedEstimator:
    """The paper's estimator (one column per element of the vocabulary)."""
    torch.set_num_threads(1)
    config = TrainConfig(epochs=5, patience=5, model=PAPER)
    return train_estimator(pairs, vocabulary, config, dataset=REF).estimator


def test_a_checkpoint_round_trips(
    estimator: TrainedEstimator, graphs: list[ElementGraphs], vocabulary: Vocabulary, tmp_path: Path
) -> None:
    folder = estimator.save(tmp_path / "model")
    assert sorted(p.name for p in folder.iterdir()) == sorted([CONFIG, WEIGHTS])
    loaded = load_estimator(folder, vocabulary)
    for a, b in zip(estimator.probabilities(graphs), loaded.probabilities(graphs), strict=True):
        assert torch.equal(a, b)
    card = loaded.card
    assert card.weights_sha256 and card == read_card(folder, ElementEstimatorSpec)
    assert card.dataset == REF
    assert card.vocabulary_fingerprint == vocabulary.fingerprint()
    assert card.spec.predicates == vocabulary.predicate_names  # what it was trained on
    assert ModelCard.from_json(card.to_json(), ElementEstimatorSpec) == card
    saved = json.loads((folder / CONFIG).read_text())
    assert saved["format"] == MODEL_FORMAT and saved["kind"] == "gat-elements"
    assert saved["spec"]["config"]["encoder"]["hidden"] == 16
    assert saved["spec"]["config"]["kind"] == "elements"
    assert saved["spec"]["features"] == FEATURES_FORMAT
    assert saved["spec"]["generic_types"]["fixture"] == ["fixture", "object"]
    assert saved["weights"]["format"] == "dominfer.element-estimator/1"
    assert "calibration" in saved["metrics"] and saved["training"]["train_problems"] > 0


def test_the_paper_s_estimator_round_trips(
    paper: TrainedEstimator, pairs: list[ProblemGraphs], vocabulary: Vocabulary, tmp_path: Path
) -> None:
    folder = paper.save(tmp_path / "model")
    loaded = load_estimator(folder, vocabulary)
    for a, b in zip(paper.probabilities(pairs), loaded.probabilities(pairs), strict=True):
        assert torch.equal(a, b)
    assert loaded.card == read_card(folder, EstimatorSpec) and loaded.form == "layout"
    saved = json.loads((folder / CONFIG).read_text())
    assert saved["kind"] == "gat-relevance" and saved["spec"]["config"]["kind"] == "paper"
    assert saved["weights"]["format"] == "dominfer.estimator/1"
    with pytest.raises(ModelError, match="a gat-relevance model, not a domain estimator"):
        read_card(folder, ElementEstimatorSpec)


def test_the_paper_s_estimator_refuses_another_vocabulary(
    paper: TrainedEstimator, vocabulary: Vocabulary, tmp_path: Path
) -> None:
    folder = paper.save(tmp_path / "model")
    other = vocabulary.with_params("near", max_distance=0.5)
    assert other.fingerprint() != vocabulary.fingerprint()
    with pytest.raises(ModelError, match="trained for another vocabulary") as caught:
        load_estimator(folder, other)
    assert CONFIG in str(caught.value) and "retrain" in str(caught.value)
    assert "other classifier parameters" in str(caught.value)
    # a model trained with a plugin's vocabulary names the plugin a reader lacks
    card = json.loads((folder / CONFIG).read_text())
    (folder / CONFIG).write_text(json.dumps({**card, "plugins": [["fruit_bowl", "1.0.0"]]}))
    assert read_card(folder, EstimatorSpec).plugins == (("fruit_bowl", "1.0.0"),)
    with pytest.raises(PluginError, match=r"fruit_bowl 1\.0\.0, which is not loaded") as named:
        load_estimator(folder, other)
    assert CONFIG in str(named.value) and "--plugin" in str(named.value)


def test_the_element_estimators_score_any_vocabulary_of_the_generic_types(
    estimator: TrainedEstimator, vocabulary: Vocabulary, tmp_path: Path
) -> None:
    folder = estimator.save(tmp_path / "model")
    other = vocabulary.with_params("near", max_distance=0.5)
    # the fingerprint decides nothing
    assert load_estimator(folder, other).card == read_card(folder, ElementEstimatorSpec)
    robot = TypeHierarchy((*vocabulary.types.types, Type("robot", "object")))
    stranger = Vocabulary(robot, vocabulary.specs, vocabulary.actions)
    with pytest.raises(ModelError, match="descend from fixture, movable, support") as caught:
        load_estimator(folder, stranger)
    assert "type 'robot' descends from none" in str(caught.value)
    assert "declare it under movable" in str(caught.value)
    config = json.loads((folder / CONFIG).read_text())
    config["spec"]["features"] = "dominfer.element-features/0"
    (folder / CONFIG).write_text(json.dumps(config))
    with pytest.raises(ModelError, match="train it again"):
        load_estimator(folder, vocabulary)


class _Payload:
    """Unpickling this writes a file: the proof that a loader unpickled."""

    def __init__(self, marker: Path) -> None:
        self.marker = marker

    def __reduce__(self) -> tuple[object, tuple[str, str]]:
        return (Path.write_text, (str(self.marker), "unpickled"))  # type: ignore[return-value]


def test_loading_never_unpickles(
    estimator: TrainedEstimator, vocabulary: Vocabulary, tmp_path: Path
) -> None:
    import hashlib

    folder = estimator.save(tmp_path / "model")
    marker = tmp_path / "marker"
    weights = folder / WEIGHTS
    weights.write_bytes(pickle.dumps(_Payload(marker)))
    config = json.loads((folder / CONFIG).read_text())
    config["weights"]["sha256"] = hashlib.sha256(weights.read_bytes()).hexdigest()
    (folder / CONFIG).write_text(json.dumps(config))
    with pytest.raises(ModelError, match="cannot read the weights"):
        load_estimator(folder, vocabulary)
    assert not marker.exists()


def test_changed_weights_and_configs_are_named(
    estimator: TrainedEstimator, vocabulary: Vocabulary, tmp_path: Path
) -> None:
    folder = estimator.save(tmp_path / "model")
    data = bytearray((folder / WEIGHTS).read_bytes())
    data[-1] ^= 0xFF
    (folder / WEIGHTS).write_bytes(bytes(data))
    with pytest.raises(ModelError, match="sha256") as caught:
        load_estimator(folder, vocabulary)
    assert WEIGHTS in str(caught.value)
    (folder / CONFIG).write_text('{"format": "something/else"}')
    with pytest.raises(ModelError, match="unknown model config format 'something/else'"):
        load_estimator(folder, vocabulary)
    (folder / CONFIG).write_text(json.dumps({"format": MODEL_FORMAT, "kind": "bc-policy"}))
    with pytest.raises(ModelError, match="a bc-policy model, not a domain estimator"):
        load_estimator(folder, vocabulary)
    with pytest.raises(ModelError, match=r"no config\.json here"):
        load_estimator(tmp_path / "nowhere", vocabulary)


def test_saving_over_a_model_replaces_it_whole(
    estimator: TrainedEstimator, vocabulary: Vocabulary, tmp_path: Path
) -> None:
    folder = tmp_path / "model"
    (folder).mkdir()
    (folder / WEIGHTS).write_bytes(b"old")
    estimator.save(folder)
    assert load_estimator(folder, vocabulary).card == read_card(folder, ElementEstimatorSpec)


def test_a_card_of_the_first_estimator_format_still_loads(
    paper: TrainedEstimator, pairs: list[ProblemGraphs], vocabulary: Vocabulary, tmp_path: Path
) -> None:
    """As ``dominfer.estimator/1`` wrote it (the format of the shipped default model before the
    element estimators, a paper estimator): the same card, the same scores."""
    folder = paper.save(tmp_path / "model")
    card = read_card(folder, EstimatorSpec)
    new = json.loads((folder / CONFIG).read_text())
    spec = dict(new["spec"])
    temperature = spec.pop("temperature")
    old = {
        "format": "dominfer.estimator/1",
        "architecture": {"kind": "gat-relevance", **spec},
        "vocabulary_fingerprint": new["vocabulary_fingerprint"],
        "temperature": temperature,
        "dataset": new["dataset"],
        "training": new["training"],
        "metrics": new["metrics"],
        "weights": {"file": WEIGHTS, "sha256": new["weights"]["sha256"]},
    }
    del old["architecture"]["config"]["kind"]  # the cards before the element estimators
    del old["architecture"]["config"]["context"]
    (folder / CONFIG).write_text(json.dumps(old))
    loaded = load_estimator(folder, vocabulary)
    assert loaded.card == card and loaded.card.spec.config.kind == "paper"
    for a, b in zip(paper.probabilities(pairs), loaded.probabilities(pairs), strict=True):
        assert torch.equal(a, b)
    old["architecture"]["kind"] = "transformer"
    (folder / CONFIG).write_text(json.dumps(old))
    with pytest.raises(ModelError, match="unknown architecture 'transformer'"):
        load_estimator(folder, vocabulary)


def test_the_shipped_card_is_an_element_estimator_s(vocabulary: Vocabulary) -> None:
    folder = default_model_path()
    text = (folder / CONFIG).read_text()
    saved = json.loads(text)
    assert saved["format"] == MODEL_FORMAT and saved["kind"] == "gat-elements"
    card = read_card(folder, ElementEstimatorSpec, vocabulary)
    assert card.weights_sha256 == saved["weights"]["sha256"]
    assert card.spec.temperature_predicates == saved["spec"]["temperature"]["predicates"]
    assert card.spec.features == FEATURES_FORMAT
    assert dict(card.spec.generic_types) == {
        "fixture": ("fixture", "object"),
        "movable": ("movable", "support", "object"),
        "support": ("support", "object"),
    }
