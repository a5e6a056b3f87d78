"""The example plugin (examples/fruit_bowl) through every stage, with ``--plugin`` on each command.

Each command runs as a user runs it, in a process of its own: ``sim demo`` and ``sim human`` record
the plugin's task, ``ingest`` reads both and segments the human one, ``infer`` finds the domain with
all four searches, ``eval domain`` solves fresh problems with it, ``viz`` draws the plugin's
objects, and ``dataset generate``, ``train estimator``, ``train bc`` and ``eval success`` work on
the task. (Spawned workers load the plugin again: tests/logic/test_plugin_loading.py.)
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import polars as pl
import pytest

from tests.conftest import EXAMPLE_PLUGIN

PLUGIN = ("--plugin", str(EXAMPLE_PLUGIN))
# The smallest domain that solves the task: the plugin's predicate and action, and the grasp.
FRUIT_OMEGA = {
    "action:pick",
    "action:put_in_bowl",
    "predicate:hand_empty",
    "predicate:holding",
    "predicate:in_bowl",
}


def dominfer(*args: str | Path, ok: bool = True, folder: Path) -> subprocess.CompletedProcess[str]:
    """Run ``dominfer ARGS`` in a new process, with Rerun's settings in ``folder``."""
    env = {
        **os.environ,
        "XDG_CONFIG_HOME": str(folder / "xdg"),
        "XDG_DATA_HOME": str(folder / "xdg"),
        "DOMINFER_PLUGINS": "",
    }
    argv = [sys.executable, "-m", "dominfer.cli.main", *map(str, args)]
    proc = subprocess.run(argv, env=env, capture_output=True, text=True, timeout=600, cwd=folder)
    if ok:
        assert proc.returncode == 0, proc.stderr
    return proc


@pytest.fixture(scope="module")
def recorded(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A labelled sim demo (demo.mcap) and a human demo as a ROS 2 bag with its scene file
    (human/demo.mcap, human/demo.scene.yaml) of the plugin's task, three fruits each."""
    folder = tmp_path_factory.mktemp("fruit_bowl")
    dominfer("sim", "demo", "--task", "fruit_bowl", "-n", "3", "--seed", "1", "--out",
             "demo.mcap", *PLUGIN, folder=folder)  # fmt: skip
    dominfer("sim", "human", "--task", "fruit_bowl", "-n", "3", "--seed", "0", "--format",
             "ros2", "--out", "human/demo.mcap", *PLUGIN, folder=folder)  # fmt: skip
    return folder


def _steps(trajectory: Path) -> list[str]:
    return [s["action"] for s in json.loads(trajectory.read_text())["steps"]]


def test_without_the_plugin_a_log_of_its_task_says_which_plugin(recorded: Path) -> None:
    proc = dominfer("ingest", "--print", "demo.mcap", ok=False, folder=recorded)
    assert proc.returncode == 1
    assert "made with plugin(s) fruit_bowl 1.0.0, which is not loaded" in proc.stderr
    assert "--plugin" in proc.stderr


def test_ingest_reads_the_labelled_demo_and_segments_the_human_one(recorded: Path) -> None:
    dominfer("ingest", "demo.mcap", "--out", "ing", *PLUGIN, folder=recorded)
    dominfer("ingest", "human/demo.mcap", "--scene", "human/demo.scene.yaml", "--out", "ingh",
             *PLUGIN, folder=recorded)  # fmt: skip
    labelled = _steps(recorded / "ing" / "trajectory.json")
    segmented = _steps(recorded / "ingh" / "trajectory.json")
    assert [a.split("(")[0] for a in labelled] == ["pick", "put_in_bowl"] * 3
    assert [a.split("(")[0] for a in segmented] == ["pick", "put_in_bowl"] * 3
    assert all(a.startswith("put_in_bowl(fruit") for a in segmented[1::2])
    atoms = pl.read_parquet(recorded / "ingh" / "atoms.parquet")
    assert "in_bowl" in set(atoms["predicate"].to_list())


@pytest.mark.slow
def test_infer_finds_the_plugin_s_domain_and_it_solves_fresh_problems(recorded: Path) -> None:
    dominfer("infer", "demo.mcap", "--prior", "uniform", "--validation", "3", "--out", "inf",
             *PLUGIN, folder=recorded)  # fmt: skip
    report = json.loads((recorded / "inf" / "report.json").read_text())
    assert set(report["omega"]) == FRUIT_OMEGA and report["plugins"] == [["fruit_bowl", "1.0.0"]]
    # ten fresh problems, two of each size the task allows
    sizes = [arg for n in range(2, 7) for arg in ("-n", str(n))]
    dominfer("eval", "domain", "inf/domain.pddl", "-t", "fruit_bowl", *sizes, "--problems", "2",
             "--workers", "1", "-o", "evd", *PLUGIN, folder=recorded)  # fmt: skip
    rows = pl.read_parquet(recorded / "evd" / "results.parquet")
    assert rows.height == 10 and rows["success"].all(), rows.select("objects", "reason", "detail")
    # the human demo gives the same domain
    dominfer("infer", "human/demo.mcap", "--scene", "human/demo.scene.yaml", "--prior", "uniform",
             "--validation", "3", "--out", "infh", *PLUGIN, folder=recorded)  # fmt: skip
    human = json.loads((recorded / "infh" / "report.json").read_text())
    assert set(human["omega"]) == FRUIT_OMEGA


@pytest.mark.slow
@pytest.mark.parametrize("search", ["rib", "contraction", "hill-climbing"])
def test_the_other_searches_find_it_too(recorded: Path, search: str) -> None:
    dominfer("infer", "demo.mcap", "--prior", "uniform", "--search", search, "--validation", "1",
             "--out", f"inf-{search}", *PLUGIN, folder=recorded)  # fmt: skip
    report = json.loads((recorded / f"inf-{search}" / "report.json").read_text())
    assert report["method"] == search and set(report["omega"]) == FRUIT_OMEGA


def test_viz_draws_the_plugin_s_objects(recorded: Path) -> None:
    from tests.viz.conftest import read_rrd

    dominfer("viz", "demo.mcap", "--out", "demo.rrd", *PLUGIN, folder=recorded)
    rrd = read_rrd(recorded / "demo.rrd")
    assert {
        "/world/fruit0",
        "/world/fruit2",
        "/world/bowl_red",
        "/world/bowl_green",
    } <= rrd.entities
    sizes = rrd.column("/world/bowl_red", "Boxes3D:half_sizes")
    assert sizes and [round(v, 3) for v in sizes[0][0]] == [0.11, 0.11, 0.03]
    assert "/predicates/in_bowl/fruit0,bowl_red" in rrd.entities


@pytest.mark.slow
def test_a_dataset_an_estimator_a_policy_and_an_evaluation_of_the_plugin_s_task(
    tmp_path: Path,
) -> None:
    dominfer("dataset", "generate", "fb", "-t", "fruit_bowl", "--per-task", "3", "-n", "2",
             "--root", "ds", *PLUGIN, folder=tmp_path)  # fmt: skip
    manifest = json.loads((tmp_path / "ds" / "fb" / "1.0.0" / "manifest.json").read_text())
    assert manifest["plugins"] == [["fruit_bowl", "1.0.0"]]
    assert manifest["info"]["tasks"] == {"fruit_bowl": 3}
    assert "put_in_bowl" in manifest["info"]["label_columns"]["actions"]
    refused = dominfer("train", "estimator", "--dataset", "fb@1.0.0", "--root", "ds", "--out",
                       "est", ok=False, folder=tmp_path)  # fmt: skip
    assert refused.returncode == 1 and "fruit_bowl 1.0.0, which is not loaded" in refused.stderr
    dominfer("train", "estimator", "--dataset", "fb@1.0.0", "--root", "ds", "--out", "est",
             "--epochs", "2", *PLUGIN, folder=tmp_path)  # fmt: skip
    dominfer("train", "bc", "--dataset", "fb@1.0.0", "--root", "ds", "--task", "fruit_bowl",
             "--out", "bc", "--epochs", "2", *PLUGIN, folder=tmp_path)  # fmt: skip
    for model in ("est", "bc"):  # each card records the plugin its vocabulary came from
        card = json.loads((tmp_path / model / "config.json").read_text())
        assert card["plugins"] == [["fruit_bowl", "1.0.0"]]
        assert (tmp_path / model / "model.safetensors").is_file()
    dominfer("eval", "success", "--preset", "quick", "-m", "ours-uniform", "-t", "fruit_bowl",
             "-n", "2", "--problems", "2", "--workers", "1", "-o", "ev", *PLUGIN,
             folder=tmp_path)  # fmt: skip
    rows = pl.read_parquet(tmp_path / "ev" / "results.parquet")
    assert rows.height == 2 and set(rows["task"]) == {"fruit_bowl"} and rows["success"].all()
