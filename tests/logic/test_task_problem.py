from __future__ import annotations

from pathlib import Path

import pytest

from dominfer.errors import LogicError
from dominfer.logic.task_problem import TaskProblem, read_task_problems, write_task_problem
from dominfer.logic.tasks import sample_problem
from dominfer.logic.vocabulary import Vocabulary

VOCAB = Vocabulary.default()


def test_validation_problems_round_trip_through_json(tmp_path: Path) -> None:
    sample = sample_problem("cooking", 3, 9)
    path = tmp_path / "p.json"
    write_task_problem(path, sample)
    (back,) = read_task_problems([path])
    assert back.objects == sample.objects
    assert back.goal == sample.goal
    assert back.initial_state(VOCAB) == sample.initial_state(VOCAB)


def test_problem_files_get_a_table_and_checked_goals() -> None:
    text = """{"objects": [
        {"name": "a", "type": "block", "position": [0.45, 0.0, 0.02]},
        {"name": "b", "type": "block", "position": [0.45, 0.2, 0.02]}],
      "goal": ["on(a,b)"]}"""
    problem = TaskProblem.from_json(text)
    assert problem.object("table").type == "table"
    assert problem.n_objects == 2
    with pytest.raises(LogicError, match="unknown objects"):
        TaskProblem.from_json(text.replace("on(a,b)", "on(a,c)"))
    with pytest.raises(LogicError, match=r"p\.json:1: not JSON"):
        TaskProblem.from_json("{", "p.json")
    assert TaskProblem.from_json(problem.to_json()).goal == problem.goal


def test_problem_files_keep_the_seed_and_refuse_an_unknown_format() -> None:
    sample = sample_problem("stacking", 2, 77)
    back = TaskProblem.from_json(sample.to_json())
    assert back == sample
    assert back.name == "stacking-2-77"
    text = sample.to_json().replace("dominfer.problem/1", "dominfer.problem/9")
    with pytest.raises(LogicError, match="unknown problem format"):
        TaskProblem.from_json(text, "q.json")
    with pytest.raises(LogicError, match="cannot read the problem file"):
        read_task_problems(["/nonexistent/q.json"])
