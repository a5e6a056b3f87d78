from __future__ import annotations

from pathlib import Path

import pytest
from typer.testing import CliRunner

from dominfer.cli.main import app
from dominfer.eval.results import read_results
from dominfer.logic.pddl_io import write_domain
from dominfer.logic.tasks import task

runner = CliRunner()


def test_eval_domain_solves_fresh_problems_and_report_redraws(tmp_path: Path) -> None:
    domain = tmp_path / "domain.pddl"
    write_domain(domain, task("stacking").reference_domain())
    out = tmp_path / "eval"
    args = ["eval", "domain", str(domain), "-t", "stacking", "-n", "2", "-n", "3"]
    result = runner.invoke(app, [*args, "--problems", "1", "-j", "1", "-o", str(out)])
    assert result.exit_code == 0, result.output
    assert "solved 2 of 2 fresh problems" in result.output
    table = read_results(out)
    assert table["objects"].to_list() == [2, 3] and table["success"].all()
    report = runner.invoke(app, ["eval", "report", str(out)])
    assert report.exit_code == 0, report.output
    assert (out / "figures" / "success.png").stat().st_size > 1000


def test_a_domain_without_the_goal_predicates_fails_every_problem(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    domain = tmp_path / "infer" / "small.pddl"
    domain.parent.mkdir()
    write_domain(domain, task("stacking").reference_domain().restrict({"holding"}, {"pick"}))
    elsewhere = tmp_path / "cwd"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)
    args = ["eval", "domain", str(domain), "-t", "stacking", "-n", "2", "--problems", "1"]
    result = runner.invoke(app, [*args, "-j", "1"])
    assert result.exit_code == 1
    assert "the goal needs predicates outside D" in result.output
    # without --out the results go beside the domain, not into ./out/eval
    assert read_results(tmp_path / "infer" / "eval")["success"].to_list() == [False]
    assert f"results in {tmp_path / 'infer' / 'eval'}" in " ".join(result.output.split())
    assert list(elsewhere.iterdir()) == []


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["success", "--method", "magic"], "unknown method 'magic'"),
        (["success", "--preset", "huge"], "no preset 'huge'"),
        (["success", "-n", "16"], "outside 2…15"),
        (["report", "missing"], "does not exist"),
    ],
)
def test_eval_usage_errors(args: list[str], message: str, tmp_path: Path) -> None:
    result = runner.invoke(app, ["eval", *args, "-o", str(tmp_path)] if args[0] != "report"
                           else ["eval", *args])  # fmt: skip
    assert result.exit_code != 0
    assert message in result.output
