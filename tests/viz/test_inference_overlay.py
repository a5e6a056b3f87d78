from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from dominfer.errors import VizError
from dominfer.inference.report import GapRecord, InferenceReport, InventedRecord, ValidationRecord
from dominfer.ingest import IngestResult
from dominfer.logic.action import GroundAction
from dominfer.logic.tasks import sample_problem, task
from dominfer.logic.vocabulary import Vocabulary
from dominfer.planning import PlannerConfig, PlanStatus, solve
from dominfer.planning.execute import Reason
from dominfer.rollout.demonstrator import record_demo
from dominfer.viz.blueprint import (
    DOMAIN_DOCUMENT,
    SCORES_CHART,
    SEARCH_LOG,
    SEARCH_TIMELINE,
    validation_root,
    validation_timeline,
)
from dominfer.viz.inference_overlay import GAPS_LOG, OverlaySummary, read_report, summary_markdown
from dominfer.viz.log_recording import LOG_TIMELINE, object_entity
from dominfer.viz.recording import LogRecording, VizConfig, write_overlay
from dominfer.viz.recording_ids import recording_ids
from dominfer.viz.rerun_tool import convert_mcap, merge_rrds, verify_rrds

from .conftest import Rrd, read_rrd


@pytest.fixture(scope="module")
def overlay(
    stacking_log: Path, report_path: Path, tmp_path_factory: pytest.TempPathFactory
) -> tuple[OverlaySummary, Rrd]:
    out = tmp_path_factory.mktemp("overlay") / "overlay.rrd"
    summary = write_overlay(stacking_log, report_path, out)
    return summary, read_rrd(out)


def test_the_overlay_carries_the_logs_ids(
    overlay: tuple[OverlaySummary, Rrd], stacking_log: Path
) -> None:
    _, rrd = overlay
    ids = recording_ids(stacking_log)
    assert [(r.application_id, r.recording_id) for r in rrd.recordings] == [
        (ids.application_id, ids.recording_id)
    ]
    assert len(rrd.blueprints) == 1


def test_the_domain_scores_and_search_trace(
    overlay: tuple[OverlaySummary, Rrd], report_path: Path
) -> None:
    summary, rrd = overlay
    report = json.loads(report_path.read_text())
    [text] = rrd.column(DOMAIN_DOCUMENT, "TextDocument:text", static=True)
    assert text == [report["domain_pddl"]]
    assert "(define (domain" in text[0]
    [[tensor]] = rrd.column(SCORES_CHART, "BarChart:values", static=True)
    assert tensor["shape"] == [len(report["scores"])] == [summary.elements]
    np.testing.assert_allclose(tensor["buffer"], sorted(report["scores"].values(), reverse=True))
    candidates = report["candidates"]
    assert rrd.times(SEARCH_LOG, SEARCH_TIMELINE) == [c["index"] for c in candidates]
    lines = [t[0] for t in rrd.column(SEARCH_LOG, "TextLog:text")]
    for line, candidate in zip(lines, candidates, strict=True):
        assert candidate["change"] in line and f"[{candidate['phase']}]" in line
    solved = [v[0] for v in rrd.column("/inference/search/series/solved", "Scalars:scalars")]
    assert solved == [float(c["solved"]) for c in candidates]


def test_validation_plans_are_replayed_on_their_own_timelines(
    overlay: tuple[OverlaySummary, Rrd], report_path: Path
) -> None:
    summary, rrd = overlay
    runs = read_report(report_path).validation
    assert runs and summary.replays == len(runs)
    assert summary.notes == ()
    for i, run in enumerate(runs):
        root = f"{validation_root(i)}/world"
        for obj in run.problem.objects:
            times = rrd.times(object_entity(obj.name, root), validation_timeline(i))
            assert len(times) > 10 and times == sorted(times)
        plan = [t[0] for t in rrd.column(f"{validation_root(i)}/plan", "TextLog:text")]
        assert [p.split(": ", 1)[1] for p in plan] == [str(s) for s in run.plan]
        [doc] = rrd.column(f"{validation_root(i)}/problem", "TextDocument:text", static=True)
        assert "goal reached in the replay: **yes**" in doc[0]
        # The stacked block ends on top of the other one.
        top, bottom = run.plan[-1].objects
        z_top = rrd.column(object_entity(top, root), "Transform3D:translation")[-1][0][2]
        z_bottom = rrd.column(object_entity(bottom, root), "Transform3D:translation")[-1][0][2]
        assert z_top > z_bottom + 0.03


def test_the_overlay_merges_with_the_logs_recording_into_one(
    overlay: tuple[OverlaySummary, Rrd], log_recording: LogRecording, tmp_path: Path
) -> None:
    _, rrd = overlay
    imported = convert_mcap(
        log_recording.ingested.log.source, tmp_path / "import.rrd", log_recording.ids
    )
    merged = read_rrd(merge_rrds([imported, log_recording.path, rrd.path], tmp_path / "merged.rrd"))
    assert [(r.application_id, r.recording_id) for r in merged.recordings] == [
        (log_recording.ids.application_id, log_recording.ids.recording_id)
    ]
    assert {DOMAIN_DOCUMENT, "/tf", object_entity("block0"), "/action_segments"} <= merged.entities
    assert "/validation/0/world/block0" in merged.entities
    verify_rrds([rrd.path, merged.path])


def _report_with(report_path: Path, tmp_path: Path, **changes: Any) -> Path:
    data = json.loads(report_path.read_text())
    for key, value in changes.items():
        if value is None:
            data.pop(key, None)
        else:
            data[key] = value
    path = tmp_path / "report.json"
    path.write_text(json.dumps(data))
    return path


def test_an_older_report_without_validation_skips_the_replays(
    stacking_log: Path, report_path: Path, tmp_path: Path
) -> None:
    old = _report_with(report_path, tmp_path, validation=None)
    summary = write_overlay(stacking_log, old, tmp_path / "old.rrd")
    assert summary.replays == 0
    assert "no 'validation' field" in summary.notes[0]
    rrd = read_rrd(tmp_path / "old.rrd")
    assert DOMAIN_DOCUMENT in rrd.entities
    assert not any(e.startswith("/validation") for e in rrd.entities)


def test_hand_written_validation_entries_and_a_plan_that_fails(
    stacking_log: Path, report_path: Path, tmp_path: Path
) -> None:
    problem = sample_problem("stacking", 2, 55)
    domain = task("stacking").reference_domain()
    found = solve(domain, problem.problem(domain, Vocabulary.default()), PlannerConfig())
    assert found.status is PlanStatus.SOLVED and found.plan is not None
    good = ValidationRecord("ref", problem, True, tuple(found.plan), Reason.SOLVED)
    a, b = (o.name for o in problem.movables)
    bad = ValidationRecord("bad", problem, False, (GroundAction("stack", (a, b)),))  # not holding a
    written = replace(InferenceReport.read(report_path), validation=(good, bad))
    path = tmp_path / "hand.json"
    path.write_text(written.to_json())
    assert InferenceReport.read(path) == written  # the report round-trips through its JSON
    summary = write_overlay(stacking_log, path, tmp_path / "o.rrd")
    assert summary.replays == 2
    assert summary.notes == (f"validation 1 (bad): stack({a},{b}) failed in replay",)
    rrd = read_rrd(tmp_path / "o.rrd")
    [doc] = rrd.column(f"{validation_root(0)}/problem", "TextDocument:text", static=True)
    assert "goal reached in the replay: **yes**" in doc[0]
    [levels] = [rrd.column(f"{validation_root(1)}/plan", "TextLog:level")]
    assert levels == [["ERROR"]]
    no_replay = write_overlay(stacking_log, path, tmp_path / "n.rrd", VizConfig(replay=False))
    assert no_replay.replays == 0
    assert f"{validation_root(0)}/world/{a}" not in read_rrd(tmp_path / "n.rrd").entities


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("{not json", r"not JSON \(line 1, column 2"),
        ("[1, 2]", "expected a JSON object"),
        ('{"format": "x"}', "not an inference report: missing domain_pddl"),
    ],
)
def test_reports_that_do_not_parse(
    text: str, message: str, stacking_log: Path, tmp_path: Path
) -> None:
    path = tmp_path / "report.json"
    path.write_text(text)
    out = tmp_path / "o.rrd"
    with pytest.raises(VizError, match=message):
        write_overlay(stacking_log, path, out)
    assert not out.exists()


def test_bad_fields_are_named(report_path: Path, tmp_path: Path) -> None:
    with pytest.raises(VizError, match=r"is not 'dominfer\.inference-report/2'"):
        read_report(_report_with(report_path, tmp_path, format="dominfer.inference-report/1"))
    with pytest.raises(VizError, match=r"validation\[0\]: missing key\(s\) plan"):
        read_report(
            _report_with(
                report_path, tmp_path, validation=[{"name": "x", "problem": {}, "success": True}]
            )
        )
    data = json.loads(report_path.read_text())
    entry = dict(data["validation"][0], plan=["stack(a"])
    with pytest.raises(VizError, match=r"validation\[0\]\.plan\[0\]: cannot read plan step"):
        read_report(_report_with(report_path, tmp_path, validation=[entry]))
    entry = dict(data["validation"][0], problem={"objects": [], "goal": []})
    with pytest.raises(VizError, match="the problem has no goal"):
        read_report(_report_with(report_path, tmp_path, validation=[entry]))
    with pytest.raises(VizError, match="cannot read the inference report"):
        read_report(tmp_path / "missing.json")


def test_an_overlay_on_a_log_the_report_did_not_come_from_says_so(
    report_path: Path, tmp_path: Path
) -> None:
    other = tmp_path / "other.mcap"
    record_demo("stacking", 2, 1, other)
    summary = write_overlay(other, report_path, tmp_path / "o.rrd", VizConfig(replay=False))
    assert summary.notes[-1].startswith("other.mcap is not among the demos")
    [store] = read_rrd(tmp_path / "o.rrd").recordings
    assert store.recording_id == recording_ids(other).recording_id  # the ids of the log given


def test_the_steps_no_predicate_explains_are_warnings_on_the_logs_clock(
    stacking_log: Path, report_path: Path, ingested: IngestResult, tmp_path: Path
) -> None:
    step = ingested.trajectory.steps[1]
    gap = GapRecord(
        ingested.trajectory.source,
        1,
        str(step.action),
        "unplaced",
        step.action.objects,
        "block1 moved and rest(s) nowhere the vocabulary can say",
        step.start_ns,
        step.end_ns,
    )
    other = replace(gap, demo="another.mcap", step=0)
    invented = InventedRecord(
        "gap_le_1cm", (("o", "movable"),), "o's bottom …", ("stack",), 1.0, 0.9, True
    )
    report = replace(read_report(report_path), gaps=(gap, other), invented=(invented,))
    path = tmp_path / "report.json"
    path.write_text(report.to_json())
    write_overlay(stacking_log, path, tmp_path / "gaps.rrd", VizConfig(replay=False))
    rrd = read_rrd(tmp_path / "gaps.rrd")
    assert rrd.times(GAPS_LOG, LOG_TIMELINE) == [step.start_ns]  # only this log's gaps
    (line,) = [t[0] for t in rrd.column(GAPS_LOG, "TextLog:text")]
    assert str(step.action) in line and "nowhere" in line
    summary = summary_markdown(report)
    assert "## Gaps: 2 step(s)" in summary and "`gap_le_1cm` (kept, u=0.90)" in summary
