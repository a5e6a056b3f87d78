from __future__ import annotations

import time
from pathlib import Path

import pytest
from typer.testing import CliRunner

from dominfer.cli.main import app
from dominfer.rollout.demonstrator import record_demo
from dominfer.viz.recording_ids import recording_ids

runner = CliRunner()


@pytest.fixture(scope="module")
def demo(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("viz_demo") / "stacking.mcap"
    record_demo("stacking", 2, 0, path)
    return path


@pytest.fixture(scope="module")
def report(demo: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("viz_infer")
    args = ["infer", str(demo), "--prior", "oracle", "-k", "1", "-n", "2", "-o", str(out)]
    result = runner.invoke(app, args)
    assert result.exit_code == 0, result.output
    return out / "report.json"


def _recordings(path: Path) -> list[tuple[str, str]]:
    from rerun.chunk import RrdReader

    return [(r.application_id, r.recording_id) for r in RrdReader(path).recordings()]


def _entities(path: Path) -> set[str]:
    from rerun.chunk import RrdReader

    return {c.entity_path.replace("\\", "") for c in RrdReader(path).stream()}


def test_viz_writes_a_log_recording(demo: Path, tmp_path: Path) -> None:
    out = tmp_path / "log.rrd"
    result = runner.invoke(app, ["viz", str(demo), "--out", str(out)])
    assert result.exit_code == 0, result.output
    ids = recording_ids(demo)
    assert f"recording id {ids.recording_id}" in result.output
    assert "changing atoms" in result.output and "2 action segments" in result.output
    assert "robot panda, 9 joints moved" in result.output
    assert _recordings(out) == [(ids.application_id, ids.recording_id)]
    assert {"/world/block0", "/world/gripper", "/action_segments"} <= _entities(out)


def test_viz_writes_an_inference_overlay_and_no_replay_changes_it(
    demo: Path, report: Path, tmp_path: Path
) -> None:
    out = tmp_path / "overlay.rrd"
    result = runner.invoke(app, ["viz", str(demo), "--inference", str(report), "-o", str(out)])
    assert result.exit_code == 0, result.output
    assert "1 validation plans replayed in simulation" in result.output
    assert _recordings(out) == [
        (recording_ids(demo).application_id, recording_ids(demo).recording_id)
    ]
    assert {"/inference/domain", "/validation/0/world/block0"} <= _entities(out)
    bare = tmp_path / "bare.rrd"
    args = ["viz", str(demo), "-i", str(report), "-o", str(bare), "--no-replay"]
    result = runner.invoke(app, args)
    assert result.exit_code == 0, result.output
    assert "0 validation plans replayed" in result.output
    assert "/validation/0/world/block0" not in _entities(bare)
    assert "/validation/0/problem" in _entities(bare)


def test_a_bad_report_fails_with_exit_1_and_keeps_the_old_file(demo: Path, tmp_path: Path) -> None:
    bad = tmp_path / "report.json"
    bad.write_text('{"schema": ')
    out = tmp_path / "overlay.rrd"
    out.write_bytes(b"older")
    result = runner.invoke(app, ["viz", str(demo), "-i", str(bad), "-o", str(out)])
    assert result.exit_code == 1
    assert "error:" in result.output and "report.json: not JSON" in result.output
    assert out.read_bytes() == b"older"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["overlay.rrd", "report.json"]


def test_a_corrupt_log_fails_with_exit_1(demo: Path, tmp_path: Path) -> None:
    broken = tmp_path / "broken.mcap"
    broken.write_bytes(demo.read_bytes()[:200])
    result = runner.invoke(app, ["viz", str(broken), "-o", str(tmp_path / "x.rrd")])
    assert result.exit_code == 1
    assert "broken.mcap" in result.output
    assert not (tmp_path / "x.rrd").exists()


def test_a_urdf_whose_joints_are_not_the_logs_fails_naming_them(demo: Path, tmp_path: Path) -> None:
    urdf = tmp_path / "arm.urdf"
    urdf.write_text(
        '<robot name="arm"><link name="a"/><link name="b"/>'
        '<joint name="shoulder" type="continuous"><parent link="a"/><child link="b"/>'
        '<axis xyz="0 0 1"/></joint></robot>'
    )
    out = tmp_path / "x.rrd"
    result = runner.invoke(app, ["viz", str(demo), "-o", str(out), "--urdf", str(urdf)])
    assert result.exit_code == 1
    text = " ".join(result.output.split())
    assert "the URDF's moving joints: shoulder" in text
    assert "panda_joint1" in text and "panda_finger_joint2" in text
    assert not out.exists()


def test_usage_errors(demo: Path, tmp_path: Path) -> None:
    assert runner.invoke(app, ["viz", str(demo)]).exit_code == 2  # no --out
    wrong = runner.invoke(app, ["viz", str(demo), "-o", str(tmp_path / "x.txt")])
    assert wrong.exit_code == 2 and ".rrd" in wrong.output
    missing = runner.invoke(
        app, ["viz", str(tmp_path / "none.mcap"), "-o", str(tmp_path / "x.rrd")]
    )
    assert missing.exit_code == 2
    assert list(tmp_path.iterdir()) == []
    assert "message_log_time" in runner.invoke(app, ["viz", "--help"]).output


def test_spawn_opens_the_viewer_on_the_written_file(
    demo: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    # No display here: a stand-in viewer executable records what it was started with. The SDK's
    # own launcher honours RERUN_CLI_PATH the same way.
    seen = tmp_path / "viewer-args.txt"
    viewer = tmp_path / "viewer.sh"
    viewer.write_text(f'#!/bin/sh\necho "$@" > {seen}\n')
    viewer.chmod(0o755)
    monkeypatch.setenv("RERUN_CLI_PATH", str(viewer))
    out = tmp_path / "log.rrd"
    result = runner.invoke(app, ["viz", str(demo), "-o", str(out), "--spawn"])
    assert result.exit_code == 0, result.output
    assert "opened the Rerun viewer" in result.output
    for _ in range(100):
        if seen.exists() and seen.read_text().strip():
            break
        time.sleep(0.05)
    assert seen.read_text().split() == [str(out)]
    without = runner.invoke(app, ["viz", str(demo), "-o", str(tmp_path / "b.rrd")])
    assert without.exit_code == 0 and "opened the Rerun viewer" not in without.output
