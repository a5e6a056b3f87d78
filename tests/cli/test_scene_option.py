"""``--scene`` on every command that reads a log: a tracker's bag reads with it, not without."""

from __future__ import annotations

from pathlib import Path

import pytest
from typer.testing import CliRunner

from dominfer.cli.main import app

runner = CliRunner()


@pytest.fixture(scope="module")
def bag(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A person stacking two cubes, as a ROS 2 bag (no dominfer.scene record), scene file beside."""
    out = tmp_path_factory.mktemp("bag") / "logs" / "human.mcap"
    args = ["sim", "human", "-t", "stacking", "-n", "2", "--format", "ros2", "--out", str(out)]
    assert runner.invoke(app, args).exit_code == 0
    return out


def _commands(bag: Path, tmp: Path) -> dict[str, list[str]]:
    return {
        "ingest": ["ingest", "--print", str(bag)],
        "viz": ["viz", str(bag), "--out", str(tmp / "h.rrd")],
        "problem": ["problem", "from-log", str(bag), str(bag), "--out", str(tmp / "p.json")],
        "dataset": ["dataset", "build", "d", "--from", str(bag.parent), "--root", str(tmp / "ds")],
    }


@pytest.mark.parametrize("command", ["ingest", "viz", "problem", "dataset"])
def test_every_log_reader_takes_the_scene_file(command: str, bag: Path, tmp_path: Path) -> None:
    args = _commands(bag, tmp_path)[command]
    scene = str(bag.with_suffix(".scene.yaml"))
    with_scene = runner.invoke(app, [*args, "--scene", scene])
    assert with_scene.exit_code == 0, with_scene.output
    without = runner.invoke(app, args)
    # the batch command goes on past the log and says so; the others stop with exit code 1
    assert "--scene" in without.output and "ReaderConfig(scene=" in without.output
    assert without.exit_code == (0 if command == "dataset" else 1)
    bad = tmp_path / "bad.yaml"
    bad.write_text("objects: []\n")
    refused = runner.invoke(app, [*args, "--scene", str(bad)])
    assert refused.exit_code == 2 and "--scene" in refused.output


def test_infer_takes_the_scene_file(bag: Path, tmp_path: Path) -> None:
    args = ["infer", str(bag), "--validation", "1", "--objects", "2", "--probes", "0"]
    missing = runner.invoke(app, [*args, "--out", str(tmp_path / "a")])
    assert missing.exit_code == 1 and "--scene" in missing.output
    scene = str(bag.with_suffix(".scene.yaml"))
    result = runner.invoke(app, [*args, "--scene", scene, "--out", str(tmp_path / "b")])
    assert result.exit_code == 0, result.output
    assert "2 actions (segmented)" in result.output
