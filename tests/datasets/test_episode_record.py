"""``record.json``, a worker's episode: both kinds round-trip, and a record written before the
format field (a build interrupted by an older dominfer) still reads."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from dominfer.datasets.episode_record import (
    RECORD,
    RECORD_FORMAT,
    EpisodeRecord,
    EpisodeRows,
)
from dominfer.errors import DatasetError

ROWS = EpisodeRows(
    {"episode_id": "stacking-2-0", "task": "stacking", "num_frames": 41, "start_ns": None},
    ({"step": 0, "action": "pick", "arguments": ["a"], "confidence": 1.0},),
    {"problem_id": "stacking-2-0", "sizes": [[0.05, 0.05, 0.05]], "problem_json": "{}"},
    {"problem_id": "stacking-2-0", "y_p": [1, 0], "tamp_checks": 3, "time_s": 0.125},
)
DONE = EpisodeRecord("labelled", 3, ROWS, has_log=True)
FAILED = EpisodeRecord.failure(4, "junk.mcap", None, "not an MCAP file")


@pytest.mark.parametrize("record", [DONE, FAILED], ids=["labelled", "failed"])
def test_both_kinds_round_trip(record: EpisodeRecord, tmp_path: Path) -> None:
    assert EpisodeRecord.from_json(record.to_json()) == record
    record.write(tmp_path)
    assert EpisodeRecord.read(tmp_path) == record
    assert json.loads((tmp_path / RECORD).read_text())["format"] == RECORD_FORMAT
    assert record.failed == (record.rows is None)


def test_a_record_without_the_format_field_reads_as_version_1(tmp_path: Path) -> None:
    old = json.loads(DONE.to_json())
    del old["format"]
    (tmp_path / RECORD).write_text(json.dumps(old, indent=1))
    assert EpisodeRecord.read(tmp_path) == DONE
    failed = {"status": "failed", "index": 4, "origin": "junk.mcap", "sha256": None,
              "error": "not an MCAP file"}  # fmt: skip
    assert EpisodeRecord.from_json(json.dumps(failed)) == FAILED


def test_bad_records_are_refused(tmp_path: Path) -> None:
    with pytest.raises(DatasetError, match="a record has rows unless it failed"):
        EpisodeRecord("labelled", 0)
    with pytest.raises(DatasetError, match="a record has rows unless it failed"):
        EpisodeRecord("failed", 0, ROWS)
    newer = {**json.loads(FAILED.to_json()), "format": "dominfer.episode-record/2"}
    with pytest.raises(DatasetError, match="unknown episode record format"):
        EpisodeRecord.from_json(json.dumps(newer), tmp_path / RECORD)
    with pytest.raises(DatasetError, match="missing key 'label'"):
        EpisodeRecord.from_json(json.dumps({k: v for k, v in json.loads(DONE.to_json()).items()
                                            if k != "label"}))  # fmt: skip
    with pytest.raises(DatasetError, match="cannot read the episode record"):
        EpisodeRecord.read(tmp_path / "nowhere")
