from __future__ import annotations

import shutil
from pathlib import Path

import polars as pl
import pytest

from dominfer.datasets import Dataset
from dominfer.errors import ModelError
from dominfer.models.bc.pairs import task_pairs
from tests.datasets.conftest import as_format_1


def test_every_transition_of_the_task_is_one_pair(bc_root: Path) -> None:
    dataset = Dataset.open(bc_root, "small")
    pairs = task_pairs(dataset, "stacking", continuous=False)
    episodes = (
        dataset.table("problems").filter(pl.col("task") == "stacking")["episode_index"].to_list()
    )
    steps = dataset.table("transitions").filter(pl.col("episode_index").is_in(episodes))
    assert [(p.episode_index, p.step) for p in pairs] == list(
        steps.sort("episode_index", "step").select("episode_index", "step").iter_rows()
    )
    first = pairs[0]
    row = steps.row(0, named=True)
    assert str(first.action) == f"{row['action']}({','.join(row['arguments'])})"
    assert {str(a) for a in first.decision.state} == set(row["pre"])
    assert first.decision.goal and first.decision.continuous == {}


def test_continuous_state_is_the_one_at_the_step_start(bc_root: Path) -> None:
    """Poses and properties are those at each step's start: after pick the food is lifted,
    after wash it is clean."""
    dataset = Dataset.open(bc_root, "small")
    pairs = task_pairs(dataset, "washing", continuous=True)
    episode = [p for p in pairs if p.episode_index == pairs[0].episode_index]
    by_action = {str(p.action): p for p in episode}
    picked = episode[0].action.objects[0]
    assert str(episode[0].action) == f"pick({picked})"
    lifted = episode[1].decision.continuous[picked].position[2]
    assert lifted > episode[0].decision.continuous[picked].position[2] + 0.02
    assert episode[0].decision.continuous[picked].properties["dirt"] == pytest.approx(1.0)
    after_wash = episode[episode.index(by_action[f"wash({picked})"]) + 1]
    assert after_wash.decision.continuous[picked].properties["dirt"] == pytest.approx(0.0)


def test_a_task_the_dataset_lacks_is_named(bc_root: Path) -> None:
    with pytest.raises(ModelError, match=r"no problems of task 'hanoi'.*stacking, washing"):
        task_pairs(Dataset.open(bc_root, "small"), "hanoi", continuous=False)


def test_a_version_without_properties_trains_logical_policies_only(
    bc_root: Path, tmp_path: Path
) -> None:
    shutil.copytree(bc_root / "small", tmp_path / "small")
    as_format_1(tmp_path / "small" / "1.0.0")
    dataset = Dataset.open(tmp_path, "small")
    logical = task_pairs(dataset, "washing", continuous=False)
    assert logical == task_pairs(Dataset.open(bc_root, "small"), "washing", continuous=False)
    with pytest.raises(ModelError, match=r"dominfer.dataset/1\) has no properties") as caught:
        task_pairs(dataset, "washing", continuous=True)
    assert "build the dataset again" in str(caught.value)
