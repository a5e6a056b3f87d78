"""Merging with Rerun's own MCAP import: one recording, checked by reading the merged file."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from dominfer.errors import VizError
from dominfer.viz.log_recording import object_entity
from dominfer.viz.recording import LogRecording, write_log_recording
from dominfer.viz.rerun_tool import convert_mcap, merge_rrds, rerun_executable, verify_rrds

from .conftest import REAL_HOME, read_rrd


def test_the_rerun_executable_is_the_sdks() -> None:
    path = rerun_executable()
    assert path.is_file() and os.access(path, os.X_OK)


def test_our_recording_merges_with_rerun_s_import_into_one_recording(
    log_recording: LogRecording, stacking_log: Path, tmp_path: Path
) -> None:
    imported = convert_mcap(stacking_log, tmp_path / "import.rrd", log_recording.ids)
    assert read_rrd(imported).recordings[0].recording_id == log_recording.ids.recording_id
    merged = merge_rrds([imported, log_recording.path], tmp_path / "merged.rrd")
    back = read_rrd(merged)
    assert [(r.application_id, r.recording_id) for r in back.recordings] == [
        (log_recording.ids.application_id, log_recording.ids.recording_id)
    ]
    # Rerun's /tf transforms and ours, on the same message_log_time timeline.
    assert {"/tf", "/actions", object_entity("block0"), "/action_segments"} <= back.entities
    ours = back.times(object_entity("block0"), "message_log_time")
    theirs = back.times("/tf", "message_log_time")
    assert set(ours) <= set(theirs)
    # The suite points Rerun's CLI at its own XDG folders (it may write analytics settings there;
    # under CI=true it wrote none): never the home folder, see conftest._home_untouched.
    config = Path(os.environ["XDG_CONFIG_HOME"])
    assert REAL_HOME not in config.parents


def test_with_import_writes_one_file_holding_both(stacking_log: Path, tmp_path: Path) -> None:
    made = write_log_recording(stacking_log, tmp_path / "both.rrd", with_import=True)
    back = read_rrd(made.path)
    assert len(back.recordings) == 1
    assert back.recordings[0].recording_id == made.ids.recording_id
    assert {"/tf", "/__mcap_metadata", object_entity("block1")} <= back.entities
    assert sorted(p.name for p in tmp_path.iterdir()) == ["both.rrd"]  # no temporary left


def test_tool_failures_are_viz_errors_and_write_nothing(
    log_recording: LogRecording, tmp_path: Path
) -> None:
    junk = tmp_path / "junk.mcap"
    junk.write_bytes(b"not an mcap file at all")
    out = tmp_path / "out.rrd"
    with pytest.raises(VizError, match=r"junk\.mcap: Rerun's MCAP import"):
        convert_mcap(junk, out, log_recording.ids)
    with pytest.raises(VizError, match="rrd merge"):
        merge_rrds([junk], out)
    assert not out.exists()
    with pytest.raises(VizError, match="nothing to merge"):
        merge_rrds([], out)


def test_rerun_verifies_our_recordings_and_rejects_a_cut_one(
    log_recording: LogRecording, tmp_path: Path
) -> None:
    verify_rrds([log_recording.path])
    cut = tmp_path / "cut.rrd"
    cut.write_bytes(log_recording.path.read_bytes()[:5000])
    with pytest.raises(VizError, match="rrd verify"):
        verify_rrds([cut])


def test_rerun_reads_dominfer_s_settings_as_analytics_off(monkeypatch: pytest.MonkeyPatch) -> None:
    import json
    import subprocess

    from dominfer.viz.rerun_tool import analytics_off

    monkeypatch.delenv("CI", raising=False)  # the CLI switches analytics off on CI by itself
    with analytics_off() as env:
        done = subprocess.run(
            [str(rerun_executable()), "analytics", "config"],
            capture_output=True,
            text=True,
            check=True,
            env={**os.environ, **env},
        )
    assert "failed to load analytics config" not in done.stderr  # else it writes its own, on
    assert json.loads(done.stdout)["analytics_enabled"] is False


def test_the_import_leaves_no_rerun_settings_in_the_user_s_folders(
    log_recording: LogRecording,
    stacking_log: Path,
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.delenv("CI", raising=False)
    config, data = tmp_path / "config", tmp_path / "data"
    monkeypatch.setenv("XDG_CONFIG_HOME", str(config))
    monkeypatch.setenv("XDG_DATA_HOME", str(data))
    imported = convert_mcap(stacking_log, tmp_path / "import.rrd", log_recording.ids)
    verify_rrds([imported])
    # left to itself the CLI writes config/rerun/analytics.json (analytics_enabled: true) and
    # queues events in data/rerun/analytics
    assert not config.exists() and not data.exists()
