from __future__ import annotations

import json
import re
from pathlib import Path

import pytest
from typer.testing import CliRunner

from dominfer.cli.main import app
from dominfer.datasets.build import GenerateConfig, generate
from dominfer.logic.vocabulary import Vocabulary
from dominfer.models.checkpoint import CONFIG, WEIGHTS
from dominfer.models.trained import load_estimator

runner = CliRunner()


@pytest.fixture(scope="module")
def root(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A small generated dataset: demos recorded, ingested and labelled in simulation."""
    folder = tmp_path_factory.mktemp("datasets")
    generate(folder, "tiny", GenerateConfig(("stacking", "painting"), per_task=5, objects=(2, 3)))
    return folder


def test_train_estimator_writes_a_model_of_the_dataset(root: Path, tmp_path: Path) -> None:
    out = tmp_path / "model"
    args = ["train", "estimator", "--dataset", "tiny@1.0.0", "--root", str(root)]
    result = runner.invoke(app, [*args, "--out", str(out), "--epochs", "4", "--threads", "1"])
    assert result.exit_code == 0, result.output
    assert sorted(p.name for p in out.iterdir()) == sorted([CONFIG, WEIGHTS])
    card = json.loads((out / CONFIG).read_text())
    assert card["dataset"]["name"] == "tiny" and card["dataset"]["version"] == "1.0.0"
    assert len(card["dataset"]["fingerprint"]) == 64
    assert card["training"]["train_tasks"] == ["painting", "stacking"]
    assert card["training"]["epochs_run"] <= 4
    assert card["kind"] == "gat-elements"  # the default: scores any vocabulary
    assert "Brier" in result.output and "wrote" in result.output
    load_estimator(out, Vocabulary.default())  # loads for the vocabulary that labelled it


def test_a_held_out_task_is_not_trained_on(root: Path, tmp_path: Path) -> None:
    out = tmp_path / "model"
    args = ["train", "estimator", "-d", "tiny", "--root", str(root), "-o", str(out)]
    result = runner.invoke(app, [*args, "--epochs", "2", "--holdout-task", "painting"])
    assert result.exit_code == 0, result.output
    card = json.loads((out / CONFIG).read_text())
    assert card["training"]["train_tasks"] == ["stacking"]
    assert card["training"]["holdout_tasks"] == ["painting"]


def test_the_paper_s_estimator_is_a_kind_away(root: Path, tmp_path: Path) -> None:
    out = tmp_path / "model"
    args = ["train", "estimator", "-d", "tiny", "--root", str(root), "-o", str(out)]
    result = runner.invoke(app, [*args, "--epochs", "2", "--kind", "paper"])
    assert result.exit_code == 0, result.output
    card = json.loads((out / CONFIG).read_text())
    assert card["kind"] == "gat-relevance" and card["spec"]["config"]["kind"] == "paper"
    assert load_estimator(out, Vocabulary.default()).form == "layout"
    result = runner.invoke(app, [*args, "--kind", "transformer"])
    assert result.exit_code == 2 and "choose elements or paper" in result.output


def test_bad_names_fail_with_a_message(root: Path, tmp_path: Path) -> None:
    args = ["train", "estimator", "-d", "tiny", "--root", str(root), "-o", str(tmp_path / "m")]
    result = runner.invoke(app, [*args, "--holdout-task", "juggling"])
    assert result.exit_code == 1
    assert "unknown task 'juggling'" in result.output and "stacking" in result.output
    result = runner.invoke(
        app, ["train", "estimator", "-d", "nothing", "--root", str(root), "-o", str(tmp_path / "m")]
    )
    assert result.exit_code == 1 and "error:" in result.output
    assert not (tmp_path / "m").exists()


def test_a_tiny_training_set_is_warned_about_and_the_figures_explained(
    root: Path, tmp_path: Path
) -> None:
    from dominfer.cli.train import too_few

    args = ["train", "estimator", "-d", "tiny", "--root", str(root), "--epochs", "2"]
    result = runner.invoke(app, [*args, "-o", str(tmp_path / "a")])
    assert result.exit_code == 0, result.output
    said = " ".join(result.output.split())
    assert re.search(r"warning: \d problem\(s\) trained on, \d validated on: too few", said)
    assert "T is the temperature" in said and "0.25 a coin toss" in said and "AP is" in said
    assert too_few(270, 54) is None and too_few(270, 9) and too_few(49, 54)
