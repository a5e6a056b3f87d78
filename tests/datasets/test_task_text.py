"""``goal_sentence``: a problem's goal as the task sentence of a LeRobot episode."""

from __future__ import annotations

import pytest

from dominfer.datasets.task_text import goal_sentence
from dominfer.logic.atoms import Atom


@pytest.mark.parametrize(
    ("goal", "sentence"),
    [
        (["on(block0,block1)", "on_table(block1)"], "put block0 on block1, block1 on the table"),
        (["on(block1,block2)", "on(block0,block1)"], "put block0 on block1, block1 on block2"),
        (["cleaned(food0)", "cleaned(food1)", "cleaned(food2)"], "clean food0, food1 and food2"),
        (
            ["cooked(food0)", "on(food0,plate0)", "cleaned(food0)"],
            "clean food0; cook food0; put food0 on plate0",
        ),
        (["in_region(block0,region_red)"], "put block0 in region_red"),
        (["drawn(paper0)", "in_bin(cup)"], "draw on paper0; put cup in the bin"),
        (["near(a,b)"], "make near(a,b) true"),  # a predicate without a phrase
    ],
)
def test_a_goal_reads_as_one_sentence(goal: list[str], sentence: str) -> None:
    assert goal_sentence(goal) == sentence
    assert goal_sentence([Atom.parse(a) for a in goal]) == sentence  # atoms or their text


def test_without_a_goal_the_task_says_it() -> None:
    assert goal_sentence([], "washing") == "wash every food item in the sink"
    assert goal_sentence([], "my_task") == "a demonstration of my task"
    assert goal_sentence([]) == "a demonstration"
