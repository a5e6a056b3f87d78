"""``infer``'s result on disk: domain.pddl and report.json land together or not at all; with
``invent``, a left-out predicate comes back, and with the whole vocabulary nothing changes."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import pytest

from dominfer.inference.invented_plugin import PLUGIN_FILE
from dominfer.inference.pipeline import DOMAIN_FILE, REPORT_FILE, InferConfig, infer
from dominfer.inference.report import InferenceReport
from dominfer.inference.validation import sample_validation
from dominfer.logic.pddl_io import domain_to_pddl
from dominfer.logic.plugin_loading import load_plugins
from dominfer.logic.registry import registry
from dominfer.logic.tasks import task
from dominfer.rollout.demonstrator import record_demo

from .conftest import solved_scene, without


def test_a_failed_write_leaves_the_previous_pair_whole(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    demo = record_demo("stacking", 2, 0, tmp_path / "demo.mcap")
    result = infer([demo.path], InferConfig(prior="oracle", validation=1, objects=(2,), probes=0))
    out = tmp_path / "out"
    domain, report = result.write(out)
    assert (domain, report) == (out / DOMAIN_FILE, out / REPORT_FILE)
    assert InferenceReport.read(report) == result.report
    before = {p.name: p.read_bytes() for p in out.iterdir()}

    # another domain whose report cannot be written: neither file of the pair changes
    other = replace(result, search=replace(result.search, domain=task("hanoi").reference_domain()))
    assert domain_to_pddl(other.domain) != domain.read_text()

    def broken(self: InferenceReport) -> str:  # a fake report writer, for this test only
        raise OSError("disk full")

    monkeypatch.setattr(InferenceReport, "to_json", broken)
    with pytest.raises(OSError, match="disk full"):
        other.write(out)
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before


def test_with_the_whole_vocabulary_invent_changes_nothing(demo_logs: dict[str, Path]) -> None:
    config = InferConfig(prior="oracle", validation=1, objects=(2,), probes=0)
    off = infer([demo_logs["stacking"]], config)
    on = infer([demo_logs["stacking"]], replace(config, invent=True))
    assert on.invention.gaps == () and on.invention.candidates == ()
    assert (on.search.omega, on.domain) == (off.search.omega, off.domain)
    value = json.loads(on.report.to_json())
    assert not {"gaps", "invented", "invented_plugin", "search_gap"} & value.keys()


def test_without_invent_a_missing_predicate_is_reported(demo_logs: dict[str, Path]) -> None:
    vocab = without("on")
    config = InferConfig(prior="uniform", validation=1, objects=(2,), probes=0)
    result = infer([demo_logs["stacking"]], config, vocabulary=vocab)
    assert not result.success
    report = result.report
    assert [g.kind for g in report.gaps] == ["unplaced", "unplaced"]
    assert report.invented == () and not report.invented_plugin
    assert report.search_gap["unstated_goal_predicates"] == ["on"]
    assert any("outside D" in r for r in report.search_gap["reasons"])
    assert InferenceReport.from_json(report.to_json()) == report


@pytest.mark.usefixtures("isolated_registry")
def test_invent_finds_a_left_out_predicate_and_writes_it_as_a_plugin(
    demo_logs: dict[str, Path], tmp_path: Path
) -> None:
    vocab = without("on")
    problems = sample_validation("stacking", 2, (2, 3), seed=1000)
    scenes = tuple((p.name, solved_scene(p)) for p in problems)
    config = InferConfig(prior="uniform", invent=True, problems=problems, goal_scenes=scenes)
    result = infer([demo_logs["stacking"]], config, vocabulary=vocab)
    assert result.success
    best = result.invention.candidates[0]
    assert best.name in result.search.omega.predicates
    assert "on" not in result.domain.predicate_names
    report = result.report
    assert [c.kept for c in report.invented] == [c == best for c in result.invention.candidates]
    # the validation goals were read off the goal scenes with the invented predicate
    assert all(
        {a.predicate for a in v.problem.goal} == {best.name} for v in report.validation or ()
    )
    written = result.write(tmp_path / "out")
    assert [p.name for p in written] == [DOMAIN_FILE, REPORT_FILE, PLUGIN_FILE]
    assert InferenceReport.read(tmp_path / "out" / REPORT_FILE) == report
    (info,) = load_plugins([tmp_path / "out" / PLUGIN_FILE])
    assert info.name == "invented_stacking"
    assert best.name in registry().predicates and best.name in registry().rests_on
