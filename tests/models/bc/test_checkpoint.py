from __future__ import annotations

import hashlib
import json
import pickle
from pathlib import Path

import pytest
import torch

from dominfer.errors import ModelError
from dominfer.logic.vocabulary import Vocabulary
from dominfer.models.bc import BCPolicy, Variant, load_policy, save_policy
from dominfer.models.bc.checkpoint import CONFIG, WEIGHTS, PolicySpec
from dominfer.models.bc.features import GraphLayout
from dominfer.models.checkpoint import DatasetRef, read_card
from tests.models.bc.test_features import decision_of


def saved(folder: Path, vocabulary: Vocabulary, variant: Variant = Variant.HYBRID) -> BCPolicy:
    torch.manual_seed(0)
    policy = BCPolicy.create(GraphLayout.of(variant, vocabulary), vocabulary, "stacking", hidden=32)
    save_policy(policy, folder, {"train_accuracy": 1.0}, dataset=DatasetRef("d", "1.0.0", "f"))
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
    assert config["kind"] == "bc-policy" and config["spec"]["variant"] == "hybrid"
    assert config["training"]["train_accuracy"] == 1.0
    assert config["vocabulary_fingerprint"] == vocabulary.fingerprint()
    card = read_card(tmp_path / "m", PolicySpec, vocabulary)
    assert card.spec.task == "stacking" and card.dataset == DatasetRef("d", "1.0.0", "f")
    assert card.weights_sha256 == sha256(tmp_path / "m" / WEIGHTS)


def test_a_checkpoint_of_another_vocabulary_is_refused(
    tmp_path: Path, vocabulary: Vocabulary
) -> None:
    saved(tmp_path / "m", vocabulary)
    other = vocabulary.with_params("near", max_distance=0.5)
    with pytest.raises(ModelError, match="trained for another vocabulary") as caught:
        load_policy(tmp_path / "m", other)
    assert "config.json" in str(caught.value) and "retrain" in str(caught.value)


def test_a_checkpoint_of_another_task_is_refused(tmp_path: Path, vocabulary: Vocabulary) -> None:
    saved(tmp_path / "m", vocabulary)
    with pytest.raises(ModelError, match="trained for task 'stacking', not 'washing'"):
        load_policy(tmp_path / "m", vocabulary, task="washing")


def sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def replace_weights(folder: Path, data: bytes) -> None:
    """Put ``data`` in place of the weights, and its sha256 in the card (past the sha check)."""
    (folder / WEIGHTS).write_bytes(data)
    config = json.loads((folder / CONFIG).read_text())
    config["weights"]["sha256"] = sha256(folder / WEIGHTS)
    (folder / CONFIG).write_text(json.dumps(config))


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
    replace_weights(tmp_path / "m", pickle.dumps({"w": _Touch(marker)}))
    with pytest.raises(ModelError, match="cannot read the weights"):
        load_policy(tmp_path / "m", vocabulary)
    assert not marker.exists()


def test_weights_of_another_shape_are_refused(tmp_path: Path, vocabulary: Vocabulary) -> None:
    saved(tmp_path / "m", vocabulary)
    saved(tmp_path / "other", vocabulary, Variant.LOGICAL)
    replace_weights(tmp_path / "m", (tmp_path / "other" / WEIGHTS).read_bytes())
    with pytest.raises(ModelError, match="do not fit the network"):
        load_policy(tmp_path / "m", vocabulary)


def test_a_folder_without_a_policy_is_named(tmp_path: Path, vocabulary: Vocabulary) -> None:
    with pytest.raises(ModelError, match=r"no config\.json"):
        load_policy(tmp_path, vocabulary)
    (tmp_path / CONFIG).write_text(json.dumps({"format": "dominfer.estimator/1"}))
    with pytest.raises(ModelError, match="not a behaviour-cloning policy"):
        load_policy(tmp_path, vocabulary)
    (tmp_path / CONFIG).write_text(json.dumps({"format": "dominfer.bc-policy/0"}))
    with pytest.raises(ModelError, match="unknown model config format") as caught:
        load_policy(tmp_path, vocabulary)
    assert "train the model again" in str(caught.value)


def test_a_changed_weights_file_is_named(tmp_path: Path, vocabulary: Vocabulary) -> None:
    saved(tmp_path / "m", vocabulary)
    data = bytearray((tmp_path / "m" / WEIGHTS).read_bytes())
    data[-1] ^= 0xFF
    (tmp_path / "m" / WEIGHTS).write_bytes(bytes(data))
    with pytest.raises(ModelError, match="sha256"):
        load_policy(tmp_path / "m", vocabulary)


def first_format(folder: Path) -> None:
    """Rewrite the card in ``folder`` as ``dominfer.bc-policy/1`` wrote it: one dictionary."""
    new = json.loads((folder / CONFIG).read_text())
    old = {
        "format": "dominfer.bc-policy/1",
        "kind": "bc-policy",
        **new["spec"],
        "vocabulary_fingerprint": new["vocabulary_fingerprint"],
        "training": {"train_accuracy": 1.0},
        "dominfer_version": "0.1.0",
    }
    (folder / CONFIG).write_text(json.dumps(old, indent=2))


def test_a_checkpoint_of_the_first_format_still_loads(
    tmp_path: Path, vocabulary: Vocabulary
) -> None:
    policy = saved(tmp_path / "m", vocabulary)
    first_format(tmp_path / "m")
    loaded = load_policy(tmp_path / "m", vocabulary, task="stacking")
    assert loaded.layout == policy.layout and loaded.task == "stacking"
    original, again = policy.net.state_dict(), loaded.net.state_dict()
    assert all(torch.equal(original[k], again[k]) for k in original)
    card = read_card(tmp_path / "m", PolicySpec)
    assert card.weights_sha256 == "" and card.dataset is None
    assert card.training == {"train_accuracy": 1.0, "dominfer_version": "0.1.0"}
    with pytest.raises(ModelError, match="trained for task 'stacking', not 'washing'"):
        load_policy(tmp_path / "m", vocabulary, task="washing")
    config = json.loads((tmp_path / "m" / CONFIG).read_text())
    del config["net"]
    (tmp_path / "m" / CONFIG).write_text(json.dumps(config))
    with pytest.raises(ModelError, match="malformed model config"):
        load_policy(tmp_path / "m", vocabulary)


def test_an_estimator_is_not_a_policy_nor_a_policy_an_estimator(
    tmp_path: Path, vocabulary: Vocabulary
) -> None:
    from dominfer.models.trained import default_model_path, load_estimator

    with pytest.raises(ModelError, match="a gat-elements model, not a behaviour-cloning"):
        load_policy(default_model_path(), vocabulary)
    saved(tmp_path / "m", vocabulary)
    with pytest.raises(ModelError, match="a bc-policy model, not a domain estimator"):
        load_estimator(tmp_path / "m", vocabulary)
