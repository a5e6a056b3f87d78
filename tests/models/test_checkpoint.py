from __future__ import annotations

import json
import pickle
from pathlib import Path

import pytest
import torch

from dominfer.datasets.graphs import ProblemGraphs
from dominfer.errors import ModelError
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
    EstimatorSpec,
    TrainedEstimator,
    default_model_path,
    load_estimator,
)
from dominfer.models.training import TrainConfig, train_estimator
from tests.models.conftest import labelled_problems

SMALL = EstimatorConfig(EncoderConfig(hidden=16, layers=1, heads=2), mlp_hidden=16)


@pytest.fixture(scope="module")
def graphs(vocabulary: Vocabulary) -> list[ProblemGraphs]:
    return labelled_problems(("stacking", "sorting"), 8, vocabulary)


@pytest.fixture(scope="module")
def estimator(graphs: list[ProblemGraphs], vocabulary: Vocabulary) -> TrainedEstimator:
    torch.set_num_threads(1)
    config = TrainConfig(epochs=5, patience=5, model=SMALL)
    ref = DatasetRef("tiny", "1.0.0", "ab" * 32)
    return train_estimator(graphs, vocabulary, config, dataset=ref).estimator


def test_a_checkpoint_round_trips(
    estimator: TrainedEstimator, graphs: list[ProblemGraphs], vocabulary: Vocabulary, tmp_path: Path
) -> None:
    folder = estimator.save(tmp_path / "model")
    assert sorted(p.name for p in folder.iterdir()) == sorted([CONFIG, WEIGHTS])
    loaded = load_estimator(folder, vocabulary)
    for a, b in zip(estimator.probabilities(graphs), loaded.probabilities(graphs), strict=True):
        assert torch.equal(a, b)
    card = loaded.card
    assert card.weights_sha256 and card == read_card(folder, EstimatorSpec)
    assert card.dataset == DatasetRef("tiny", "1.0.0", "ab" * 32)
    assert card.vocabulary_fingerprint == vocabulary.fingerprint()
    assert card.spec.predicates == vocabulary.predicate_names
    assert ModelCard.from_json(card.to_json(), EstimatorSpec) == card
    saved = json.loads((folder / CONFIG).read_text())
    assert saved["format"] == MODEL_FORMAT and saved["kind"] == "gat-relevance"
    assert saved["spec"]["config"]["encoder"]["hidden"] == 16
    assert saved["weights"]["format"] == "dominfer.estimator/1"
    assert "calibration" in saved["metrics"] and saved["training"]["train_problems"] > 0


def test_a_model_of_another_vocabulary_is_refused(
    estimator: TrainedEstimator, vocabulary: Vocabulary, tmp_path: Path
) -> None:
    folder = estimator.save(tmp_path / "model")
    other = vocabulary.with_params("near", max_distance=0.5)
    assert other.fingerprint() != vocabulary.fingerprint()
    with pytest.raises(ModelError, match="trained for another vocabulary") as caught:
        load_estimator(folder, other)
    assert CONFIG in str(caught.value) and "retrain" in str(caught.value)
    assert "other classifier parameters" in str(caught.value)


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
    assert load_estimator(folder, vocabulary).card == read_card(folder, EstimatorSpec)


def test_a_card_of_the_first_estimator_format_still_loads(
    estimator: TrainedEstimator, graphs: list[ProblemGraphs], vocabulary: Vocabulary, tmp_path: Path
) -> None:
    """As ``dominfer.estimator/1`` wrote it (the shipped default model's format): the same
    card, the same scores."""
    folder = estimator.save(tmp_path / "model")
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
    (folder / CONFIG).write_text(json.dumps(old))
    loaded = load_estimator(folder, vocabulary)
    assert loaded.card == card
    for a, b in zip(estimator.probabilities(graphs), loaded.probabilities(graphs), strict=True):
        assert torch.equal(a, b)
    old["architecture"]["kind"] = "transformer"
    (folder / CONFIG).write_text(json.dumps(old))
    with pytest.raises(ModelError, match="unknown architecture 'transformer'"):
        load_estimator(folder, vocabulary)


def test_the_shipped_card_is_read_unchanged(vocabulary: Vocabulary) -> None:
    folder = default_model_path()
    text = (folder / CONFIG).read_text()
    assert json.loads(text)["format"] == "dominfer.estimator/1"
    card = read_card(folder, EstimatorSpec, vocabulary)
    assert card.weights_sha256 == json.loads(text)["weights"]["sha256"]
    assert card.spec.temperature_predicates == json.loads(text)["temperature"]["predicates"]
