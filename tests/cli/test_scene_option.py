"""``--scene`` on every command that reads a log: a tracker's bag reads with it, not without."""

from __future__ import annotations

from pathlib import Path

import pytest
import typer
from typer.testing import CliRunner

from dominfer.cli.main import app
from dominfer.cli.scene_option import log_reader
from dominfer.ingest.read.mcap_reader import ReaderConfig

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
    assert "2 actions (segmented)" in " ".join(result.output.split())  # wrapped beside a long path


@pytest.fixture(scope="module")
def demo(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A simulated demonstration: its gripper's frame is ``gripper``, a cube's is ``block0``."""
    out = tmp_path_factory.mktemp("demo") / "logs" / "demo.mcap"
    args = ["sim", "demo", "-t", "stacking", "-n", "2", "--out", str(out)]
    assert runner.invoke(app, args).exit_code == 0
    return out


@pytest.mark.parametrize("command", ["ingest", "viz", "problem", "dataset"])
def test_every_log_reader_takes_the_reader_options(
    command: str, demo: Path, tmp_path: Path
) -> None:
    args = _commands(demo, tmp_path)[command]
    assert runner.invoke(app, args).exit_code == 0
    # calling the cube the gripper clashes with the log's own gripper frame, and says which option
    clash = runner.invoke(app, [*args, "--gripper-frame", "block0"])
    assert "--gripper-frame NAME" in clash.output, clash.output
    assert clash.exit_code == (0 if command == "dataset" else 1)
    bad = runner.invoke(app, [*args, "--frame-name", "no-equals-sign"])
    assert bad.exit_code == 2 and "--frame-name" in bad.output


def test_the_reader_options_make_the_reader_config() -> None:
    config = log_reader(
        None,
        ["/tracker/cube", "/tf"],
        ["/tracker/cube=block0", "/tracker/all=a, b"],
        "panda_hand",
    )
    assert config.pose_topics == ("/tf", "/tf_static", "/tracker/cube")
    assert dict(config.frame_names) == {"/tracker/cube": "block0", "/tracker/all": ("a", "b")}
    assert config.gripper_frame == "panda_hand"
    assert log_reader(None) == ReaderConfig()
    for wrong in ("/tracker/cube", "=block0", "/tracker/all=a,,b"):
        with pytest.raises(typer.BadParameter, match="TOPIC=NAME"):
            log_reader(None, frame_names=[wrong])
    with pytest.raises(typer.BadParameter, match="world_frame and gripper_frame") as refused:
        log_reader(None, gripper_frame="world")
    assert refused.value.param_hint == "--gripper-frame"


def test_infer_takes_the_reader_options(demo: Path, tmp_path: Path) -> None:
    args = ["infer", str(demo), "--gripper-frame", "block0", "--out", str(tmp_path / "out")]
    clash = runner.invoke(app, args)
    assert clash.exit_code == 1 and "--gripper-frame NAME" in clash.output
    assert not (tmp_path / "out").exists()
