"""The tasks at the logic level: the twelve without a simulator, their entries, their problems."""

from __future__ import annotations

import subprocess
import sys

import pytest

from dominfer.errors import LogicError, UnknownNameError
from dominfer.logic.task_catalogue import TaskInfo
from dominfer.logic.tasks import TASKS, is_composed, sample_problem, task, task_info


def test_the_twelve_tasks_are_there_without_the_simulator() -> None:
    code = (
        "import sys; from dominfer.logic.tasks import TASKS, sample_problem; "
        "sample_problem('cooking', 3, 0); "
        "print(len(TASKS), any(m.startswith(('dominfer.sim', 'pybullet')) for m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["12", "False"]
    composed = {n for n, t in TASKS.items() if t.composed}
    assert composed == {"unpack_and_cook", "cook_and_plate", "labeling"}
    assert task_info("stacking").max_objects == 12 and task_info("hanoi").min_objects == 2
    assert task("hanoi").reference_domain().name == "hanoi"


def test_is_composed_counts_unknown_tasks_as_basic() -> None:
    assert is_composed("labeling") and not is_composed("stacking")
    assert not is_composed("juggling") and not is_composed(None)


def test_an_unknown_name_lists_the_known_ones() -> None:
    with pytest.raises(UnknownNameError, match="known tasks: cook_and_plate, cooking"):
        task_info("juggling")


def test_object_counts_outside_the_task_s_range_are_refused() -> None:
    with pytest.raises(LogicError, match="task stacking takes 2 to 12 objects, got 13"):
        sample_problem("stacking", 13, 0)


def test_an_entry_checks_its_fields() -> None:
    with pytest.raises(LogicError, match="cannot name a task"):
        TaskInfo("two words", "x")
    with pytest.raises(LogicError, match="1 <= min <= max"):
        TaskInfo("t", "x", min_objects=4, max_objects=3)
