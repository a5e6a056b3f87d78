from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from dominfer.errors import VizError
from dominfer.log_format import SceneInfo, SceneObject
from dominfer.sim.recorder import McapRecorder
from dominfer.viz.recording_ids import (
    DEFAULT_APPLICATION_ID,
    RecordingIds,
    file_sha256,
    recording_ids,
)


def _log(path: Path, **ids: str) -> Path:
    scene = SceneInfo((SceneObject("a", "block", (0.04, 0.04, 0.04)),), task="stacking", seed=0)
    with McapRecorder(path, scene, **ids) as rec:  # type: ignore[arg-type]
        for k in range(3):
            rec.write_poses(k * 10**8, {"a": ((0.5, 0.0, 0.02), (0.0, 0.0, 0.0, 1.0))})
    return path


def test_ids_come_from_the_logs_recording_metadata(tmp_path: Path) -> None:
    log = _log(tmp_path / "a.mcap", application_id="lab", recording_id="rec-1")
    assert recording_ids(log) == RecordingIds("lab", "rec-1")


def test_without_a_recording_id_the_id_is_the_files_hash(tmp_path: Path) -> None:
    log = _log(tmp_path / "a.mcap")
    ids = recording_ids(log)
    assert ids.application_id == DEFAULT_APPLICATION_ID
    assert ids.recording_id == "mcap-" + file_sha256(log)[:32]
    copy = tmp_path / "copy.mcap"
    shutil.copy(log, copy)
    assert recording_ids(copy) == ids  # the same bytes under another name: the same recording
    other = tmp_path / "other.mcap"
    other.write_bytes(log.read_bytes()[:-1] + b"\0")
    assert recording_ids(other).recording_id != ids.recording_id


def test_a_log_cut_short_still_gets_ids(tmp_path: Path) -> None:
    log = _log(tmp_path / "a.mcap", recording_id="rec-2")
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(log.read_bytes()[:-40])  # no footer, no summary
    ids = recording_ids(cut)
    assert ids.recording_id == "rec-2"  # read from the records, without the summary


def test_convert_arguments_and_bad_input(tmp_path: Path) -> None:
    assert RecordingIds("a", "b").convert_args() == [
        "--application-id",
        "a",
        "--recording-id",
        "b",
    ]
    with pytest.raises(VizError, match="recording_id"):
        RecordingIds("a", " ")
    with pytest.raises(VizError, match=r"nope\.mcap: no such log"):
        recording_ids(tmp_path / "nope.mcap")


def test_a_log_in_another_container_is_named_by_its_files(tmp_path: Path) -> None:
    bag = tmp_path / "a.bag"
    bag.write_bytes(b"#ROSBAG V2.0\n" + bytes(range(200)))
    ids = recording_ids(bag)
    assert ids.application_id == "dominfer" and ids.recording_id.startswith("log-")
    folder = tmp_path / "rosbag2"
    folder.mkdir()
    (folder / "metadata.yaml").write_text("rosbag2_bagfile_information: {}\n")
    (folder / "x_0.db3").write_bytes(b"SQLite format 3\x00" + bytes(100))
    first = recording_ids(folder)
    assert first.recording_id.startswith("log-") and first == recording_ids(folder)
    (folder / "x_0.db3").write_bytes(b"SQLite format 3\x00" + bytes(101))
    assert recording_ids(folder) != first
    (tmp_path / "empty").mkdir()
    with pytest.raises(VizError, match="the log folder is empty"):
        recording_ids(tmp_path / "empty")
