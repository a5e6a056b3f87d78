"""``dominfer problem from-log``: a problem file from two recorded scenes."""

from __future__ import annotations

from pathlib import Path

from typer.testing import CliRunner

from dominfer.cli.main import app
from dominfer.logic.task_problem import read_task_problems

runner = CliRunner()


def test_problem_from_log_writes_a_problem_infer_reads(tmp_path: Path) -> None:
    made = []
    for still in ("initial", "final"):
        out = tmp_path / f"{still}.mcap"
        args = ["sim", "human", "-t", "stacking", "-n", "3", "-s", "2", "--still", still]
        result = runner.invoke(app, [*args, "--format", "ros2", "--out", str(out)])
        assert result.exit_code == 0, result.output
        made.append(str(out))
    problem = tmp_path / "problem.json"
    args = ["problem", "from-log", *made, "--out", str(problem)]
    result = runner.invoke(app, [*args, "--scene", str(tmp_path / "initial.scene.yaml")])
    assert result.exit_code == 0, result.output
    assert "stacking, 3 movable objects of 4; goal: on(" in result.output
    (read,) = read_task_problems([problem])
    assert len(read.goal) == 2 and read.task == "stacking"
    missing = runner.invoke(app, args)  # a bag says nothing of its objects
    assert missing.exit_code == 1 and "--scene" in missing.output
    absent = runner.invoke(app, ["problem", "from-log", "none.mcap", made[1], "--out", "x.json"])
    assert absent.exit_code == 2
