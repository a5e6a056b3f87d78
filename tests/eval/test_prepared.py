"""``prepared.json``: each kind round-trips, and the files written before the format field (the
committed ``results/eval/prepared``) read and write back to the same keys and values."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from dominfer.errors import EvalError
from dominfer.eval.prepared import (
    PREPARED,
    PREPARED_FORMAT,
    InferenceSummary,
    PreparationRecord,
    TrainingSummary,
    is_prepared,
)

COMMITTED = Path(__file__).resolve().parents[2] / "results" / "eval" / "prepared"

RECORDS = [
    PreparationRecord(
        "ours-uniform", "stacking", time_s=12.5, omega=("predicate:on", "action:pick"),
        inference=InferenceSummary(True, 9, 40, 52, 11.25),
    ),
    PreparationRecord(
        "bc-logical", "washing", time_s=103.659,
        training=TrainingSummary("basic-train@1.0.0", 225, 1.0, 0.96, 300, 103.649),
    ),
    PreparationRecord("given", "stacking", omega=("action:pick",), source="inf/domain.pddl"),
    PreparationRecord("bc-hybrid", "stacking", error="bc-hybrid trains on a dataset", time_s=0.1),
]  # fmt: skip


@pytest.mark.parametrize("record", RECORDS, ids=lambda r: r.method)
def test_each_kind_round_trips(record: PreparationRecord, tmp_path: Path) -> None:
    assert PreparationRecord.from_json(record.to_json()) == record
    assert not is_prepared(tmp_path)
    record.write(tmp_path)
    assert is_prepared(tmp_path) and PreparationRecord.read(tmp_path) == record
    assert json.loads((tmp_path / PREPARED).read_text())["format"] == PREPARED_FORMAT


def test_the_committed_preparations_read_and_write_back_the_same_keys() -> None:
    files = sorted(COMMITTED.rglob(PREPARED))
    assert len(files) >= 70  # every method and task of the committed experiments
    kinds, versions = set(), set()
    for path in files:
        old = json.loads(path.read_text())
        versions.add(old.pop("format", None))  # None: written before the field, read as /1
        record = PreparationRecord.read(path.parent)
        assert record.method == old["method"] and record.task == old["task"]
        kinds.add("inference" if record.inference else "training" if record.training else "")
        written = json.loads(record.to_json())
        assert written.pop("format") == PREPARED_FORMAT
        assert written == old and list(written) == list(old), path  # same keys, same order
    assert kinds == {"inference", "training"}
    assert versions == {None, PREPARED_FORMAT}  # both kinds of file are committed


def test_bad_files_name_themselves(tmp_path: Path) -> None:
    (tmp_path / PREPARED).write_text('{"format": "dominfer.eval-prepared/9", "method": "x"}')
    with pytest.raises(EvalError, match=r"prepared\.json: format: unknown preparation format"):
        PreparationRecord.read(tmp_path)
    (tmp_path / PREPARED).write_text('{"method": "ours-gat", "task": "stacking"}')
    with pytest.raises(EvalError, match="missing key 'error'"):
        PreparationRecord.read(tmp_path)
    (tmp_path / PREPARED).write_text("[")
    with pytest.raises(EvalError, match="not JSON"):
        PreparationRecord.read(tmp_path)
    with pytest.raises(EvalError, match="cannot read the preparation"):
        PreparationRecord.read(tmp_path / "missing")
    with pytest.raises(EvalError, match="of one kind"):
        PreparationRecord("given", "stacking", source="d.pddl", training=RECORDS[1].training)
