from __future__ import annotations

import subprocess
import sys

import pytest

from dominfer.errors import LogicError, UnknownNameError
from dominfer.logic import task_catalogue
from dominfer.logic.task_catalogue import TASK_CATALOGUE, TaskInfo, add_task, is_composed, task_info


def test_the_twelve_tasks_are_there_without_the_simulator() -> None:
    code = (
        "import sys; from dominfer.logic.task_catalogue import TASK_CATALOGUE; "
        "print(len(TASK_CATALOGUE), any(m.startswith('dominfer.sim') for m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["12", "False"]
    composed = {n for n, t in TASK_CATALOGUE.items() if t.composed}
    assert composed == {"unpack_and_cook", "cook_and_plate", "labeling"}
    assert task_info("stacking").max_objects == 12 and task_info("hanoi").min_objects == 2


def test_is_composed_counts_unknown_tasks_as_basic() -> None:
    assert is_composed("labeling") and not is_composed("stacking")
    assert not is_composed("juggling") and not is_composed(None)


def test_an_unknown_name_lists_the_known_ones() -> None:
    with pytest.raises(UnknownNameError, match="known tasks: cook_and_plate, cooking"):
        task_info("juggling")


def test_a_new_task_is_added_once(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(task_catalogue, "_TASKS", dict(task_catalogue._TASKS))
    info = TaskInfo("juggling", "Keep three balls in the air.", min_objects=3, max_objects=3)
    assert add_task(info) is info and task_info("juggling") == info
    assert add_task(TaskInfo("juggling", "Keep three balls in the air.", False, 3, 3)) == info
    with pytest.raises(LogicError, match="in the catalogue already"):
        add_task(TaskInfo("stacking", "Something else."))


def test_an_entry_checks_its_fields() -> None:
    with pytest.raises(LogicError, match="cannot name a task"):
        TaskInfo("two words", "x")
    with pytest.raises(LogicError, match="1 <= min <= max"):
        TaskInfo("t", "x", min_objects=4, max_objects=3)
