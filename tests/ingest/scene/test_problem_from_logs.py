"""Validation problems made from a recorded initial scene and a recorded goal scene."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from dominfer.errors import IngestError
from dominfer.ingest.pipeline import IngestConfig
from dominfer.ingest.scene.problem_from_logs import problem_from_logs
from dominfer.ingest.scene.scene_file import read_scene, reader_config
from dominfer.logic.atoms import Atom
from dominfer.logic.task_problem import TaskProblem
from dominfer.rollout.human import (
    Format,
    HumanConfig,
    TrackerConfig,
    place_objects,
    record_human_demo,
)
from dominfer.rollout.human_motion import STILLS

NOISY = HumanConfig(tracker=TrackerConfig(noise_mm=3.0, noise_deg=3.0, drop_rate=0.1))


def _scenes(task: str, n: int, seed: int, folder: Path, fmt: Format = "mcap") -> tuple[Path, Path]:
    """Recordings of the problem's initial and its final scene, standing still."""
    placements = place_objects(task, n, seed)
    paths = []
    for still in STILLS:
        out = folder / f"{still}.mcap"
        demo = record_human_demo(
            task, n, seed, out, NOISY, format=fmt, placements=placements, still=still
        )
        paths.append(demo.path)
    return paths[0], paths[1]


@pytest.mark.parametrize(("task", "n"), [("stacking", 4), ("hanoi", 3), ("sorting", 3)])
def test_the_problem_is_the_sampled_one_seen_through_a_noisy_tracker(
    task: str, n: int, tmp_path: Path
) -> None:
    from dominfer.logic.tasks import sample_problem

    init, goal = _scenes(task, n, 3, tmp_path)
    made = problem_from_logs(init, goal, seed=3)
    truth = sample_problem(task, n, 3)
    assert made.goal == truth.goal  # the goal predicates are found, the goal atoms all of them
    assert (made.task, made.n_objects) == (task, n)
    assert [o.name for o in made.objects] == [o.name for o in truth.objects]
    for got, want in zip(made.objects, truth.objects, strict=True):
        assert got.type == want.type and got.size == pytest.approx(want.size)
        # 3 mm of noise on every frame, but the object rests: its median is within a millimetre
        assert np.linalg.norm(np.subtract(got.position, want.position)) < 0.0015
        assert abs(got.yaw - want.yaw) < np.radians(1.5)
    again = TaskProblem.from_json(made.to_json())
    assert again == made


def test_a_kitchen_problem_keeps_the_properties_and_states_the_process(tmp_path: Path) -> None:
    init, goal = _scenes("washing", 2, 0, tmp_path)
    made = problem_from_logs(init, goal)
    assert made.object("food0").properties["dirt"] == pytest.approx(1.0)
    assert Atom.parse("cleaned(food0)") in made.goal
    only = problem_from_logs(init, goal, predicates=["cleaned"])
    assert {a.predicate for a in only.goal} == {"cleaned"}


def test_a_tracker_bag_needs_its_scene_file_and_a_goal(tmp_path: Path) -> None:
    init, goal = _scenes("stacking", 3, 1, tmp_path, fmt="ros2")
    with pytest.raises(IngestError, match="--scene"):
        problem_from_logs(init, goal)
    config = IngestConfig(reader=reader_config(read_scene(tmp_path / "initial.scene.yaml")))
    made = problem_from_logs(init, goal, config)
    assert made.object("table").position == (0.6, 0.0, -0.025)  # from the scene file
    with pytest.raises(IngestError, match="states no goal"):
        problem_from_logs(init, init, config)


def test_the_readme_problem_file_reads() -> None:
    import re

    readme = (Path(__file__).resolve().parents[3] / "README.md").read_text()
    (example,) = re.findall(r"^```json\n(.*?)^```", readme, re.S | re.M)
    problem = TaskProblem.from_json(example)
    assert [o.name for o in problem.objects] == ["table", "a", "b"]  # the table is added
    assert problem.object("b").yaw == 0.3 and problem.goal == {Atom.parse("on(a,b)")}
