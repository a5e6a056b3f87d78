from __future__ import annotations

from pathlib import Path

import pytest
import torch

from dominfer.errors import ModelError, UnknownNameError
from dominfer.logic.tasks import sample_problem
from dominfer.logic.vocabulary import Vocabulary
from dominfer.models.bc import BCTrainConfig, BCTrainResult, train_bc
from dominfer.models.bc.train import EpochStats, _better, split_episodes
from dominfer.rollout.policy_run import RunReason, run_policy
from tests.models.bc.conftest import FRESH_SEEDS


def test_the_policy_learns_what_it_was_shown(stacking_logical: BCTrainResult) -> None:
    result = stacking_logical
    assert result.train_accuracy >= 0.95
    assert result.validation_accuracy is not None and result.validation_pairs > 0
    assert not set(result.train_episodes) & set(result.validation_episodes)
    assert result.summary()["train_accuracy"] == result.train_accuracy


@pytest.mark.slow
def test_a_policy_trained_on_a_small_dataset_solves_fresh_stacking_problems(
    stacking_logical: BCTrainResult,
) -> None:
    for seed in FRESH_SEEDS:
        outcome = run_policy(stacking_logical.policy, sample_problem("stacking", 2, seed))
        assert outcome.success, outcome.describe()
        assert outcome.reason is RunReason.SOLVED
        assert outcome.steps == outcome.skills == len(outcome.executed) == 2
        assert [a.name for a in outcome.executed] == ["pick", "stack"]


def test_the_same_seed_gives_the_same_policy_and_another_seed_another(bc_root: Path) -> None:
    def weights(seed: int) -> dict[str, torch.Tensor]:
        config = BCTrainConfig("washing", "continuous", epochs=3, seed=seed)
        return train_bc(bc_root, "small", config).policy.net.state_dict()

    first, again, other = weights(0), weights(0), weights(1)
    assert all(torch.equal(first[k], again[k]) for k in first)
    assert not all(torch.equal(first[k], other[k]) for k in first)


def test_early_stopping_stops_before_the_last_epoch(bc_root: Path) -> None:
    config = BCTrainConfig("stacking", "logical", epochs=400, patience=5)
    seen: list[EpochStats] = []
    result = train_bc(bc_root, "small", config, on_epoch=seen.append)
    assert result.epochs < 400 and result.epochs - result.best_epoch == 5
    assert list(result.history) == seen and len(seen) == result.epochs
    assert [s.epoch for s in seen if s.best][-1] == result.best_epoch
    assert all(s.train_accuracy is not None and s.val_accuracy is not None for s in seen)


def test_once_every_step_is_right_a_clearly_lower_loss_still_counts() -> None:
    config = BCTrainConfig("stacking")

    def stats(epoch: int, loss: float, fits: float, held: float) -> EpochStats:
        return EpochStats(epoch, loss, loss + 0.1, train_accuracy=fits, val_accuracy=held)

    first_fit = stats(10, 2.6, 1.0, 1.0)  # right by a hair: near-uniform scores
    assert _better(stats(11, 1.0, 1.0, 1.0), first_fit, config)
    assert not _better(stats(11, 2.59, 1.0, 1.0), first_fit, config)  # < min_loss_drop
    assert not _better(stats(11, 0.1, 1.0, 0.5), first_fit, config)  # held-out worse
    assert _better(stats(11, 9.0, 0.96, 1.0), stats(10, 1.0, 0.9, 1.0), config)


def test_validation_split_is_by_episode_and_deterministic() -> None:
    train, held = split_episodes(range(10), 0.2, seed=0)
    assert len(held) == 2 and sorted(train + held) == list(range(10))
    assert split_episodes(range(10), 0.2, seed=0) == (train, held)
    assert split_episodes(range(10), 0.2, seed=3) != (train, held)
    assert split_episodes([4], 0.2, seed=0) == ((4,), ())
    assert split_episodes(range(5), 0.0, seed=0) == (tuple(range(5)), ())


def test_a_dataset_of_another_vocabulary_is_refused(bc_root: Path) -> None:
    other = Vocabulary.default().with_params("near", max_distance=0.5)
    with pytest.raises(ModelError, match="another vocabulary"):
        train_bc(bc_root, "small", BCTrainConfig("stacking"), vocabulary=other)


def test_config_checks_its_fields() -> None:
    with pytest.raises(UnknownNameError, match="unknown task 'cleaning'"):
        BCTrainConfig("cleaning")
    with pytest.raises(UnknownNameError, match=r"unknown variant 'symbolic'.*continuous, hybrid"):
        BCTrainConfig("stacking", "symbolic")  # type: ignore[arg-type]
    with pytest.raises(ModelError, match="val_fraction"):
        BCTrainConfig("stacking", val_fraction=1.0)
    with pytest.raises(ModelError, match="threads"):
        BCTrainConfig("stacking", threads=0)
    config = BCTrainConfig("stacking", "hybrid", epochs=5, lr=0.1)
    assert (config.epochs, config.patience, config.lr, config.weight_decay) == (5, 40, 0.1, 1e-5)
