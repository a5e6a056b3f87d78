"""Splits by task and by seed: deterministic, composed tasks never in training."""

from __future__ import annotations

import pytest

from dominfer.datasets.splits import Split, leave_one_task_out, seed_fraction
from dominfer.errors import DatasetError, UnknownNameError
from dominfer.logic.tasks import TASKS

BASIC = [n for n, t in TASKS.items() if not t.composed]
PROBLEMS = [(t, f"{t}-{2 + i % 3}-{i}") for t in TASKS for i in range(30)]


def members(split: Split) -> list[str]:
    return [pid for task, pid in PROBLEMS if split.contains(task, pid)]


def test_leave_one_task_out_trains_on_the_other_basic_tasks() -> None:
    pairs = leave_one_task_out(list(TASKS))
    assert [test.held_out for _, test in pairs] == BASIC
    train, test = pairs[0]
    assert {p.rsplit("-", 2)[0] for p in members(test)} == {BASIC[0]}
    trained = {p.rsplit("-", 2)[0] for p in members(train)}
    assert trained == set(BASIC) - {BASIC[0]}


def test_seed_split_is_deterministic_disjoint_and_keeps_composed_out_of_training() -> None:
    train, test = Split("seed", "train"), Split("seed", "test")
    a, b = members(train), members(test)
    assert not set(a) & set(b) and len(a) + len(b) == len(PROBLEMS)
    assert members(Split.parse("seed:train")) == a  # the same split from its text
    composed = {n for n, t in TASKS.items() if t.composed}
    assert not {p.rsplit("-", 2)[0] for p in a} & composed
    basic_test = [p for p in b if p.rsplit("-", 2)[0] not in composed]
    assert 0.1 < len(basic_test) / (30 * len(BASIC)) < 0.3  # about the 0.2 asked for
    other = Split("seed", "train", salt="x")
    assert members(other) != a  # the salt changes the split
    assert 0.0 <= seed_fraction("stacking-2-0") < 1.0


@pytest.mark.parametrize(
    "text", ["all", "seed:train", "seed:test:0.3", "task:stacking:train", "task:hanoi:test"]
)
def test_split_text_round_trips(text: str) -> None:
    split = Split.parse(text)
    assert Split.parse(str(split)) == split


def test_bad_splits_are_refused() -> None:
    for text in ("seeds:train", "task:stacking", "seed:val", "seed:test:2"):
        with pytest.raises(DatasetError):
            Split.parse(text)
    with pytest.raises(UnknownNameError):
        Split.parse("task:juggling:train")
