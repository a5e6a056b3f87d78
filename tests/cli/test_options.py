"""The shared options: ``--fidelity`` and ``--executor`` parse once, list the choices on a bad
value (exit 2), and the evaluation's old executor name still works for a release."""

from __future__ import annotations

from pathlib import Path

import pytest
import typer
from typer.testing import CliRunner

from dominfer.cli.main import app
from dominfer.cli.options import executor_config, parse_fidelity
from dominfer.executor import ExecutorConfig
from dominfer.sim.fidelity import Fidelity

runner = CliRunner(env={"COLUMNS": "200"})  # rich wraps error panels at 80 otherwise


def test_the_parsers(capsys: pytest.CaptureFixture[str]) -> None:
    assert parse_fidelity("full") is Fidelity.FULL
    with pytest.raises(typer.BadParameter, match="known fidelity modes: full, kinematic"):
        parse_fidelity("fast")
    assert executor_config("local", 3, None) == ExecutorConfig("local", 3)
    assert executor_config("ray", 2, "auto") == ExecutorConfig("ray", 2, "auto")
    assert capsys.readouterr().err == ""
    assert executor_config("process", 2, None) == ExecutorConfig("local", 2)
    assert "--executor process is now called local" in capsys.readouterr().err
    with pytest.raises(typer.BadParameter, match="choose one of local, ray"):
        executor_config("spark", 1, None)
    with pytest.raises(typer.BadParameter, match="needs the ray executor"):
        executor_config("process", 1, "auto")


def test_each_old_executor_name_passes_the_command_line(tmp_path: Path) -> None:
    # both commands get past --executor with the other one's name and fail on what follows
    args = ["eval", "success", "--executor", "local", "-m", "magic", "-o", str(tmp_path)]
    result = runner.invoke(app, args)
    assert result.exit_code == 1 and "unknown method 'magic'" in result.output
    result = runner.invoke(app, [*args[:3], "process", *args[4:]])
    assert result.exit_code == 1 and "unknown method 'magic'" in result.output
    args = ["dataset", "generate", "x", "--tasks", "stacking", "--root", str(tmp_path)]
    result = runner.invoke(app, [*args, "--executor", "process", "--ray-address", "auto"])
    assert result.exit_code == 2 and "needs the ray executor" in result.output
    result = runner.invoke(app, [*args, "--executor", "spark"])
    assert result.exit_code == 2 and "local, ray" in result.output
