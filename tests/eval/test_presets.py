"""The evaluation commands end to end: the quick preset of ``eval success`` as it ships, and the
other two experiments narrowed to what a test can afford (their quick presets take minutes)."""

from __future__ import annotations

from pathlib import Path

import pytest
from typer.testing import CliRunner

from dominfer.cli.main import app
from dominfer.eval.experiments import experiment_jobs, preset
from dominfer.eval.results import read_results

runner = CliRunner()


@pytest.mark.slow
def test_the_three_experiments_run_end_to_end(tmp_path: Path) -> None:
    out = tmp_path / "eval"
    result = runner.invoke(app, ["eval", "success", "--preset", "quick", "-o", str(out)])
    assert result.exit_code == 0, result.output
    table = read_results(out)
    expected = {c.key for c in experiment_jobs(preset("quick", "success"), out).cases}
    rows = table.filter(table["experiment"] == "success")
    assert len(rows) == len(expected) == 28
    assert rows["success"].mean() >= 0.9, rows.filter(~rows["success"]).select("task", "detail")
    args = ["eval", "search-cost", "-t", "stacking", "-m", "ours", "-m", "rib", "--rib-seed", "0"]
    result = runner.invoke(app, [*args, "-o", str(out)])
    assert result.exit_code == 0, result.output
    args = ["eval", "validation-size", "-t", "stacking", "--size", "1", "--size", "2", "-n", "3"]
    result = runner.invoke(app, [*args, "--problems", "1", "-o", str(out)])
    assert result.exit_code == 0, result.output
    table = read_results(out)
    costs = table.filter(table["experiment"] == "search-cost")
    assert sorted(costs["method"].to_list()) == ["ours", "rib"]
    ours = costs.filter(costs["method"] == "ours").row(0, named=True)
    assert ours["success"] and ours["candidates"] > 0 and ours["requested"] >= ours["queries"] > 0
    sizes = table.filter(table["experiment"] == "validation-size")
    assert sorted(sizes["validation"].to_list()) == [1, 2]
    figures = out / "figures"
    for name in ("success", "search_cost", "validation_size"):
        for suffix in (".png", ".svg"):
            assert (figures / f"{name}{suffix}").stat().st_size > 1000, name
    assert "## Search cost" in (figures / "summary.md").read_text()
