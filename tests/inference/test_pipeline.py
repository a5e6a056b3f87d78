"""``infer``'s result on disk: domain.pddl and report.json land together or not at all."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import pytest

from dominfer.inference.pipeline import DOMAIN_FILE, REPORT_FILE, InferConfig, infer
from dominfer.inference.report import InferenceReport
from dominfer.logic.pddl_io import domain_to_pddl
from dominfer.logic.tasks import task
from dominfer.rollout.demonstrator import record_demo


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
