from __future__ import annotations

import json
import pickle
from pathlib import Path

import pytest
import torch

from dominfer.errors import ModelError
from dominfer.logic.vocabulary import Vocabulary
from dominfer.models.bc import BCPolicy, Variant, load_policy, save_policy
from dominfer.models.bc.checkpoint import CONFIG, WEIGHTS
from dominfer.models.bc.features import GraphLayout
from tests.models.bc.test_features import decision_of


def saved(folder: Path, vocabulary: Vocabulary, variant: Variant = Variant.HYBRID) -> BCPolicy:
    torch.manual_seed(0)
    policy = BCPolicy.create(GraphLayout.of(variant, vocabulary), vocabulary, "stacking", hidden=32)
    save_policy(policy, folder, {"train_accuracy": 1.0})
    return policy


def test_round_trip_gives_the_same_policy(tmp_path: Path, vocabulary: Vocabulary) -> None:
    policy = saved(tmp_path / "m", vocabulary)
    loaded = load_policy(tmp_path / "m", vocabulary, task="stacking")
    assert loaded.task == "stacking" and loaded.layout == policy.layout
    original, again = policy.net.state_dict(), loaded.net.state_dict()
    assert original.keys() == again.keys()
    assert all(torch.equal(original[k], again[k]) for k in original)
    decision = decision_of("stacking", 3, 2, vocabulary)
    assert loaded.choose(decision) == policy.choose(decision)
    config = json.loads((tmp_path / "m" / CONFIG).read_text())
    assert config["variant"] == "hybrid" and config["training"] == {"train_accuracy": 1.0}
    assert config["vocabulary_fingerprint"] == vocabulary.fingerprint()


def test_a_checkpoint_of_another_vocabulary_is_refused(
    tmp_path: Path, vocabulary: Vocabulary
) -> None:
    saved(tmp_path / "m", vocabulary)
    other = vocabulary.with_params("near", max_distance=0.5)
    with pytest.raises(ModelError, match="trained with another vocabulary") as caught:
        load_policy(tmp_path / "m", other)
    assert "config.json" in str(caught.value) and "retrain" in str(caught.value)


def test_a_checkpoint_of_another_task_is_refused(tmp_path: Path, vocabulary: Vocabulary) -> None:
    saved(tmp_path / "m", vocabulary)
    with pytest.raises(ModelError, match="trained for task 'stacking', not 'washing'"):
        load_policy(tmp_path / "m", vocabulary, task="washing")


class _Touch:
    """Unpickling this creates the file ``path``."""

    def __init__(self, path: Path) -> None:
        self.path = path

    def __reduce__(self) -> tuple[object, tuple[Path]]:
        return (Path.touch, (self.path,))


def test_weights_are_never_unpickled(tmp_path: Path, vocabulary: Vocabulary) -> None:
    """A pickle in place of the safetensors file is refused, and its payload never runs."""
    pickle.loads(pickle.dumps(_Touch(tmp_path / "probe")))  # the payload works when unpickled
    assert (tmp_path / "probe").exists()
    saved(tmp_path / "m", vocabulary)
    marker = tmp_path / "unpickled"
    (tmp_path / "m" / WEIGHTS).write_bytes(pickle.dumps({"w": _Touch(marker)}))
    with pytest.raises(ModelError, match="cannot read the weights"):
        load_policy(tmp_path / "m", vocabulary)
    assert not marker.exists()


def test_weights_of_another_shape_are_refused(tmp_path: Path, vocabulary: Vocabulary) -> None:
    saved(tmp_path / "m", vocabulary)
    saved(tmp_path / "other", vocabulary, Variant.LOGICAL)
    (tmp_path / "m" / WEIGHTS).write_bytes((tmp_path / "other" / WEIGHTS).read_bytes())
    with pytest.raises(ModelError, match="do not fit the network"):
        load_policy(tmp_path / "m", vocabulary)


def test_a_folder_without_a_policy_is_named(tmp_path: Path, vocabulary: Vocabulary) -> None:
    with pytest.raises(ModelError, match=r"no config\.json"):
        load_policy(tmp_path, vocabulary)
    (tmp_path / CONFIG).write_text(json.dumps({"format": "dominfer.estimator/1"}))
    with pytest.raises(ModelError, match="not a behaviour-cloning policy"):
        load_policy(tmp_path, vocabulary)
