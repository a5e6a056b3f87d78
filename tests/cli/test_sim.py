from __future__ import annotations

from pathlib import Path

from typer.testing import CliRunner

from dominfer.cli.main import app
from dominfer.logic.tasks import TASKS
from tests.sim.conftest import read_log

runner = CliRunner()


def test_sim_tasks_lists_all_twelve() -> None:
    result = runner.invoke(app, ["sim", "tasks"], terminal_width=200)
    assert result.exit_code == 0, result.output
    for name in TASKS:
        assert name in result.output
    assert result.output.count("composed") == 3


def test_sim_demo_writes_a_log(tmp_path: Path) -> None:
    out = tmp_path / "demo.mcap"
    args = ["sim", "demo", "--task", "stacking", "-n", "2", "--seed", "4", "--out", str(out)]
    result = runner.invoke(app, args)
    assert result.exit_code == 0, result.output
    assert f"{out}: stacking, 2 objects, seed 4" in result.output
    log = read_log(out)
    assert log.scene.seed == 4 and log.actions


def test_sim_demo_options_change_the_log(tmp_path: Path) -> None:
    out = tmp_path / "demo.mcap"
    args = [
        "sim",
        "demo",
        "-t",
        "sorting",
        "-n",
        "2",
        "-o",
        str(out),
        "--no-labels",
        "--rate",
        "10",
    ]
    result = runner.invoke(app, args)
    assert result.exit_code == 0, result.output
    log = read_log(out)
    assert not log.actions
    times = [t for t, _, _ in log.poses["gripper"]]
    assert times[1] - times[0] == 100_000_000  # 10 Hz


def test_sim_demo_count_writes_a_batch(tmp_path: Path) -> None:
    args = ["sim", "demo", "-t", "hanoi", "-n", "2", "-s", "3", "-k", "2", "-o", str(tmp_path)]
    result = runner.invoke(app, args)
    assert result.exit_code == 0, result.output
    assert sorted(p.name for p in tmp_path.glob("*.mcap")) == ["hanoi-2-3.mcap", "hanoi-2-4.mcap"]


def test_sim_demo_bad_input_exit_codes(tmp_path: Path) -> None:
    out = str(tmp_path / "x.mcap")
    result = runner.invoke(app, ["sim", "demo", "-t", "juggling", "-o", out])
    assert result.exit_code == 1
    assert "unknown task 'juggling'" in str(result.exception) + result.output
    result = runner.invoke(app, ["sim", "demo", "-t", "stacking", "-o", out, "--fidelity", "fast"])
    assert result.exit_code == 2
    assert not Path(out).exists()


def test_sim_human_writes_a_bag_and_its_scene_file(tmp_path: Path) -> None:
    from dominfer.ingest import read_log
    from dominfer.ingest.scene.scene_file import read_scene, reader_config

    out = tmp_path / "human.mcap"
    args = ["sim", "human", "-t", "stacking", "-n", "2", "--format", "ros2", "--out", str(out)]
    result = runner.invoke(app, args)
    assert result.exit_code == 0, result.output
    assert "moves: pick(block" in result.output and "human.scene.yaml" in result.output
    log = read_log(out, reader_config(read_scene(tmp_path / "human.scene.yaml")))
    assert not log.labelled and "gripper" not in log.frames and "camera" in log.frames
    bad = runner.invoke(app, [*args[:-2], "--format", "avi", "--out", str(out)])
    assert bad.exit_code == 2 and "--format" in bad.output


def test_sim_human_hides_what_it_is_asked_to(tmp_path: Path) -> None:
    from dominfer.ingest import read_log

    counts = []
    for extra in ([], ["--hide-carried", "1"], ["--hide-resting", "2", "--hidden-resting", "1"]):
        out = tmp_path / f"h{len(counts)}.mcap"
        args = ["sim", "human", "-t", "stacking", "-n", "2", "--drop", "0", "--out", str(out)]
        result = runner.invoke(app, [*args, *extra])
        assert result.exit_code == 0, result.output
        counts.append(read_log(out).poses.height)
    assert counts[0] > counts[1] and counts[0] > counts[2]
    bad = runner.invoke(app, ["sim", "human", "-t", "stacking", "--hide-carried", "2", "-o", "x"])
    assert bad.exit_code == 2
