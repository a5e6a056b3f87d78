from __future__ import annotations

import json
from pathlib import Path

import pytest
import torch
from typer.testing import CliRunner

from dominfer.cli.main import app
from dominfer.datasets.build import GenerateConfig, generate
from dominfer.logic.task_problem import write_task_problem
from dominfer.logic.tasks import sample_problem
from dominfer.logic.vocabulary import Vocabulary
from dominfer.models.bc import BCPolicy, Variant, save_policy
from dominfer.models.bc.features import GraphLayout

runner = CliRunner()


@pytest.fixture(scope="module")
def trained(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """``dominfer train bc`` on four two-object stacking demonstrations; the policy folder."""
    root = tmp_path_factory.mktemp("run-datasets")
    generate(root, "stack", GenerateConfig(("stacking",), per_task=4, objects=(2,)))
    out = root.parent / "policy"
    args = ["train", "bc", "--dataset", "stack", "--root", str(root), "--task", "stacking"]
    args += ["--variant", "logical", "--out", str(out), "--threads", "1"]
    result = runner.invoke(app, args)
    assert result.exit_code == 0, result.output
    assert "BC-logical stacking on stack@1.0.0: training accuracy 1.000" in result.output
    return out


@pytest.mark.slow
def test_train_then_run_solves_a_fresh_problem(trained: Path) -> None:
    config = json.loads((trained / "config.json").read_text())
    assert config["spec"]["task"] == "stacking" and config["spec"]["variant"] == "logical"
    assert config["training"]["train_accuracy"] == 1.0
    assert config["dataset"]["name"] == "stack" and len(config["dataset"]["fingerprint"]) == 64
    result = runner.invoke(
        app,
        ["run", "bc", str(trained), "-n", "2", "-s", "1000", "-k", "2", "--actions"],
        terminal_width=200,
    )
    assert result.exit_code == 0, result.output
    assert "2 of 2 solved" in result.output
    assert "stacking-2-1000: pick(" in result.output


@pytest.mark.slow
def test_a_problem_of_another_task_fails_with_a_clear_error(trained: Path, tmp_path: Path) -> None:
    problem = tmp_path / "washing.json"
    write_task_problem(problem, sample_problem("washing", 2, 0))
    result = runner.invoke(app, ["run", "bc", str(trained), "--problem", str(problem)])
    assert result.exit_code == 1
    assert "trained for task 'stacking'" in result.output


def test_a_run_that_fails_exits_1(tmp_path: Path) -> None:
    """An untrained policy with a one-step budget cannot stack two blocks."""
    vocabulary = Vocabulary.default()
    torch.manual_seed(0)
    policy = BCPolicy.create(GraphLayout.of(Variant.LOGICAL, vocabulary), vocabulary, "stacking")
    save_policy(policy, tmp_path / "m")
    result = runner.invoke(
        app, ["run", "bc", str(tmp_path / "m"), "--max-steps", "1"], terminal_width=200
    )
    assert result.exit_code == 1, result.output
    assert "0 of 1 solved" in result.output


def test_a_folder_without_a_policy_is_an_error(tmp_path: Path) -> None:
    result = runner.invoke(app, ["run", "bc", str(tmp_path)])
    assert result.exit_code == 1
    assert "no config.json" in result.output


def test_bad_options_are_usage_errors(tmp_path: Path) -> None:
    result = runner.invoke(app, ["run", "bc", str(tmp_path), "--fidelity", "exact"])
    assert result.exit_code == 2
    args = ["train", "bc", "-d", "x", "-t", "stacking", "--variant", "symbolic", "-o", "m"]
    result = runner.invoke(app, args)
    assert result.exit_code == 2
    assert "logical, continuous or hybrid" in result.output
