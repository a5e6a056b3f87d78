"""Tests of ``dominfer.ingest.read.containers``: every container, written by the ecosystem's own
writers (tests/ingest/read/bags.py), reads to what the dominfer MCAP of the same demonstration
reads to; containers are found by content; split bags read as one; what is no log is an error."""

from __future__ import annotations

import dataclasses
import shutil
from pathlib import Path

import numpy as np
import polars as pl
import pytest
from polars.testing import assert_frame_equal

from dominfer.errors import IngestError
from dominfer.ingest import IngestConfig, IngestResult, ingest, read_log
from dominfer.ingest.read.containers import find_logs
from dominfer.ingest.read.mcap_reader import ReaderConfig
from dominfer.ingest.scene.scene_file import read_scene, reader_config
from dominfer.ingest.tables import JOINT_SCHEMA, IngestedLog
from dominfer.rollout.demonstrator import record_demo
from dominfer.rollout.human import record_human_demo
from tests.ingest.read.bags import (
    CAMERA,
    CONTAINERS,
    SECOND,
    Container,
    content_of,
    write_container,
    written,
)

NAMES = {"ros1-bag": "demo.bag", "ros1-mcap": "demo.mcap"}  # rosbag2 containers are folders
READ_AS = {"ros1-mcap": "mcap"}  # the container read_log reports for each written one
ENCODING = {"ros1-bag": ("ros1",), "ros1-mcap": ("ros1",)}


@dataclasses.dataclass(frozen=True)
class Demo:
    """A demonstration as dominfer wrote it, and how it reads."""

    path: Path
    config: ReaderConfig
    result: IngestResult
    camera: tuple[tuple[float, ...], tuple[float, ...]] | None = None
    leave_out: frozenset[str] = frozenset()


@pytest.fixture(scope="module")
def sim_demo(tmp_path_factory: pytest.TempPathFactory) -> Demo:
    """A labelled stacking demo of three blocks, with the gripper and its width."""
    path = record_demo("stacking", 3, 0, tmp_path_factory.mktemp("sim") / "demo.mcap").path
    config = ReaderConfig(scene=read_log(path).scene)  # a ROS 1 bag carries no scene
    return Demo(path, config, ingest(path))


@pytest.fixture(scope="module")
def human_demo(tmp_path_factory: pytest.TempPathFactory) -> Demo:
    """A person stacking three cubes, seen by a camera's tracker (noise, lost frames), as a
    ROS 2 MCAP bag beside its scene file; no gripper, no labels."""
    demo = record_human_demo(
        "stacking", 3, 0, tmp_path_factory.mktemp("human") / "demo.mcap", format="ros2"
    )
    scene = read_scene(demo.scene_file)
    config = reader_config(scene)
    log = read_log(demo.path, config)
    camera = log.poses.filter(pl.col("frame") == CAMERA).row(0, named=True)
    pose = (
        (camera["x"], camera["y"], camera["z"]),
        (camera["qx"], camera["qy"], camera["qz"], camera["qw"]),
    )
    fixtures = frozenset(scene.fixed_poses()) | {CAMERA}
    return Demo(demo.path, config, ingest(demo.path, IngestConfig(reader=config)), pose, fixtures)


def _write(demo: Demo, container: Container, folder: Path, **options: object) -> list[Path]:
    log = demo.result.log  # a sim log's arm joint states ride along
    content = content_of(log, demo.camera, joints=log.joints, leave_out=demo.leave_out)
    target = folder / NAMES.get(container, container)
    return write_container(content, container, target, **options)  # type: ignore[arg-type]


def assert_same_log(got: IngestedLog, expected: IngestedLog) -> None:
    """Same poses (to float rounding: a camera's frame composed back), properties, joint
    states, labels."""
    assert_frame_equal(got.poses, expected.poses, check_exact=False, abs_tol=1e-9, rel_tol=0)
    assert_frame_equal(got.properties, expected.properties)
    assert_frame_equal(got.joints, expected.joints)
    assert got.actions == expected.actions
    assert got.scene == expected.scene


def assert_same_trajectory(got: IngestResult, expected: IngestResult) -> None:
    assert got.method == expected.method
    source = expected.trajectory.source
    assert dataclasses.replace(got.trajectory, source=source) == expected.trajectory


@pytest.mark.parametrize("container", CONTAINERS)
def test_a_labelled_sim_demo_reads_the_same_from_every_container(
    sim_demo: Demo, container: Container, tmp_path: Path
) -> None:
    paths = _write(sim_demo, container, tmp_path)
    result = ingest(written(paths), IngestConfig(reader=sim_demo.config))
    log = result.log
    assert log.container == READ_AS.get(container, container)
    assert log.encodings == ENCODING.get(container, ("cdr",))
    assert log.files and all(f.is_file() for f in log.files)
    assert log.read_method == "index" and log.warnings == ()
    assert_same_log(log, sim_demo.result.log)
    assert_same_trajectory(result, sim_demo.result)
    assert result.method == "labels" and len(result.trajectory) == 4


@pytest.mark.parametrize("container", CONTAINERS)
def test_a_human_demo_in_a_cameras_frame_reads_the_same_from_every_container(
    human_demo: Demo, container: Container, tmp_path: Path
) -> None:
    paths = _write(human_demo, container, tmp_path)
    result = ingest(written(paths), IngestConfig(reader=human_demo.config))
    assert_same_log(result.log, human_demo.result.log)
    assert_same_trajectory(result, human_demo.result)
    assert result.method == "segmented"
    assert [s.action.name for s in result.trajectory.steps] == ["pick", "stack"] * 2


def test_the_bags_are_what_a_tracker_publishes(human_demo: Demo, tmp_path: Path) -> None:
    """The human demo's bag poses the cubes in the camera's frame, which only /tf_static places
    in the world: without it, nothing connects."""
    from rosbags.highlevel import AnyReader

    (path,) = _write(human_demo, "ros1-bag", tmp_path)
    with AnyReader([path]) as reader:
        parents = set()
        for connection, _, raw in reader.messages():
            if connection.topic == "/tf":
                msg = reader.deserialize(raw, connection.msgtype)
                parents |= {tf.header.frame_id for tf in msg.transforms}  # type: ignore[attr-defined]
    assert parents == {CAMERA}
    no_static = dataclasses.replace(human_demo.config, static_topics=(), pose_topics=("/tf",))
    no_static = dataclasses.replace(no_static, discover_pose_topics=False)
    with pytest.raises(IngestError, match="no frame connects to the world frame"):
        read_log(path, no_static)


def test_split_bags_read_as_one_log_in_any_order_or_as_a_folder(
    sim_demo: Demo, tmp_path: Path
) -> None:
    paths = _write(sim_demo, "ros1-bag", tmp_path, parts=3)
    assert [p.name for p in paths] == ["demo_0.bag", "demo_1.bag", "demo_2.bag"]
    config = IngestConfig(reader=sim_demo.config)
    for given in (paths, paths[::-1], [tmp_path]):
        result = ingest(given, config)
        assert result.log.container == "ros1-bag"
        assert result.log.files == tuple(paths)  # read in recording order
        assert_same_log(result.log, sim_demo.result.log)
        assert_same_trajectory(result, sim_demo.result)
    alone = read_log(paths[1], sim_demo.config)  # one part is a shorter log, whose /tf_static
    assert alone.start_ns > sim_demo.result.log.start_ns  # (in the first part) it lacks


@pytest.mark.parametrize("compression", ["bz2", "lz4"])
def test_compressed_bags_read_the_same(sim_demo: Demo, compression: str, tmp_path: Path) -> None:
    paths = _write(sim_demo, "ros1-bag", tmp_path, compression=compression)
    assert_same_log(read_log(paths[0], sim_demo.config), sim_demo.result.log)


@pytest.mark.parametrize("container", CONTAINERS)
def test_joint_states_come_back_in_the_joint_table(
    sim_demo: Demo, human_demo: Demo, container: Container, tmp_path: Path
) -> None:
    times = np.arange(0, 3 * SECOND, SECOND // 10)
    names = [f"panda_joint{i}" for i in range(1, 8)]
    joints = pl.DataFrame(
        {
            "t_ns": np.repeat(times, len(names)),
            "joint": names * len(times),
            "position": np.sin(np.arange(len(times) * len(names)) / 7.0),
        },
        schema=JOINT_SCHEMA,
    ).sort("joint", "t_ns")
    content = content_of(sim_demo.result.log, joints=joints)
    paths = write_container(content, container, tmp_path / NAMES.get(container, container))
    log = read_log(written(paths), sim_demo.config)
    assert_frame_equal(log.joints, joints)
    assert not sim_demo.result.log.joints.is_empty()  # the arm's, in the sim log
    assert human_demo.result.log.joints.is_empty()  # no robot, no joint states


# --- found by content --------------------------------------------------------------------------


@pytest.mark.parametrize("container", CONTAINERS)
def test_a_container_is_found_by_its_content_not_its_name(
    sim_demo: Demo, container: Container, tmp_path: Path
) -> None:
    (path,) = _write(sim_demo, container, tmp_path / "a")
    if path.is_dir():  # a rosbag2 folder: its .db3 or .mcap file read alone, renamed
        stored = next(p for p in path.iterdir() if p.suffix in (".db3", ".mcap"))
        path = shutil.copy(stored, tmp_path / "recording.log")
        expected = "db3" if container == "rosbag2-sqlite3" else "mcap"
    else:
        path = shutil.copy(path, tmp_path / "recording.log")
        expected = READ_AS.get(container, container)
    log = read_log(path, sim_demo.config)
    assert log.container == expected
    assert_same_log(log, sim_demo.result.log)


def test_a_rosbag2_folder_carries_its_scene_and_is_read_through_its_metadata(
    sim_demo: Demo, tmp_path: Path
) -> None:
    (folder,) = _write(sim_demo, "rosbag2-sqlite3", tmp_path)
    log = read_log(folder)  # no --scene: metadata.yaml's custom_data holds it
    assert log.scene == sim_demo.result.log.scene
    assert read_log(folder / "metadata.yaml").poses.equals(log.poses)
    (db3,) = folder.glob("*.db3")
    with pytest.raises(IngestError, match="scene"):
        read_log(db3)  # the .db3 file alone has no scene


def test_find_logs_groups_what_dominfer_ingest_reads(sim_demo: Demo, tmp_path: Path) -> None:
    bags = _write(sim_demo, "ros1-bag", tmp_path / "split", parts=2)
    (rosbag2,) = _write(sim_demo, "rosbag2-mcap", tmp_path / "r2")
    (single,) = _write(sim_demo, "ros1-mcap", tmp_path / "one")
    shutil.copy(sim_demo.path, tmp_path / "one" / "dominfer.mcap")
    (tmp_path / "one" / "notes.txt").write_text("not a log")
    assert find_logs([tmp_path]) == [
        (single,),
        (tmp_path / "one" / "dominfer.mcap",),
        (rosbag2,),
        tuple(bags),
    ]
    # the bags given together are one recording; any other file given is a log of its own
    notes = tmp_path / "one" / "notes.txt"
    assert find_logs([*bags, single, notes]) == [tuple(bags), (single,), (notes,)]
    with pytest.raises(IngestError, match="no such file or folder"):
        find_logs([tmp_path / "gone"])


# --- what is no log ----------------------------------------------------------------------------


def test_a_rosbag2_folder_missing_a_file_or_its_metadata_is_an_error(
    sim_demo: Demo, tmp_path: Path
) -> None:
    (folder,) = _write(sim_demo, "rosbag2-sqlite3", tmp_path)
    (db3,) = folder.glob("*.db3")
    moved = shutil.move(db3, tmp_path / db3.name)
    with pytest.raises(IngestError, match=r"metadata\.yaml: lists .*\.db3, which the folder does"):
        read_log(folder)
    shutil.move(moved, db3)
    (folder / "metadata.yaml").unlink()
    with pytest.raises(IngestError, match=r"no metadata\.yaml beside .*\.db3.*pass the \.db3"):
        read_log(folder)
    (folder / "metadata.yaml").write_text("rosbag2_bagfile_information: [1, 2")
    with pytest.raises(IngestError, match=r"metadata\.yaml: is not YAML"):
        read_log(folder)
    (folder / "metadata.yaml").write_text("other: 1\n")
    with pytest.raises(IngestError, match="has no rosbag2_bagfile_information"):
        read_log(folder)


def test_a_db3_that_is_not_a_rosbag2_database_is_an_error(tmp_path: Path) -> None:
    import sqlite3

    path = tmp_path / "bag.db3"
    path.write_bytes(b"not sqlite at all, just text")
    with pytest.raises(IngestError, match=r"bag\.db3: not an SQLite database.*starts with"):
        read_log(path)
    path.unlink()
    with sqlite3.connect(path) as db:
        db.execute("CREATE TABLE readings (t INTEGER)")
    db.close()
    with pytest.raises(IngestError, match=r"bag\.db3: not a rosbag2 database .*missing tables"):
        read_log(path)


def test_several_files_of_different_kinds_are_not_one_recording(
    sim_demo: Demo, tmp_path: Path
) -> None:
    (bag,) = _write(sim_demo, "ros1-bag", tmp_path)
    with pytest.raises(IngestError, match=r"of one kind: demo\.bag \(ros1-bag\), demo\.mcap"):
        read_log([bag, sim_demo.path])
    with pytest.raises(IngestError, match="no such file or folder"):
        read_log([bag, tmp_path / "gone.bag"])


def test_every_container_is_named_as_the_reader_names_it(sim_demo: Demo, tmp_path: Path) -> None:
    from dominfer.ingest.read.containers import CONTAINERS as READ

    named = set()
    for container in CONTAINERS:
        paths = _write(sim_demo, container, tmp_path / container)
        named.add(read_log(written(paths), sim_demo.config).container)
    (db3,) = (tmp_path / "rosbag2-sqlite3" / "rosbag2-sqlite3").glob("*.db3")
    named.add(read_log(db3, sim_demo.config).container)
    assert named == set(READ)
