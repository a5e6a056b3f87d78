from __future__ import annotations

import json
from pathlib import Path

import pytest
from typer.testing import CliRunner

from dominfer.cli.main import app
from dominfer.inference.report import REPORT_FORMAT, InferenceReport
from dominfer.inference.search import Phase
from dominfer.logic.pddl_io import read_domain
from dominfer.logic.task_problem import TaskProblem, write_task_problem
from dominfer.logic.tasks import sample_problem
from dominfer.rollout.demonstrator import record_demo

runner = CliRunner()


@pytest.fixture(scope="module")
def demo(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("demo") / "stacking.mcap"
    record_demo("stacking", 3, 0, path)
    return path


def test_infer_writes_a_domain_and_a_report(demo: Path, tmp_path: Path) -> None:
    args = ["infer", str(demo), "--prior", "oracle", "-k", "2", "--out", str(tmp_path)]
    result = runner.invoke(app, args)
    assert result.exit_code == 0, result.output
    domain = read_domain(tmp_path / "domain.pddl")
    assert {"pick", "stack"} <= domain.action_names
    report = json.loads((tmp_path / "report.json").read_text())
    assert report["format"] == REPORT_FORMAT
    typed = InferenceReport.read(tmp_path / "report.json")
    assert InferenceReport.from_json(typed.to_json()) == typed  # the owner type round-trips
    assert typed.candidates[0].phase is Phase.START
    assert report["task"] == "stacking"  # read from the demo's scene metadata
    assert report["success"] is True
    assert report["omega_top"][0] == "action:pick"
    assert report["candidates"][0]["phase"] == "start"
    assert report["totals"]["queries"] == sum(c["queries"] for c in report["candidates"])
    assert report["evidence"]["stack"]["instances"] == 2
    assert sorted(report["omega"]) == sorted(
        [f"action:{a}" for a in domain.action_names]
        + [f"predicate:{p}" for p in domain.predicate_names]
    )


def test_infer_takes_problem_files(demo: Path, tmp_path: Path) -> None:
    problem = tmp_path / "p.json"
    write_task_problem(problem, sample_problem("stacking", 2, 77))
    out = tmp_path / "out"
    args = ["infer", str(demo), "--prior", "oracle", "--problem", str(problem), "-o", str(out)]
    result = runner.invoke(app, args)
    assert result.exit_code == 0, result.output
    report = json.loads((out / "report.json").read_text())
    assert report["validation_problems"] == ["stacking-2-77"]
    (entry,) = report["validation"]
    assert entry["success"] is True and entry["reason"] == "solved"
    # the problem is stated in full, so a viewer can rebuild and replay it
    again = TaskProblem.from_value(entry["problem"])
    assert again.goal == sample_problem("stacking", 2, 77).goal
    assert entry["plan"] and entry["plan"][0].startswith("pick(")


def test_infer_usage_errors(demo: Path, tmp_path: Path) -> None:
    bad = runner.invoke(app, ["infer", str(demo), "--search", "magic", "-o", str(tmp_path)])
    assert bad.exit_code == 2
    bad = runner.invoke(app, ["infer", str(demo), "--prior", "magic", "-o", str(tmp_path)])
    assert bad.exit_code == 2
    assert not (tmp_path / "report.json").exists()


def test_the_learning_rule_is_an_option(demo: Path, tmp_path: Path) -> None:
    base = ["infer", str(demo), "--prior", "oracle", "-k", "1", "--probes", "0"]
    kept = {}
    for rule in ("needed", "effects"):
        out = tmp_path / rule
        result = runner.invoke(app, [*base, "--negatives", rule, "-o", str(out)])
        assert result.exit_code == 0, result.output
        report = json.loads((out / "report.json").read_text())
        kept[rule] = sum(len(e["negative_preconditions"]) for e in report["evidence"].values())
    # "effects" negates every add effect (stack: not hand_empty); "needed" drops those the rest
    # of the precondition rules out (stack needs holding, and holding rules hand_empty out)
    assert kept["effects"] > kept["needed"]
    bad = runner.invoke(app, [*base, "--negatives", "magic", "-o", str(tmp_path / "x")])
    assert bad.exit_code == 1 and "unknown negative-precondition rule" in bad.output


def test_the_learned_prior_is_the_default(demo: Path, tmp_path: Path) -> None:
    result = runner.invoke(
        app, ["infer", str(demo), "-k", "1", "--probes", "0", "-o", str(tmp_path)]
    )
    assert result.exit_code == 0, result.output
    report = InferenceReport.read(tmp_path / "report.json")
    assert report.prior == "gat"
    assert report.model is not None and report.model["folder"] == "default"
    assert report.success


def test_infer_invents_a_left_out_predicate_from_a_goal_scene(demo: Path, tmp_path: Path) -> None:
    problem = tmp_path / "p.json"
    write_task_problem(problem, sample_problem("stacking", 2, 77))
    goal = record_demo("stacking", 2, 77, tmp_path / "goal.mcap").path  # ends in its goal scene
    # the shipped model scores the smaller vocabulary (its goal atoms of `on` are left out)
    base = ["infer", str(demo), "--without", "on", "--problem", str(problem)]
    lacking = runner.invoke(app, [*base, "-o", str(tmp_path / "plain")])
    assert lacking.exit_code == 1
    assert "gaps: 2 demo step(s) no predicate explains" in lacking.output
    assert "run with --invent" in lacking.output
    assert "the validation goals name predicates the vocabulary lacks: on" in lacking.output
    out = tmp_path / "invented"
    found = runner.invoke(app, [*base, "--invent", "--goal-scene", str(goal), "-o", str(out)])
    assert found.exit_code == 0, found.output
    assert "invented: gap_" in found.output and "[kept" in found.output
    report = InferenceReport.read(out / "report.json")
    kept = [c.name for c in report.invented if c.kept]
    assert kept and f"predicate:{kept[0]}" in report.omega
    assert f'"{kept[0]}"' in (out / "invented.py").read_text()


def test_infer_invention_usage_errors(demo: Path, tmp_path: Path) -> None:
    bad = runner.invoke(app, ["infer", str(demo), "--without", "magic", "-o", str(tmp_path)])
    assert bad.exit_code == 2 and "no predicate magic" in bad.output
    bad = runner.invoke(app, ["infer", str(demo), "--goal-scene", str(demo), "-o", str(tmp_path)])
    assert bad.exit_code == 2 and "1 goal scenes for 0 problems" in bad.output


def test_infer_says_which_model_and_which_problems_before_searching(
    demo: Path, tmp_path: Path
) -> None:
    args = ["infer", str(demo), "-k", "1", "--probes", "0", "-o", str(tmp_path / "out")]
    result = runner.invoke(app, args, terminal_width=200)
    assert result.exit_code == 0, result.output
    said = " ".join(result.output.split())
    assert "gat prior: the model shipped with dominfer, trained on basic-train@1.0.0" in said
    assert (
        "validation: 1 validation problem sampled by stacking's sampler in the simulator's "
        "setting" in said
    )
    assert "the demonstrations' scene differs" not in said  # a simulated demo: the same setup
    assert said.index("gat prior:") < said.index("validation:") < said.index("candidate")
    header = next(line for line in result.output.splitlines() if "method" in line)
    assert "queries requested" in header and "issued" in header and "cached" not in header


def test_a_bad_model_is_refused_before_the_demos_are_read(demo: Path, tmp_path: Path) -> None:
    missing = runner.invoke(
        app, ["infer", str(demo), "--model", str(tmp_path / "none"), "-o", str(tmp_path)]
    )
    assert missing.exit_code == 2 and "--model" in missing.output
    empty = tmp_path / "empty"
    empty.mkdir()
    result = runner.invoke(app, ["infer", str(demo), "--model", str(empty), "-o", str(tmp_path)])
    assert result.exit_code == 1
    assert "error:" in result.output and "actions (" not in result.output  # no demo read
    assert not (tmp_path / "report.json").exists()


def test_a_demo_without_actions_stops_infer_with_why(tmp_path: Path) -> None:
    from dominfer.rollout.human import record_human_demo

    still = record_human_demo("stacking", 2, 5, tmp_path / "still.mcap", still="initial")
    args = ["infer", str(still.path), "--prior", "uniform", "-o", str(tmp_path / "out")]
    result = runner.invoke(app, args)
    assert result.exit_code == 1
    said = " ".join(result.output.split())
    assert "no action found: nothing moved" in said and "searching" not in said
