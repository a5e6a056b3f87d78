"""``build_from_lerobot``: a LeRobot dataset's episodes become logs, built as logs are.

A round trip (export, then import) gives back the same logical trajectories, atoms and domain
labels; a LeRobot dataset from elsewhere (no dominfer columns) is read through a scene file's
``lerobot_columns`` and segmented from its poses.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import polars as pl
import pytest

from dominfer.datasets import Dataset
from dominfer.datasets.build import BuildConfig
from dominfer.datasets.lerobot_export import LeRobotExport
from dominfer.datasets.lerobot_import import (
    LeRobotImportConfig,
    build_from_lerobot,
    lerobot_logs,
)
from dominfer.errors import DatasetError, IngestError
from dominfer.ingest.scene.scene_file import read_scene

STEPS = ["episode_index", "step", "action", "arguments", "pre", "post", "start_ns", "end_ns"]


def test_export_then_import_gives_the_same_trajectories_and_labels(
    tiny_root: Path, tiny_lerobot: LeRobotExport, tmp_path: Path
) -> None:
    root = tmp_path / "root"
    built = build_from_lerobot(root, "back", tiny_lerobot.path)
    back = Dataset.open(root, built.ref)
    tiny = Dataset.open(tiny_root, "tiny@1.0.0")
    for table, columns in (
        ("transitions", [*STEPS, "source"]),
        ("atoms", ["episode_index", "atom", "t_start_ns", "t_end_ns"]),
        ("labels", ["episode_index", "status", "y_p", "y_a", "predicates", "actions"]),
        ("episodes", ["episode_id", "task", "seed", "objects", "num_frames", "steps_from"]),
    ):
        assert back.table(table).select(columns).equals(tiny.table(table).select(columns)), table
    assert back.manifest.info.label_status == {"labelled": 4}
    again = build_from_lerobot(root, "back", tiny_lerobot.path)  # the same logs, byte for byte
    assert again.reused and again.ref == built.ref


def test_segmenting_the_import_finds_the_same_actions(
    tiny_root: Path, tiny_lerobot: LeRobotExport, tmp_path: Path
) -> None:
    built = build_from_lerobot(
        tmp_path,
        "seg",
        tiny_lerobot.path,
        LeRobotImportConfig(action_labels=False),
        BuildConfig(labels=False),
    )
    steps = Dataset.open(tmp_path, built.ref).table("transitions")
    original = Dataset.open(tiny_root, "tiny@1.0.0").table("transitions")
    what = ["episode_index", "action", "arguments"]
    assert steps.select(what).equals(original.select(what))
    assert set(steps.get_column("source")) == {"segmented"}


def _foreign(export: Path, folder: Path) -> Path:
    """The stacking episodes of ``export`` as a LeRobot dataset from elsewhere: no dominfer
    block or columns, the state's columns named after the objects."""
    shutil.copytree(export, folder)
    info = json.loads((folder / "meta/info.json").read_text())
    del info["dominfer"]
    info["features"] = {k: f for k, f in info["features"].items() if not k.startswith("dominfer")}
    names = info["features"]["observation.state"]["names"]
    info["features"]["observation.state"]["names"] = [
        n.replace("object_1.", "block0_").replace("object_2.", "block1_") for n in names
    ]
    (folder / "meta/info.json").write_text(json.dumps(info))
    for path in [*folder.glob("data/*/*.parquet"), *folder.glob("meta/episodes/*/*.parquet")]:
        table = pl.read_parquet(path).filter(pl.col("episode_index") < 2)
        table.select([c for c in table.columns if not c.startswith("dominfer")]).write_parquet(path)
    return folder


SCENE = """\
objects:
  - name: table
    type: table
    size: [0.9, 1.2, 0.05]
    fixture: true
    pose: {position: [0.6, 0, -0.025]}
  - {name: block0, type: block, size: [0.04, 0.04, 0.04]}
  - {name: block1, type: block, size: [0.04, 0.04, 0.04]}
lerobot_columns:
  block0:
    position: [block0_x, block0_y, block0_z]
    quaternion: [block0_qx, block0_qy, block0_qz, block0_qw]
  block1: {position: [14, 15, 16], quaternion: [17, 18, 19, 20]}
  gripper: {position: [28, 29, 30], quaternion: [31, 32, 33, 34], width: gripper.width}
"""


def test_a_dataset_from_elsewhere_is_read_through_the_scene_files_columns(
    tiny_root: Path, tiny_lerobot: LeRobotExport, tmp_path: Path
) -> None:
    folder = _foreign(tiny_lerobot.path, tmp_path / "foreign")
    with pytest.raises(DatasetError, match="lerobot_columns"):
        lerobot_logs(folder, tmp_path / "logs")
    (tmp_path / "scene.yaml").write_text(SCENE)
    scene = read_scene(tmp_path / "scene.yaml")
    built = build_from_lerobot(
        tmp_path / "root", "foreign", folder, LeRobotImportConfig(scene=scene)
    )
    ds = Dataset.open(tmp_path / "root", built.ref)
    episodes = ds.table("episodes")
    assert episodes.get_column("steps_from").to_list() == ["segmented", "segmented"]
    assert episodes.get_column("label_status").to_list() == ["unlabelled", "unlabelled"]
    original = Dataset.open(tiny_root, "tiny@1.0.0").table("transitions")
    what = ["episode_index", "action", "arguments"]
    assert (
        ds.table("transitions")
        .select(what)
        .equals(original.filter(pl.col("episode_index") < 2).select(what))
    )
    # the frames' times came from the timestamps: 30 per second from 0
    poses = ds.table("poses").filter(pl.col("episode_index") == 0)
    times = sorted(set(poses.get_column("t_ns").to_list()))
    assert times[:2] == [0, 33_333_333] and len(times) == 107


def test_columns_that_the_dataset_does_not_have_are_named(
    tiny_lerobot: LeRobotExport, tmp_path: Path
) -> None:
    folder = _foreign(tiny_lerobot.path, tmp_path / "foreign")
    bad = SCENE.replace("block0_qw]", "block0_w]")
    (tmp_path / "scene.yaml").write_text(bad)
    config = LeRobotImportConfig(scene=read_scene(tmp_path / "scene.yaml"))
    with pytest.raises(DatasetError, match=r"no column named 'block0_w'.*block0_qw"):
        lerobot_logs(folder, tmp_path / "logs", config)
    (tmp_path / "scene.yaml").write_text(SCENE.replace("  block1: {", "  block9: {"))
    with pytest.raises(IngestError, match="block9: not an object of the scene"):
        read_scene(tmp_path / "scene.yaml")


def test_a_lerobot_dataset_of_an_older_format_is_refused(
    tiny_lerobot: LeRobotExport, tmp_path: Path
) -> None:
    folder = tmp_path / "old"
    shutil.copytree(tiny_lerobot.path, folder)
    info = json.loads((folder / "meta/info.json").read_text())
    info["codebase_version"] = "v2.1"
    (folder / "meta/info.json").write_text(json.dumps(info))
    with pytest.raises(DatasetError, match=r"format v2\.1.*convert"):
        lerobot_logs(folder, tmp_path / "logs")
    with pytest.raises(DatasetError, match="not a LeRobot dataset"):
        lerobot_logs(tmp_path / "nothing", tmp_path / "logs")
