"""``export_lerobot``: a version as a LeRobot v3.0 dataset that lerobot and Rerun open.

The frames are checked against the version's own tables (poses, properties, transitions,
problems), the files against a second export (byte for byte), and the folder is loaded with
lerobot's ``LeRobotDataset`` and Rerun's LeRobot reader, offline.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import polars as pl
import pytest

from dominfer.datasets import Dataset
from dominfer.datasets.lerobot_export import LeRobotExport, LeRobotExportConfig, export_lerobot
from dominfer.datasets.lerobot_format import (
    ACTION,
    MASK,
    PROPERTIES,
    SEGMENT,
    SEGMENT_LABEL,
    STATE,
    T_NS,
    ExportInfo,
    StateLayout,
)
from dominfer.datasets.task_text import goal_sentence
from dominfer.errors import DatasetError

POSE = ["x", "y", "z", "qx", "qy", "qz", "qw"]


@pytest.fixture(scope="module")
def tiny_ds(tiny_root: Path) -> Dataset:
    return Dataset.open(tiny_root, "tiny@1.0.0")


@pytest.fixture(scope="module")
def frames(tiny_lerobot: LeRobotExport) -> pl.DataFrame:
    return pl.read_parquet(tiny_lerobot.path / "data/chunk-000/file-000.parquet")


@pytest.fixture(scope="module")
def episodes(tiny_lerobot: LeRobotExport) -> pl.DataFrame:
    return pl.read_parquet(tiny_lerobot.path / "meta/episodes/chunk-000/file-000.parquet")


def _info(export: LeRobotExport) -> dict:  # type: ignore[type-arg]
    return json.loads((export.path / "meta/info.json").read_text())


def _files(folder: Path) -> dict[str, bytes]:
    return {
        p.relative_to(folder).as_posix(): p.read_bytes() for p in folder.rglob("*") if p.is_file()
    }


def test_the_layout_is_lerobot_v3_with_dominfers_block(
    tiny_lerobot: LeRobotExport, tiny_ds: Dataset
) -> None:
    assert sorted(_files(tiny_lerobot.path)) == [
        "data/chunk-000/file-000.parquet",
        "meta/episodes/chunk-000/file-000.parquet",
        "meta/info.json",
        "meta/stats.json",
        "meta/tasks.parquet",
    ]
    info = _info(tiny_lerobot)
    frames = tiny_ds.table("episodes").get_column("num_frames").sum()
    assert info["codebase_version"] == "v3.0" and info["fps"] == 30
    assert (info["total_episodes"], info["total_frames"], info["total_tasks"]) == (4, frames, 2)
    assert info["data_path"] == "data/chunk-{chunk_index:03d}/file-{file_index:03d}.parquet"
    features = info["features"]
    # 4 slots: washing's table, sink, food0, food1 (stacking has 3 objects)
    assert features[STATE]["shape"] == [4 * 7 + 8] and features[MASK]["shape"] == [5]
    assert features[STATE]["names"][:8] == [*(f"object_0.{f}" for f in POSE), "object_1.x"]
    assert features[STATE]["names"][-1] == "gripper.width"
    assert features[ACTION]["names"] == [*(f"gripper.{f}" for f in POSE), "gripper.width"]
    assert features[PROPERTIES]["names"][:2] == ["object_0.dirt", "object_0.temperature"]
    assert features[SEGMENT_LABEL]["dtype"] == "string"
    block = ExportInfo.from_dict(info["dominfer"])
    assert block.fingerprint == tiny_ds.manifest.fingerprint
    assert block.dataset == "tiny@1.0.0" and block.dominfer_version
    assert block.plugins == tiny_ds.manifest.plugins == ()  # dominfer's own vocabulary
    assert block.layout == StateLayout(4, ("dirt", "temperature"))
    assert ExportInfo.from_dict(block.to_dict()) == block  # the block round-trips


def test_exported_twice_gives_the_same_bytes_and_an_export_is_never_overwritten(
    tiny_lerobot: LeRobotExport, tiny_root: Path, tmp_path: Path
) -> None:
    again = export_lerobot(tiny_root, "tiny@1.0.0", tmp_path / "again")
    assert not again.reused
    assert _files(again.path) == _files(tiny_lerobot.path)
    before = _files(again.path)
    same = export_lerobot(tiny_root, "tiny", again.path)  # the same version and config
    assert same.reused and same.tasks == again.tasks and _files(again.path) == before
    with pytest.raises(DatasetError, match="holds an export with other settings"):
        export_lerobot(tiny_root, "tiny", again.path, LeRobotExportConfig(fps=10))
    (tmp_path / "other").mkdir()
    with pytest.raises(DatasetError, match="holds something else"):
        export_lerobot(tiny_root, "tiny", tmp_path / "other")
    assert _files(again.path) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["again", "other"]  # no stage left


def test_a_frame_holds_the_poses_the_properties_and_the_segment_of_its_time(
    frames: pl.DataFrame, episodes: pl.DataFrame, tiny_ds: Dataset
) -> None:
    poses = tiny_ds.table("poses")
    meta = episodes.row(2, named=True)  # washing: table, sink, food0, food1
    assert meta["dominfer/objects"] == ["table", "sink", "food0", "food1"]
    assert meta["dominfer/fixtures"] == [True, True, False, False]
    ep = frames.filter(pl.col("episode_index") == 2)
    k = 150
    row = ep.row(k, named=True)
    t = row[T_NS]
    state = np.array(row[STATE])
    for slot, name in enumerate(meta["dominfer/objects"]):
        want = poses.filter(
            (pl.col("episode_index") == 2) & (pl.col("frame") == name) & (pl.col("t_ns") == t)
        ).select(POSE)
        np.testing.assert_allclose(state[7 * slot : 7 * slot + 7], want.row(0), atol=1e-6)
    gripper = poses.filter((pl.col("episode_index") == 2) & (pl.col("frame") == "gripper"))
    np.testing.assert_allclose(
        state[28:35], gripper.filter(pl.col("t_ns") == t).select(POSE).row(0), atol=1e-6
    )
    props = tiny_ds.table("properties").filter(
        (pl.col("episode_index") == 2) & (pl.col("t_ns") == t)
    )
    value = {(r["object"], r["property"]): r["value"] for r in props.iter_rows(named=True)}
    assert state[35] == pytest.approx(value[("gripper", "width")])
    assert row[PROPERTIES][2 * 2] == pytest.approx(value[("food0", "dirt")])  # slot 2, dirt
    assert row[MASK] == [1.0, 1.0, 1.0, 1.0, 1.0]
    # the action is the next frame's gripper state
    assert row[ACTION] == ep.row(k + 1, named=True)[STATE][28:]
    assert ep.row(-1, named=True)[ACTION] == ep.row(-1, named=True)[STATE][28:]
    # the segment under way is the transition whose window holds the frame's time
    steps = tiny_ds.table("transitions").filter(pl.col("episode_index") == 2)
    for frame in ep.iter_rows(named=True):
        inside = steps.filter(
            (pl.col("start_ns") <= frame[T_NS]) & (frame[T_NS] < pl.col("end_ns"))
        )
        expected = inside.get_column("step").min() if inside.height else -1
        assert frame[SEGMENT] == expected
        if expected >= 0:
            s = steps.row(expected, named=True)
            assert frame[SEGMENT_LABEL] == f"{s['action']}({','.join(s['arguments'])})"
    assert set(ep.get_column(SEGMENT).to_list()) == {-1, *range(steps.height)}


def test_a_smaller_episode_is_padded_and_masked(
    frames: pl.DataFrame, episodes: pl.DataFrame
) -> None:
    stacking = frames.filter(pl.col("episode_index") == 0)
    assert episodes.row(0, named=True)["dominfer/objects"] == ["table", "block0", "block1"]
    mask = np.array(stacking.get_column(MASK).to_list())
    assert (mask[:, :3] == 1).all() and (mask[:, 3] == 0).all() and (mask[:, 4] == 1).all()
    state = np.array(stacking.get_column(STATE).to_list())
    assert (state[:, 21:28] == 0).all()  # slot 3 is padding
    assert (np.array(stacking.get_column(PROPERTIES).to_list()) == 0).all()  # blocks have none


def test_episodes_carry_the_task_sentence_and_dominfers_labels(
    episodes: pl.DataFrame, tiny_lerobot: LeRobotExport, tiny_ds: Dataset
) -> None:
    problems = tiny_ds.table("problems").sort("episode_index")
    labels = tiny_ds.table("labels").sort("episode_index")
    tasks = pl.read_parquet(tiny_lerobot.path / "meta/tasks.parquet")
    assert tasks.to_dicts() == [
        {"task_index": 0, "task": "put block0 on block1"},
        {"task_index": 1, "task": "clean food0 and food1"},
    ]
    for meta, problem, label in zip(
        episodes.iter_rows(named=True),
        problems.iter_rows(named=True),
        labels.iter_rows(named=True),
        strict=True,
    ):
        assert meta["tasks"] == [goal_sentence(problem["goal_atoms"])]
        assert meta["dominfer/seed"] == problem["seed"]
        assert meta["dominfer/goal"] == problem["goal_atoms"]
        assert meta["dominfer/predicates"] == label["predicates"]
        assert meta["dominfer/actions"] == label["actions"]
    assert episodes.get_column("dataset_to_index").to_list()[-1] == tiny_lerobot.frames


def test_the_rate_option_changes_the_frames(tiny_root: Path, tmp_path: Path) -> None:
    slow = export_lerobot(tiny_root, "tiny", tmp_path / "slow", LeRobotExportConfig(fps=10))
    data = pl.read_parquet(slow.path / "data/chunk-000/file-000.parquet")
    first = data.filter(pl.col("episode_index") == 0).get_column(T_NS).to_list()
    assert slow.fps == 10 and first[:3] == [0, 100_000_000, 200_000_000]
    assert 300 < slow.frames < 340  # a third of 963


def test_lerobot_loads_the_export(
    lerobot_home: Path, tiny_lerobot: LeRobotExport, tiny_ds: Dataset, frames: pl.DataFrame
) -> None:
    from dominfer.datasets.lerobot_compat import open_lerobot

    loaded = open_lerobot(tiny_lerobot.path)
    assert loaded.num_episodes == 4 and loaded.num_frames == tiny_lerobot.frames == len(loaded)
    assert loaded.fps == 30
    assert loaded.meta.shapes[STATE] == (36,) and loaded.meta.shapes[ACTION] == (8,)
    item = loaded[200]
    assert tuple(item[STATE].shape) == (36,) and tuple(item[MASK].shape) == (5,)
    # one frame's state against the poses table: washing-2-0's food0 at that frame's time
    k = 150
    index = int(frames.filter(pl.col("episode_index") == 2).get_column("index")[k])
    item = loaded[index]
    assert int(item["episode_index"]) == 2 and int(item["frame_index"]) == k
    food0 = tiny_ds.table("poses").filter(
        (pl.col("episode_index") == 2)
        & (pl.col("frame") == "food0")
        & (pl.col("t_ns") == int(item[T_NS]))
    )
    np.testing.assert_allclose(item[STATE][14:21].numpy(), food0.select(POSE).row(0), atol=1e-6)
    assert item["task"] == "clean food0 and food1" and loaded[0]["task"] == "put block0 on block1"
    problems = tiny_ds.table("problems").sort("episode_index")
    for e, goal in enumerate(problems.get_column("goal_atoms").to_list()):
        first = loaded.meta.episodes[e]["dataset_from_index"]
        assert loaded[first]["task"] == goal_sentence(goal)
    # lerobot keeps dominfer's columns, and its own statistics agree with stats.json
    assert loaded.meta.episodes[3]["dominfer/objects"] == ["table", "sink", "food0", "food1"]
    from lerobot.datasets.compute_stats import aggregate_stats, compute_episode_stats

    numeric = {k: f for k, f in loaded.features.items() if f["dtype"] != "string"}
    per_episode = []
    for e in range(4):
        part = frames.filter(pl.col("episode_index") == e)
        data = {k: np.array(part.get_column(k).to_list()).reshape(part.height, -1) for k in numeric}
        per_episode.append(compute_episode_stats(data, numeric))
    theirs = aggregate_stats(per_episode)
    for key in (STATE, ACTION, MASK, "index"):
        for stat in ("min", "max", "mean", "std", "count"):
            np.testing.assert_allclose(
                loaded.meta.stats[key][stat], theirs[key][stat], rtol=1e-5, atol=1e-7
            )


def test_rerun_opens_the_export(tiny_lerobot: LeRobotExport, tmp_path: Path) -> None:
    import rerun as rr
    from rerun.chunk import RrdReader
    from rerun.experimental import LeRobotReader

    reader = LeRobotReader(tiny_lerobot.path)
    assert reader.version == "v3" and reader.episodes() == [0, 1, 2, 3]
    path = tmp_path / "tiny.rrd"
    recording = rr.RecordingStream("tiny", recording_id="lerobot")
    recording.save(path)
    recording.log_file_from_path(tiny_lerobot.path)  # what `rerun DIR` does
    recording.flush()
    recording.disconnect()
    rrd = RrdReader(path)
    stores = {s.recording_id: s for s in rrd.recordings()}
    assert {"episode_0", "episode_1", "episode_2", "episode_3"} <= set(stores)
    chunks = list(rrd.stream(store=stores["episode_2"]))
    state = [c for c in chunks if str(c.entity_path) == f"/{STATE}"]
    timed = [c for c in state if not c.is_static]
    assert sum(c.num_rows for c in timed) == 369  # every frame of washing-2-0
    names = next(c for c in state if c.is_static).to_record_batch()
    assert names.column("SeriesLines:names")[0].as_py()[-1] == "gripper.width"
    batch = timed[0].to_record_batch()
    frame = batch.column("frame_index").to_pylist().index(5)
    data = pl.read_parquet(tiny_lerobot.path / "data/chunk-000/file-000.parquet")
    want = data.filter((pl.col("episode_index") == 2) & (pl.col("frame_index") == 5))[STATE][0]
    np.testing.assert_allclose(batch.column("Scalars:scalars")[frame].as_py(), want.to_list())


def test_frames_fill_files_and_chunks_that_lerobot_finds(
    lerobot_home: Path,
    tiny_root: Path,
    tiny_lerobot: LeRobotExport,
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    from dominfer.datasets import lerobot_export
    from dominfer.datasets.lerobot_compat import open_lerobot

    monkeypatch.setattr(lerobot_export, "_MB", 50_000)  # a "megabyte" of 50 kB: ~170 frames
    config = LeRobotExportConfig(data_files_size_in_mb=1, chunks_size=2)
    split = export_lerobot(tiny_root, "tiny@1.0.0", tmp_path / "split", config)
    assert sorted(p.relative_to(split.path).as_posix() for p in split.path.glob("data/*/*")) == [
        "data/chunk-000/file-000.parquet",  # episode 0: 107 frames; 0 and 1 would not fit
        "data/chunk-000/file-001.parquet",  # episode 1
        "data/chunk-001/file-000.parquet",  # episodes 2 and 3: 369 and 363 frames, one each
        "data/chunk-001/file-001.parquet",
    ]
    loaded = open_lerobot(split.path)
    whole = open_lerobot(tiny_lerobot.path)
    assert len(loaded) == len(whole) == split.frames
    for index in (0, 106, 107, 600, split.frames - 1):
        assert int(loaded[index]["episode_index"]) == int(whole[index]["episode_index"])
        assert (loaded[index][STATE] == whole[index][STATE]).all()
    assert loaded.meta.episodes[3]["data/chunk_index"] == 1
