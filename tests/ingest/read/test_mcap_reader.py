"""Tests of ``dominfer.ingest.read.mcap_reader``: formats round trip, chains resolve, bad input."""

from __future__ import annotations

import json
import math
import struct
import subprocess
import sys
from pathlib import Path

import numpy as np
import polars as pl
import pytest
from foxglove_schemas_protobuf.FrameTransforms_pb2 import FrameTransforms
from polars.testing import assert_frame_equal

from dominfer.errors import IngestError
from dominfer.ingest.read.mcap_reader import ReaderConfig, read_log
from dominfer.ingest.tables import IngestedLog, IngestWarning
from dominfer.log_format import (
    ACTIONS_SCHEMA,
    ACTIONS_SCHEMA_NAME,
    PROPERTIES_SCHEMA,
    PROPERTIES_SCHEMA_NAME,
    ActionLabel,
    PropertySample,
    SceneInfo,
    SceneObject,
    json_schema_bytes,
)
from dominfer.sim.recorder import McapRecorder
from tests.ingest.conftest import (
    FORMATS,
    KINDS,
    SCENE,
    SECOND,
    Format,
    Item,
    LogWriter,
    MessageKind,
    expected_table,
    quat_about,
    reference_poses,
    write_reference,
)

ID = (0.0, 0.0, 0.0, 1.0)
S = math.sqrt(0.5)
Z90 = (0.0, 0.0, S, S)  # 90° about z: x → y, y → -x
X90 = (S, 0.0, 0.0, S)  # 90° about x: y → z, z → -y
TOL = {"abs_tol": 1e-12, "rel_tol": 0.0}


def config_for(kind: MessageKind) -> ReaderConfig:
    """The reader settings a reference log of ``kind`` needs (PosesInFrame poses are unnamed)."""
    if kind == "poses":
        return ReaderConfig(frame_names={"/tracker/objects": ("block0", "block1", "gripper")})
    return ReaderConfig()


def pose_of(log: IngestedLog, frame: str, t_ns: int) -> tuple[list[float], list[float]]:
    """Position and quaternion of ``frame`` at ``t_ns`` in the pose table."""
    rows = log.poses.filter((pl.col("frame") == frame) & (pl.col("t_ns") == t_ns))
    assert rows.height == 1, f"{frame} at {t_ns}: {rows.height} rows"
    row = rows.row(0, named=True)
    return [row["x"], row["y"], row["z"]], [row["qx"], row["qy"], row["qz"], row["qw"]]


def warnings_about(log: IngestedLog, text: str) -> list[IngestWarning]:
    return [w for w in log.warnings if text in w.what]


def blocks(k: int, x: float = 0.5) -> list[Item]:
    """Transform items: block0 at ``x`` and the gripper above it, both in the world frame."""
    return [("world", "block0", (x, 0.0, 0.02), ID), ("world", "gripper", (x, 0.0, 0.3), ID)]


def write_steady(path: Path, fmt: Format = "protobuf", n: int = 10) -> Path:
    """block0 and the gripper at rest, ``n`` samples 0.1 s apart."""
    with LogWriter(path, fmt) as w:
        for k in range(n):
            w.transforms("/tf", k * SECOND // 10, blocks(k))
    return path


# --- round trips -------------------------------------------------------------------------------


@pytest.mark.parametrize(("fmt", "kind"), KINDS)
def test_poses_written_are_the_poses_read(tmp_path: Path, fmt: Format, kind: MessageKind) -> None:
    path, poses = write_reference(tmp_path / "log.mcap", fmt, kind)
    log = read_log(path, config_for(kind))
    assert_frame_equal(log.poses, expected_table(poses), **TOL)
    assert log.scene == SCENE
    assert log.source == path
    assert log.warnings == ()
    assert log.frames == ("block0", "block1", "gripper")


def test_every_format_reads_to_the_same_pose_table(tmp_path: Path) -> None:
    tables = [
        read_log(write_reference(tmp_path / f"{f}-{k}.mcap", f, k)[0], config_for(k)).poses
        for f, k in KINDS
    ]
    assert tables[0].height == 60
    for table in tables[1:]:
        assert_frame_equal(table, tables[0], **TOL)


def test_recorder_log_round_trips_poses_properties_and_actions(tmp_path: Path) -> None:
    poses = reference_poses()
    labels = [
        ActionLabel("pick", ("block0",), 0, SECOND),
        ActionLabel("stack", ("block0", "block1"), SECOND, 2 * SECOND),
    ]
    rows = []
    with McapRecorder(tmp_path / "rec.mcap", SCENE) as rec:
        for k in range(20):
            t = poses["block0"][k][0]
            rec.write_poses(t, {f: (p[k][1], p[k][2]) for f, p in poses.items()})
            values = {"gripper": {"width": 0.08 - 0.001 * k}, "block0": {"temperature": 20.0 + k}}
            rec.write_properties(PropertySample(t, values))
            rows += [(t, o, p, v) for o, props in values.items() for p, v in props.items()]
        for label in labels:
            rec.write_action(label)
    log = read_log(tmp_path / "rec.mcap")
    assert_frame_equal(log.poses, expected_table(poses), **TOL)
    expected = pl.DataFrame(rows, schema=log.properties.schema, orient="row")
    assert_frame_equal(log.properties, expected.sort("object", "property", "t_ns"))
    assert log.actions == tuple(labels)
    assert log.labelled
    assert log.warnings == ()


def test_recorded_demo_reads_with_its_scene_actions_and_gripper_width(tmp_path: Path) -> None:
    pytest.importorskip("pybullet")
    from mcap.reader import make_reader
    from mcap_protobuf.decoder import DecoderFactory

    from dominfer.log_format import decode_frame_transforms
    from dominfer.rollout.demonstrator import record_demo

    result = record_demo("stacking", 3, 0, tmp_path / "demo.mcap")
    log = read_log(result.path)

    assert log.warnings == ()
    assert log.scene.task == "stacking" and log.scene.seed == 0
    assert log.scene.names == tuple(o.name for o in result.problem.objects)
    assert [(a.action, a.start_ns, a.end_ns) for a in log.actions] == [
        (t.action, t.start_ns, t.end_ns) for t in result.transitions
    ]
    tracked = set(log.scene.names) | {"gripper"}  # and the arm's links: test_joint_states.py
    assert tracked <= set(log.frames)
    per_frame = log.poses.filter(pl.col("frame").is_in(tracked)).group_by("frame").len()
    assert per_frame.get_column("len").to_list() == [result.frames] * per_frame.height
    width = log.properties.filter(pl.col("object") == "gripper", pl.col("property") == "width")
    assert width.height == result.frames
    assert width.get_column("value").min() < width.get_column("value").max()  # it grasped

    last: dict[str, tuple[float, ...]] = {}  # decoded independently, with the mcap library
    with result.path.open("rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for _, _, _, msg in reader.iter_decoded_messages(topics=["/tf"]):
            for tf in decode_frame_transforms(msg):
                last[tf.child] = (*tf.pose[0], *tf.pose[1])
    for frame, pose in last.items():
        if frame not in tracked:
            continue  # a link's pose on /tf is in its parent link's frame
        final = log.poses.filter(pl.col("frame") == frame).row(-1)
        assert final[2:] == pytest.approx(pose, abs=1e-9)  # the sim's quaternions, normalized


# --- timestamps --------------------------------------------------------------------------------


@pytest.mark.parametrize("fmt", FORMATS)
def test_a_message_is_stamped_with_its_own_time_else_its_log_time(
    tmp_path: Path, fmt: Format
) -> None:
    with LogWriter(tmp_path / "log.mcap", fmt) as w:
        w.transforms("/tf", SECOND, blocks(0), log_time=SECOND + 200_000_000)
        w.transforms("/tf", 1_500_000_000, blocks(1), stamp=0)
        w.poses("/tracker/block1", 1_700_000_000, "world", [((0.1, 0.2, 0.3), ID)], stamp=0)
    log = read_log(tmp_path / "log.mcap")
    assert log.poses.filter(pl.col("frame") == "block0").get_column("t_ns").to_list() == [
        SECOND,
        1_500_000_000,
    ]
    assert pose_of(log, "block1", 1_700_000_000)[0] == [0.1, 0.2, 0.3]


# --- the transform tree ------------------------------------------------------------------------


@pytest.mark.parametrize("fmt", FORMATS)
def test_poses_relative_to_a_static_camera_end_up_in_the_world(tmp_path: Path, fmt: Format) -> None:
    with LogWriter(tmp_path / "log.mcap", fmt) as w:
        w.transforms("/tf_static", 0, [("world", "camera", (1.0, 2.0, 0.5), Z90)])
        w.transforms("/tf", SECOND, [("camera", "block0", (0.1, 0.0, 0.0), ID)])
        w.transforms("/tf", 2 * SECOND, [("camera", "block0", (0.0, 0.2, 0.3), X90)])
        w.poses("/tracker/block1", SECOND, "camera", [((0.0, 0.0, 1.0), ID)])
    log = read_log(tmp_path / "log.mcap")
    # by hand: R_z90 (0.1, 0, 0) = (0, 0.1, 0); R_z90 (0, 0.2, 0.3) = (-0.2, 0, 0.3);
    # Z90 ⊗ X90 = (½, ½, ½, ½)
    position, quaternion = pose_of(log, "block0", SECOND)
    assert position == pytest.approx([1.0, 2.1, 0.5], abs=1e-12)
    assert quaternion == pytest.approx(Z90, abs=1e-12)
    position, quaternion = pose_of(log, "block0", 2 * SECOND)
    assert position == pytest.approx([0.8, 2.0, 0.8], abs=1e-12)
    assert quaternion == pytest.approx([0.5, 0.5, 0.5, 0.5], abs=1e-12)
    assert pose_of(log, "block1", SECOND)[0] == pytest.approx([1.0, 2.0, 1.5], abs=1e-12)
    # the static camera has one row, at the first pose time
    assert pose_of(log, "camera", SECOND) == ([1.0, 2.0, 0.5], pytest.approx(list(Z90)))
    assert log.frames == ("block0", "block1", "camera")


def test_a_moving_camera_is_taken_at_or_before_each_sample(tmp_path: Path) -> None:
    with LogWriter(tmp_path / "log.mcap", "protobuf") as w:
        w.transforms("/tf", 500_000_000, [("camera", "block0", (0.0, 1.0, 0.0), ID)])
        w.transforms("/tf", SECOND, [("world", "camera", (1.0, 0.0, 0.0), ID)])
        w.transforms("/tf", 1_500_000_000, [("camera", "block0", (0.0, 1.0, 0.0), ID)])
        w.transforms("/tf", 2 * SECOND, [("world", "camera", (2.0, 0.0, 0.0), Z90)])
        w.transforms("/tf", 2 * SECOND, [("camera", "block0", (0.0, 1.0, 0.0), ID)])
        w.transforms("/tf", 3 * SECOND, [("camera", "block0", (0.0, 0.0, 1.0), ID)])
    log = read_log(tmp_path / "log.mcap")
    cube = log.poses.filter(pl.col("frame") == "block0")
    assert cube.get_column("t_ns").to_list() == [1_500_000_000, 2 * SECOND, 3 * SECOND]
    assert pose_of(log, "block0", 1_500_000_000) == ([1.0, 1.0, 0.0], list(ID))
    position, quaternion = pose_of(log, "block0", 2 * SECOND)
    assert position == pytest.approx([1.0, 0.0, 0.0], abs=1e-12)  # 2 + R_z90 (0, 1, 0)
    assert quaternion == pytest.approx(Z90, abs=1e-12)
    assert pose_of(log, "block0", 3 * SECOND)[0] == pytest.approx([2.0, 0.0, 1.0], abs=1e-12)
    (early,) = warnings_about(log, "no pose yet")
    assert early.count == 1 and early.t_ns == 500_000_000
    assert "'block0'" in early.where and "/tf" in early.where and "'camera'" in early.what


def test_a_chain_of_static_frames_composes(tmp_path: Path) -> None:
    with LogWriter(tmp_path / "log.mcap", "ros2") as w:
        w.transforms("/tf_static", 0, [("world", "table", (0.5, 0.0, 0.0), Z90)])
        w.transforms("/tf_static", 0, [("table", "camera", (1.0, 0.0, 0.0), ID)])
        w.transforms("/tf", SECOND, [("camera", "block0", (1.0, 0.0, 0.0), ID)])
    log = read_log(tmp_path / "log.mcap")
    # table ∘ camera: (0.5, 0, 0) + R_z90 (1, 0, 0) = (0.5, 1, 0); then + R_z90 (1, 0, 0) again
    assert pose_of(log, "camera", SECOND)[0] == pytest.approx([0.5, 1.0, 0.0], abs=1e-12)
    assert pose_of(log, "block0", SECOND)[0] == pytest.approx([0.5, 2.0, 0.0], abs=1e-12)


def test_frames_that_never_reach_the_world_are_left_out_and_named(tmp_path: Path) -> None:
    with LogWriter(tmp_path / "log.mcap", "json") as w:
        w.transforms("/tf", SECOND, [("camera", "block1", (0.0, 0.0, 1.0), ID)])
        w.transforms("/tf", SECOND, [("world", "block0", (0.0, 0.0, 0.0), ID)])
    log = read_log(tmp_path / "log.mcap")
    assert log.frames == ("block0",)
    (lost,) = warnings_about(log, "never lead to the world frame")
    assert "block1 (ends at 'camera')" in lost.what
    assert "log.mcap" in lost.where
    assert not warnings_about(log, "sample dropped")  # told once


def test_samples_through_a_parent_that_never_connects_are_dropped(tmp_path: Path) -> None:
    with LogWriter(tmp_path / "log.mcap", "protobuf") as w:
        w.transforms("/tf", SECOND, [("world", "block0", (0.0, 0.0, 0.0), ID)])
        w.transforms("/tf", 2 * SECOND, [("camera", "block0", (0.0, 0.0, 1.0), ID)])
        w.transforms("/tf", 3 * SECOND, [("world", "block0", (0.0, 0.0, 0.0), ID)])
    log = read_log(tmp_path / "log.mcap")
    assert log.poses.get_column("t_ns").to_list() == [SECOND, 3 * SECOND]
    (lost,) = warnings_about(log, "sample dropped: its parent 'camera' does not connect")
    assert (lost.count, lost.t_ns) == (1, 2 * SECOND)


def test_no_frame_reaching_the_world_is_an_error_unless_the_root_is_named(tmp_path: Path) -> None:
    with LogWriter(tmp_path / "log.mcap", "protobuf") as w:
        w.transforms("/tf", SECOND, [("camera", "block0", (0.0, 0.0, 1.0), ID)])
    with pytest.raises(IngestError, match=r"log\.mcap: /tf: no frame connects to the world"):
        read_log(tmp_path / "log.mcap")
    log = read_log(tmp_path / "log.mcap", ReaderConfig(world_frame="camera"))
    assert pose_of(log, "block0", SECOND)[0] == [0.0, 0.0, 1.0]


def test_a_cycle_of_frames_is_left_out(tmp_path: Path) -> None:
    with LogWriter(tmp_path / "log.mcap", "protobuf") as w:
        w.transforms("/tf", SECOND, [("a", "b", (1.0, 0.0, 0.0), ID), ("b", "a", (1.0, 0, 0), ID)])
        w.transforms("/tf", SECOND, [("world", "block0", (0.0, 0.0, 0.0), ID)])
    log = read_log(tmp_path / "log.mcap")
    assert log.frames == ("block0",)
    (lost,) = warnings_about(log, "never lead to the world frame")
    assert "a (ends at" in lost.what and "b (ends at" in lost.what


# --- configuration -----------------------------------------------------------------------------


def test_the_gripper_frame_can_be_renamed(tmp_path: Path) -> None:
    with LogWriter(tmp_path / "log.mcap", "protobuf") as w:
        w.transforms("/tf", 0, [("world", "panda_hand", (0.1, 0.2, 0.3), ID)])
        w.transforms("/tf", 0, [("world", "block0", (0.0, 0.0, 0.0), ID)])
        w.properties(PropertySample(0, {"panda_hand": {"width": 0.04}}))
    assert read_log(tmp_path / "log.mcap").frames == ("block0", "panda_hand")
    log = read_log(tmp_path / "log.mcap", ReaderConfig(gripper_frame="panda_hand"))
    assert log.frames == ("block0", "gripper")
    assert log.properties.row(0) == (0, "gripper", "width", 0.04)


def test_a_gripper_frame_the_log_lacks_leaves_its_gripper_as_it_is(tmp_path: Path) -> None:
    path = write_steady(tmp_path / "log.mcap", n=30)  # a gripper frame called gripper
    log = read_log(path, ReaderConfig(gripper_frame="panda_hand"))
    assert log.frames == ("block0", "gripper")


def test_only_configured_topics_are_read_without_discovery(tmp_path: Path) -> None:
    path, _ = write_reference(tmp_path / "log.mcap", "json", "pose")
    with pytest.raises(IngestError, match=r"no pose topic: none of /tf, /tf_static"):
        read_log(path, ReaderConfig(discover_pose_topics=False))
    log = read_log(path, ReaderConfig(pose_topics=("/tracker/block0",), discover_pose_topics=False))
    assert log.frames == ("block0",)


def test_frame_names_name_the_objects_of_pose_topics(tmp_path: Path) -> None:
    path, _ = write_reference(tmp_path / "log.mcap", "protobuf", "pose")
    log = read_log(path, ReaderConfig(frame_names={"/tracker/block1": "cube"}))
    assert log.frames == ("block0", "cube", "gripper")
    path, _ = write_reference(tmp_path / "many.mcap", "json", "poses")
    assert read_log(path).frames == ("objects_0", "objects_1", "objects_2")


def test_the_scene_comes_from_the_log_or_the_override(tmp_path: Path) -> None:
    other = SceneInfo((SceneObject("block0", "cube", (0.03, 0.03, 0.03)),), task="sorting")
    path = write_steady(tmp_path / "log.mcap")
    assert read_log(path).scene == SCENE
    assert read_log(path, ReaderConfig(scene=other)).scene == other
    with LogWriter(tmp_path / "bare.mcap", "protobuf", scene=None) as w:
        w.transforms("/tf", 0, blocks(0))
    with pytest.raises(IngestError, match=r"bare\.mcap: no 'dominfer\.scene' metadata.*scene="):
        read_log(tmp_path / "bare.mcap")
    assert read_log(tmp_path / "bare.mcap", ReaderConfig(scene=other)).scene == other


@pytest.mark.parametrize(
    "settings",
    [
        {"pose_topics": "/tf"},
        {"pose_topics": ("/tf", "")},
        {"pose_topics": ("/tf", "/properties")},
        {"world_frame": "gripper"},
        {"quaternion_tolerance": 1.5},
        {"quaternion_silent_tolerance": 0.1},
        {"max_gap_s": 0},
        {"nonfinite": "keep"},
        {"truncated": "ignore"},
        {"frame_names": {"/a": ""}},
        {"scene": "stacking"},
    ],
)
def test_bad_settings_are_refused(settings: dict[str, object]) -> None:
    with pytest.raises(IngestError, match="ReaderConfig: "):
        ReaderConfig(**settings)


def test_a_config_is_hashable_and_frozen() -> None:
    config = ReaderConfig(frame_names={"/a": ("x", "y")})
    assert hash(config) == hash(ReaderConfig(frame_names={"/a": ("x", "y")}))
    with pytest.raises(AttributeError):
        config.world_frame = "map"  # type: ignore[misc]


# --- bad files ---------------------------------------------------------------------------------


def test_a_file_that_is_not_mcap_is_refused(tmp_path: Path) -> None:
    path = tmp_path / "notes.mcap"
    path.write_text("rosbag version 2.0")
    with pytest.raises(IngestError, match=r"notes\.mcap: not an MCAP file.*ROS 1 bags"):
        read_log(path)
    path.write_bytes(b"")
    with pytest.raises(IngestError, match=r"notes\.mcap: the file is empty"):
        read_log(path)
    with pytest.raises(IngestError, match=r"missing\.mcap: no such file"):
        read_log(tmp_path / "missing.mcap")
    with pytest.raises(IngestError, match=r"folder is not a rosbag2 bag .* holds no ROS 1 bags"):
        read_log(tmp_path)


def test_a_truncated_file_is_read_as_far_as_it_is_intact(tmp_path: Path) -> None:
    whole, _ = write_reference(tmp_path / "whole.mcap", "protobuf")
    data = whole.read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[: len(data) * 6 // 10])
    log = read_log(cut)
    (warning,) = warnings_about(log, "truncated")
    assert "cut.mcap" in warning.where and f"at byte {len(data) * 6 // 10}" in warning.what
    assert 0 < log.poses.height < 60
    last = log.end_ns
    assert str(last) in warning.what
    prefix = read_log(whole).poses.filter(pl.col("t_ns") <= last)
    assert_frame_equal(log.poses, prefix)
    with pytest.raises(IngestError, match=r"cut\.mcap: the file is truncated.*recover"):
        read_log(cut, ReaderConfig(truncated="error"))
    cut.write_bytes(data[:300])
    with pytest.raises(IngestError, match=r"cut\.mcap: the file is truncated at byte 300, before"):
        read_log(cut)


def test_a_log_without_chunks_or_index_reads_the_same(tmp_path: Path) -> None:
    plain, poses = write_reference(tmp_path / "plain.mcap", "json", chunked=False)
    assert_frame_equal(read_log(plain).poses, expected_table(poses), **TOL)
    data = plain.read_bytes()
    (tmp_path / "cut.mcap").write_bytes(data[: len(data) // 2])
    log = read_log(tmp_path / "cut.mcap")
    assert 0 < log.poses.height < 60 and warnings_about(log, "truncated")


def test_a_file_damaged_inside_is_refused(tmp_path: Path) -> None:
    path, _ = write_reference(tmp_path / "log.mcap", "protobuf")
    data = bytearray(path.read_bytes())
    middle = len(data) // 2
    data[middle : middle + 200] = bytes(200)
    path.write_bytes(bytes(data))
    with pytest.raises(IngestError, match=r"log\.mcap.*: the file is damaged .*mcap recover"):
        read_log(path)


def test_a_pose_topic_with_an_unknown_schema_is_named(tmp_path: Path) -> None:
    with LogWriter(tmp_path / "log.mcap", "json") as w:
        schema = w.schema("foxglove.SceneUpdate", "jsonschema", b"{}")
        w.raw("/tf", schema, "json", b'{"entities": []}', SECOND)
        w.poses("/tracker/block0", SECOND, "world", [((0.0, 0.0, 0.0), ID)])
    log = read_log(tmp_path / "log.mcap")
    assert log.frames == ("block0",)
    (warning,) = warnings_about(log, "foxglove.SceneUpdate (json) is not an accepted pose")
    assert warning.where.endswith("log.mcap: /tf")

    with LogWriter(tmp_path / "only.mcap", "json") as w:
        schema = w.schema("foxglove.SceneUpdate", "jsonschema", b"{}")
        w.raw("/tf", schema, "json", b'{"entities": []}', SECOND)
    with pytest.raises(
        IngestError,
        match=r"only\.mcap: /tf: no pose topic can be read: /tf carries foxglove\.SceneUpdate "
        r"\(json\).*accepted message: foxglove\.FrameTransforms",
    ):
        read_log(tmp_path / "only.mcap")


def test_a_log_without_a_pose_topic_lists_its_topics(tmp_path: Path) -> None:
    with LogWriter(tmp_path / "log.mcap", "protobuf") as w:
        image = w.schema("sensor_msgs/msg/Image", "ros2msg", b"uint32 height")
        w.raw("/camera/image", image, "cdr", b"\x00\x01\x00\x00\x01\x00\x00\x00", 0)
        w.properties(PropertySample(0, {"gripper": {"width": 0.08}}))
    with pytest.raises(
        IngestError,
        match=r"log\.mcap: no pose topic: none of /tf, /tf_static is in the file.*"
        r"/camera/image \(sensor_msgs/msg/Image \(cdr\)\); /properties .*pose_topics",
    ):
        read_log(tmp_path / "log.mcap")


def test_a_message_that_breaks_its_schema_is_an_error(tmp_path: Path) -> None:
    with LogWriter(tmp_path / "log.mcap", "json") as w:
        w.transforms("/tf", SECOND, [("world", "", (0.0, 0.0, 0.0), ID)])
    with pytest.raises(
        IngestError, match=r"log\.mcap: /tf at t=1000000000 ns: bad foxglove\.FrameTransforms"
    ):
        read_log(tmp_path / "log.mcap")


def test_nan_poses_are_dropped_and_counted_or_refused(tmp_path: Path) -> None:
    with LogWriter(tmp_path / "log.mcap", "protobuf") as w:
        for k in range(5):
            x = math.nan if k in (2, 3) else 0.5
            w.transforms("/tf", k * SECOND // 10, blocks(k, x))
    log = read_log(tmp_path / "log.mcap")
    assert log.poses.filter(pl.col("frame") == "block0").height == 3
    assert log.poses.get_column("x").is_nan().sum() == 0
    dropped = warnings_about(log, "NaN or inf dropped")
    assert {(w.where.split(": ")[-1], w.count, w.t_ns) for w in dropped} == {
        ("frame 'block0'", 2, 200_000_000),
        ("frame 'gripper'", 2, 200_000_000),
    }
    assert all("log.mcap: /tf" in w.where for w in dropped)
    with pytest.raises(
        IngestError, match=r"log\.mcap: /tf: frame 'block0' at t=200000000 ns: pose .*nan.* finite"
    ):
        read_log(tmp_path / "log.mcap", ReaderConfig(nonfinite="error"))


def test_quaternions_near_unit_are_normalized_and_counted(tmp_path: Path) -> None:
    with LogWriter(tmp_path / "log.mcap", "json") as w:
        for k in range(4):
            qw = 1.02 if k else 1.0 + 1e-9
            w.transforms("/tf", k * SECOND, [("world", "block0", (0.0, 0.0, 0.0), (0, 0, 0, qw))])
    log = read_log(tmp_path / "log.mcap")
    assert log.poses.get_column("qw").to_list() == [1.0] * 4
    (warning,) = warnings_about(log, "quaternion normalized")
    assert warning.count == 3 and warning.t_ns == SECOND
    assert warning.where.endswith("log.mcap: /tf: frame 'block0'")
    strict = read_log(tmp_path / "log.mcap", ReaderConfig(quaternion_silent_tolerance=0.0))
    assert warnings_about(strict, "quaternion normalized")[0].count == 4


def test_a_quaternion_far_from_unit_is_refused(tmp_path: Path) -> None:
    with LogWriter(tmp_path / "log.mcap", "ros2") as w:
        w.transforms("/tf", 0, [("world", "block0", (0.0, 0.0, 0.0), ID)])
        w.transforms("/tf", SECOND, [("world", "block0", (0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.5))])
    with pytest.raises(
        IngestError,
        match=r"log\.mcap: /tf: frame 'block0' at t=1000000000 ns: quaternion .* has norm 1\.5, "
        r"which is more than 0\.05",
    ):
        read_log(tmp_path / "log.mcap")
    log = read_log(tmp_path / "log.mcap", ReaderConfig(quaternion_tolerance=0.6))
    assert pose_of(log, "block0", SECOND)[1] == [0.0, 0.0, 0.0, 1.0]


def test_time_going_backwards_is_refused(tmp_path: Path) -> None:
    with LogWriter(tmp_path / "log.mcap", "protobuf") as w:
        w.transforms("/tf", 2 * SECOND, blocks(0))
        w.transforms("/tf", 3 * SECOND, [("world", "gripper", (0.0, 0.0, 0.3), ID)])
        w.transforms("/tf", SECOND, [("world", "block0", (0.0, 0.0, 0.0), ID)], log_time=3 * SECOND)
    with pytest.raises(
        IngestError,
        match=r"log\.mcap: /tf: frame 'block0' at t=1000000000 ns: time goes backwards: a "
        r"sample at t=1000000000 ns follows one at t=2000000000 ns",
    ):
        read_log(tmp_path / "log.mcap")


def test_duplicate_timestamps_keep_the_last_sample(tmp_path: Path) -> None:
    with LogWriter(tmp_path / "log.mcap", "json") as w:
        w.transforms("/tf", 0, blocks(0, 0.1))
        w.transforms("/tf", SECOND, [("world", "block0", (0.2, 0.0, 0.0), ID)])
        w.transforms("/tf", SECOND, [("world", "block0", (0.3, 0.0, 0.0), ID)])
    log = read_log(tmp_path / "log.mcap")
    assert pose_of(log, "block0", SECOND)[0] == [0.3, 0.0, 0.0]
    (warning,) = warnings_about(log, "duplicate timestamp")
    assert (warning.count, warning.t_ns) == (1, SECOND)
    assert warning.where.endswith("log.mcap: /tf: frame 'block0'")


def test_an_object_that_vanishes_is_warned_about(tmp_path: Path) -> None:
    with LogWriter(tmp_path / "log.mcap", "protobuf") as w:
        for k in range(50):
            t = k * SECOND // 10
            w.transforms("/tf", t, [("world", "gripper", (0.0, 0.0, 0.3), ID)])
            if not 10 < k < 36:
                w.transforms("/tf", t, [("world", "block0", (0.5, 0.0, 0.0), ID)])
    log = read_log(tmp_path / "log.mcap")
    (warning,) = warnings_about(log, "no pose for longer than 1 s")
    assert warning.where.endswith("log.mcap: /tf: frame 'block0'")
    assert "2.6 s from t=1000000000 ns to t=3600000000 ns" in warning.what
    assert (warning.count, warning.t_ns) == (1, SECOND)
    patient = read_log(tmp_path / "log.mcap", ReaderConfig(max_gap_s=5.0))
    assert not warnings_about(patient, "no pose for longer")


def test_a_properties_topic_of_another_type_is_skipped_with_a_warning(tmp_path: Path) -> None:
    with LogWriter(tmp_path / "log.mcap", "json") as w:
        w.transforms("/tf", 0, blocks(0))
        schema = w.schema("std_msgs/msg/Float64", "ros2msg", b"float64 data")
        w.raw("/properties", schema, "cdr", bytes(12), 0)
    log = read_log(tmp_path / "log.mcap")
    assert log.properties.height == 0
    (warning,) = warnings_about(log, "not dominfer.PropertySample (json): skipped")
    assert warning.where.endswith("log.mcap: /properties")


def test_a_frame_with_static_and_moving_transforms_keeps_the_moving_ones(tmp_path: Path) -> None:
    with LogWriter(tmp_path / "log.mcap", "protobuf") as w:
        w.transforms("/tf_static", 0, [("world", "block0", (9.0, 9.0, 9.0), ID)])
        w.transforms("/tf", SECOND, [("world", "block0", (1.0, 0.0, 0.0), ID)])
    log = read_log(tmp_path / "log.mcap")
    assert log.poses.height == 1 and pose_of(log, "block0", SECOND)[0] == [1.0, 0.0, 0.0]
    assert warnings_about(log, "both static and moving transforms")


def test_legacy_json_frame_transforms_nest_the_pose_under_transform(tmp_path: Path) -> None:
    with LogWriter(tmp_path / "log.mcap", "json") as w:
        schema = w.schema("foxglove.FrameTransform", "jsonschema", b"{}")
        message = {
            "timestamp": {"sec": 1, "nsec": 5},
            "parent_frame_id": "world",
            "child_frame_id": "block0",
            "transform": {
                "translation": {"x": 1.0, "y": 2.0, "z": 3.0},
                "rotation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0},
            },
        }
        w.raw("/tf", schema, "json", json.dumps(message).encode(), 0)
    log = read_log(tmp_path / "log.mcap")
    assert pose_of(log, "block0", SECOND + 5) == ([1.0, 2.0, 3.0], list(ID))


# --- ROS 2 and the rest ------------------------------------------------------------------------


def test_the_cdr_reader_agrees_with_mcap_ros2(tmp_path: Path) -> None:
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    with LogWriter(tmp_path / "log.mcap", "ros2") as w:
        q = quat_about((0.0, 0.6, 0.8), 0.7)
        w.transforms("/tf", 1_234_567_891, [("world", "a", (1.5, -2.0, 3.25), q)])
        w.transforms(
            "/tf", 2 * SECOND, [("w", "bb", (0.1, 0.2, 0.3), ID), ("bb", "ccc", (4, 5, 6), q)]
        )
        w.poses("/tracker/block0", 3 * SECOND, "world", [((7.0, 8.0, 9.0), q)])
    log = read_log(tmp_path / "log.mcap", ReaderConfig(world_frame="world"))
    expected = []
    with (tmp_path / "log.mcap").open("rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for _, channel, _, msg in reader.iter_decoded_messages():
            if channel.topic == "/tf":
                for tf in msg.transforms:
                    if tf.header.frame_id == "world":
                        st, tr, r = tf.header.stamp, tf.transform.translation, tf.transform.rotation
                        t = st.sec * SECOND + st.nanosec
                        pose = (tr.x, tr.y, tr.z, r.x, r.y, r.z, r.w)
                        expected.append((t, tf.child_frame_id, *pose))
            else:
                st, p, r = msg.header.stamp, msg.pose.position, msg.pose.orientation
                expected.append(
                    (st.sec * SECOND + st.nanosec, "block0", p.x, p.y, p.z, r.x, r.y, r.z, r.w)
                )
    assert sorted(log.poses.rows(), key=lambda r: r[1]) == [
        pytest.approx(e) for e in sorted(expected, key=lambda r: r[1])
    ]


def test_the_cdr_layout_is_plain_cdr_in_either_byte_order(tmp_path: Path) -> None:
    from mcap.reader import make_reader

    pose = (1.5, -2.0, 3.25, 0.0, 0.6, 0.0, 0.8)
    with LogWriter(tmp_path / "log.mcap", "ros2") as w:
        w.transforms("/tf", SECOND + 5, [("world", "block0", pose[:3], pose[3:])])
    with (tmp_path / "log.mcap").open("rb") as f:
        (_, _, written), *_ = make_reader(f).iter_messages(topics=["/tf"])

    def by_hand(order: str) -> bytes:  # count; stamp; "world"; "block0"; pad to 8; 7 doubles
        kind = b"\x00\x01" if order == "<" else b"\x00\x00"
        head = kind + b"\x00\x00" + struct.pack(order + "IiII", 1, 1, 5, 6) + b"world\x00\x00\x00"
        child = struct.pack(order + "I", 7) + b"block0\x00" + bytes(5)
        return head + child + struct.pack(order + "7d", *pose)

    assert written.data == by_hand("<")
    with LogWriter(tmp_path / "big.mcap", "json") as w:
        schema = w.schema("tf2_msgs/msg/TFMessage", "ros2msg", b"")
        w.raw("/tf", schema, "cdr", by_hand(">"), SECOND)
        w.raw("/tf", schema, "cdr", b"\x00\x06\x00\x00" + by_hand(">")[4:], 2 * SECOND)
    with pytest.raises(
        IngestError, match=r"big\.mcap: /tf at t=2000000000 ns: .*encapsulation 0006"
    ):
        read_log(tmp_path / "big.mcap")
    with LogWriter(tmp_path / "big.mcap", "json") as w:
        schema = w.schema("tf2_msgs/msg/TFMessage", "ros2msg", b"")
        w.raw("/tf", schema, "cdr", by_hand(">"), SECOND)
    assert read_log(tmp_path / "big.mcap").poses.row(0) == pytest.approx(
        (SECOND + 5, "block0", *pose)
    )


def test_ingest_needs_no_simulator_and_no_torch() -> None:
    code = (
        "import sys, dominfer.ingest.read.mcap_reader\n"
        "bad = [m for m in ('pybullet', 'torch', 'dominfer.sim') if m in sys.modules]\n"
        "sys.exit(', '.join(bad) or None)"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr


def test_poses_are_float64_columns_in_the_table_schema(tmp_path: Path) -> None:
    log = read_log(write_steady(tmp_path / "log.mcap"))
    assert log.poses.schema == pl.Schema(
        {
            "t_ns": pl.Int64,
            "frame": pl.String,
            **{c: pl.Float64 for c in ("x", "y", "z", "qx", "qy", "qz", "qw")},
        }
    )
    assert np.all(np.diff(log.poses.filter(pl.col("frame") == "block0")["t_ns"].to_numpy()) > 0)


# --- what fuzzing found: every malformed input is an IngestError that says what and where -------


def _frame_transforms(seconds: int, nanos: int) -> FrameTransforms:
    message = FrameTransforms()
    tf = message.transforms.add()
    tf.timestamp.seconds, tf.timestamp.nanos = seconds, nanos
    tf.parent_frame_id, tf.child_frame_id = "world", "block0"
    tf.rotation.w = 1.0
    return message


@pytest.mark.parametrize(
    ("seconds", "nanos", "what"),
    [
        (2**62, 0, r"timestamp 4611686018427387904 s 0 ns is outside the times dominfer holds"),
        (9_223_372_037, 0, r"timestamp 9223372037 s 0 ns is outside the times dominfer holds"),
        (-5, 0, r"timestamp -5 s 0 ns is outside the times dominfer holds, from 1970 to 2262"),
        (1, 2_000_000_000, r"the timestamp's nanoseconds must lie in \[0, 1e9\), got 2000000000"),
        (1, -1, r"the timestamp's nanoseconds must lie in \[0, 1e9\), got -1"),
    ],
)
def test_a_stamp_beyond_int64_nanoseconds_is_an_error_not_an_overflow(
    tmp_path: Path, seconds: int, nanos: int, what: str
) -> None:
    with LogWriter(tmp_path / "log.mcap", "protobuf") as w:
        for k in range(30):  # enough messages that the layout decoder reads most of them
            w.transforms("/tf", k * SECOND, [("world", "block0", (0.5, 0.0, 0.02), ID)])
        bad = _frame_transforms(seconds, nanos)
        w.foxglove("/tf", "foxglove.FrameTransforms", bad, 31 * SECOND)
    with pytest.raises(IngestError, match=rf"log\.mcap: /tf at t=31000000000 ns: bad .*: {what}"):
        read_log(tmp_path / "log.mcap")
    with LogWriter(tmp_path / "log.json.mcap", "json") as w:
        w.transforms("/tf", SECOND, blocks(0))
        body = {"transforms": [{**_json_transform(), "timestamp": {"sec": seconds, "nsec": nanos}}]}
        w.foxglove("/tf", "foxglove.FrameTransforms", body, 2 * SECOND)
    with pytest.raises(IngestError, match=rf"log\.json\.mcap: /tf at t=2000000000 ns: .*{what}"):
        read_log(tmp_path / "log.json.mcap")


def _json_transform() -> dict[str, object]:
    return {
        "parent_frame_id": "world",
        "child_frame_id": "block0",
        "translation": {"x": 0.5, "y": 0.0, "z": 0.02},
        "rotation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0},
    }


def _nested(depth: int) -> str:
    return "[" * depth + "]" * depth


def test_json_nested_too_deep_is_named_not_taken_for_damage(tmp_path: Path) -> None:
    deep = _nested(100_000)
    scene = {**SCENE.to_metadata(), "objects": deep}
    with LogWriter(tmp_path / "scene.mcap", "json", scene=None) as w:
        w.metadata("dominfer.scene", scene)
        w.transforms("/tf", SECOND, blocks(0))
    with pytest.raises(IngestError, match=r"scene\.mcap: dominfer\.scene: its JSON is nested too "):
        read_log(tmp_path / "scene.mcap")
    for topic, name, schema in (
        ("/properties", PROPERTIES_SCHEMA_NAME, PROPERTIES_SCHEMA),
        ("/actions", ACTIONS_SCHEMA_NAME, ACTIONS_SCHEMA),
    ):
        path = tmp_path / f"{topic.strip('/')}.mcap"
        with LogWriter(path, "json") as w:
            w.transforms("/tf", SECOND, blocks(0))
            schema_id = w.schema(name, "jsonschema", json_schema_bytes(schema))
            w.raw(topic, schema_id, "json", f'{{"t_ns": 1, "values": {deep}}}'.encode(), SECOND)
        with pytest.raises(IngestError, match=rf"{path.name}: {topic} at t=1000000000 ns: mes"):
            read_log(path)
        with pytest.raises(IngestError, match="nested too deeply") as raised:
            read_log(path)
        assert "damaged" not in str(raised.value)
    with LogWriter(tmp_path / "tf.mcap", "json") as w:
        schema_id = w.schema("foxglove.FrameTransforms", "jsonschema", b"{}")
        w.raw("/tf", schema_id, "json", deep.encode(), SECOND)
        w.raw("/tf", schema_id, "json", json.dumps({"transforms": [{"a": 1}] * 99}).encode(), 9)
    with pytest.raises(IngestError, match=r"tf\.mcap: /tf at t=1000000000 ns: .*nested too deeply"):
        read_log(tmp_path / "tf.mcap")


def test_property_and_label_values_beyond_what_a_table_holds_are_errors(tmp_path: Path) -> None:
    cases = (
        ("/properties", b'{"t_ns": 9223372036854775808, "values": {"gripper": {"width": 0.1}}}',
         r"t_ns 9223372036854775808 is after the year 2262"),
        ("/properties", b'{"t_ns": 1, "values": {"gripper": {"width": 1' + b"0" * 400 + b"}}}",
         r"a number is too large"),
        ("/actions",
         b'{"name": "pick", "arguments": ["block0"], "start_ns": 0, "end_ns": 9223372036854775808}',
         r"end_ns 9223372036854775808 is after the year 2262"),
    )  # fmt: skip
    for i, (topic, data, what) in enumerate(cases):
        path = tmp_path / f"{i}.mcap"
        with LogWriter(path, "json") as w:
            w.transforms("/tf", SECOND, blocks(0))
            name, schema = (
                (PROPERTIES_SCHEMA_NAME, PROPERTIES_SCHEMA)
                if topic == "/properties"
                else (ACTIONS_SCHEMA_NAME, ACTIONS_SCHEMA)
            )
            w.raw(topic, w.schema(name, "jsonschema", json_schema_bytes(schema)), "json", data, 5)
        with pytest.raises(IngestError, match=rf"{i}\.mcap: {topic} at t=5 ns: message: {what}"):
            read_log(path)


def test_a_log_with_more_transforms_than_the_limit_is_refused(tmp_path: Path) -> None:
    path, _ = write_reference(tmp_path / "log.mcap", "protobuf")
    assert read_log(path, ReaderConfig(max_samples=60)).poses.height == 60
    with pytest.raises(IngestError, match=r"log\.mcap.*more than 59 transforms.*max_samples"):
        read_log(path, ReaderConfig(max_samples=59))


def test_repeated_property_payloads_read_as_the_first(tmp_path: Path) -> None:
    with LogWriter(tmp_path / "log.mcap", "json") as w:
        w.transforms("/tf", 0, blocks(0))
        for k in range(5):
            width = 0.08 if k < 3 else 0.02
            w.properties(PropertySample(k * SECOND, {"gripper": {"width": width}}))
        schema = w.schema(PROPERTIES_SCHEMA_NAME, "jsonschema", b"{}")
        # the same values after another leading t_ns, then a payload no recorder writes
        w.raw("/properties", schema, "json", b'{"t_ns":6,"values":{"gripper":{"width":0.08}}}', 6)
        w.raw("/properties", schema, "json", b'{"values":{"gripper":{"width":0.5}},"t_ns":7}', 7)
    table = read_log(tmp_path / "log.mcap").properties
    widths = [0.08, 0.08, 0.08, 0.02, 0.02]
    expected = sorted([(k * SECOND, v) for k, v in enumerate(widths)] + [(6, 0.08), (7, 0.5)])
    assert table.select("t_ns", "value").rows() == expected


def test_a_scene_with_numbers_python_will_not_parse_is_an_error(tmp_path: Path) -> None:
    for key, value in (("format_version", "9" * 6000), ("objects", "[1e400]")):
        with LogWriter(tmp_path / "log.mcap", "json", scene=None) as w:
            w.metadata("dominfer.scene", {**SCENE.to_metadata(), key: value})
            w.transforms("/tf", SECOND, blocks(0))
        with pytest.raises(IngestError, match=r"log\.mcap: dominfer\.scene"):
            read_log(tmp_path / "log.mcap")


def test_poses_of_garbage_size_warn_through_no_numpy_warning(tmp_path: Path) -> None:
    import warnings

    with LogWriter(tmp_path / "log.mcap", "protobuf") as w:
        w.transforms("/tf_static", 0, [("world", "camera", (1.5e308, 0.0, 0.0), ID)])
        for k in range(3):
            w.transforms("/tf", k * SECOND, [("camera", "block0", (1.5e308, 0.0, 0.0), ID)])
    with LogWriter(tmp_path / "quaternion.mcap", "protobuf") as w:
        w.transforms("/tf", SECOND, [("world", "block0", (0.0, 0.0, 0.0), (1e200, 0.0, 0.0, 1.0))])
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a RuntimeWarning of numpy fails the test
        log = read_log(tmp_path / "log.mcap")
        x = log.poses.filter(pl.col("frame") == "block0").get_column("x").to_list()
        assert x == [math.inf] * 3  # 1.5e308 + 1.5e308 overflowed
        with pytest.raises(IngestError, match=r"quaternion .* has norm inf"):
            read_log(tmp_path / "quaternion.mcap")
