from __future__ import annotations

import json
import pickle
from pathlib import Path

import pytest
import torch

from dominfer.datasets.graphs import ProblemGraphs
from dominfer.errors import ModelError
from dominfer.logic.vocabulary import Vocabulary
from dominfer.models.checkpoint import CONFIG, WEIGHTS, DatasetRef, EstimatorCard, read_card
from dominfer.models.estimator import EstimatorConfig
from dominfer.models.scene_encoder import EncoderConfig
from dominfer.models.trained import TrainedEstimator, load_estimator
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
    assert card.weights_sha256 and card == read_card(folder)
    assert card.dataset == DatasetRef("tiny", "1.0.0", "ab" * 32)
    assert card.vocabulary_fingerprint == vocabulary.fingerprint()
    assert card.predicates == vocabulary.predicate_names
    assert EstimatorCard.from_json(card.to_json()) == card
    saved = json.loads((folder / CONFIG).read_text())
    assert saved["architecture"]["config"]["encoder"]["hidden"] == 16
    assert "calibration" in saved["metrics"] and saved["training"]["train_problems"] > 0


def test_a_model_of_another_vocabulary_is_refused(
    estimator: TrainedEstimator, vocabulary: Vocabulary, tmp_path: Path
) -> None:
    folder = estimator.save(tmp_path / "model")
    other = vocabulary.with_params("near", max_distance=0.5)
    assert other.fingerprint() != vocabulary.fingerprint()
    with pytest.raises(ModelError, match="trained for vocabulary") as caught:
        load_estimator(folder, other)
    assert CONFIG in str(caught.value) and "train a model" in str(caught.value)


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
    with pytest.raises(ModelError, match="not a dominfer estimator"):
        load_estimator(folder, vocabulary)
    with pytest.raises(ModelError, match="no estimator here"):
        load_estimator(tmp_path / "nowhere", vocabulary)


def test_saving_over_a_model_replaces_it_whole(
    estimator: TrainedEstimator, vocabulary: Vocabulary, tmp_path: Path
) -> None:
    folder = tmp_path / "model"
    (folder).mkdir()
    (folder / WEIGHTS).write_bytes(b"old")
    estimator.save(folder)
    assert load_estimator(folder, vocabulary).card == read_card(folder)
