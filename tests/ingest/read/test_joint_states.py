"""The MCAP reader's joint table (``IngestedLog.joints``), and a robot's links in a log's ``/tf``:
frames the reader resolves like any other, never objects of the scene."""

from __future__ import annotations

from pathlib import Path

import polars as pl
import pytest
from polars.testing import assert_frame_equal

from dominfer.errors import IngestError
from dominfer.ingest import ingest
from dominfer.ingest.read.mcap_reader import read_log
from dominfer.ingest.tables import JOINT_SCHEMA
from dominfer.log_format import (
    GRIPPER_FRAME,
    JOINT_STATES_TOPIC,
    WORLD_FRAME,
    JointState,
    SceneInfo,
    SceneObject,
)
from dominfer.log_writer import LogWriter
from dominfer.rollout.demonstrator import record_demo

PERIOD_NS = 33_333_333
NAMES = ("shoulder", "elbow")
SCENE = SceneInfo((SceneObject("red", "block", (0.04, 0.04, 0.04)),))
STILL = ((0.5, 0.0, 0.02), (0.0, 0.0, 0.0, 1.0))


def write(path: Path, states: list[JointState], *, raw: bytes | None = None) -> Path:
    with LogWriter(path, SCENE) as log:
        for i in range(5):
            log.write_poses(i * PERIOD_NS, {"red": STILL, GRIPPER_FRAME: STILL})
        for state in states:
            log.write_joint_state(state)
        if raw is not None:
            log._write_cdr(JOINT_STATES_TOPIC, "sensor_msgs/msg/JointState", "", 9, raw)
    return path


def test_joint_states_read_into_the_joint_table(tmp_path: Path) -> None:
    states = [JointState(i * PERIOD_NS, NAMES, (0.1 * i, -0.2 * i)) for i in range(4)]
    joints = read_log(write(tmp_path / "a.mcap", states)).joints
    expected = pl.DataFrame(
        {
            "t_ns": [i * PERIOD_NS for i in range(4)] * 2,
            "joint": ["elbow"] * 4 + ["shoulder"] * 4,
            "position": [-0.2 * i for i in range(4)] + [0.1 * i for i in range(4)],
        },
        schema=JOINT_SCHEMA,
    )
    assert_frame_equal(joints, expected)


def test_a_log_without_joint_states_has_an_empty_joint_table(tmp_path: Path) -> None:
    joints = read_log(write(tmp_path / "a.mcap", [])).joints
    assert joints.height == 0 and joints.schema == pl.Schema(JOINT_SCHEMA)


def test_a_malformed_joint_state_is_an_error_that_says_where(tmp_path: Path) -> None:
    path = write(tmp_path / "a.mcap", [], raw=b"\x00\x01\x00\x00\x01")
    with pytest.raises(IngestError, match=rf"{JOINT_STATES_TOPIC}.*not a CDR") as info:
        read_log(path)
    assert info.value.time_ns == 9


def test_the_arms_links_are_frames_not_objects(tmp_path: Path) -> None:
    demo = record_demo("stacking", 2, 0, tmp_path / "demo.mcap")
    result = ingest(demo.path)
    log = result.log
    assert log.warnings == ()  # the links neither warn nor count as missing objects
    links = {f for f in log.frames if f.startswith("panda_")}
    assert {"panda_link0", "panda_link7", "panda_hand"} <= links
    assert not links & set(log.scene.names)
    objects = set(log.scene.names)
    atoms = result.series.atoms
    assert atoms and all(set(a.objects) <= objects for a in atoms)
    assert {a.predicate for a in demo.problem.goal} <= {a.predicate for a in atoms}
    assert log.joints.get_column("joint").n_unique() == 9
    assert log.joints.height == 9 * demo.frames
    # the link frames reach the world through the arm's chain: the hand's grasp target is the
    # gripper the log records
    grip = log.poses.filter(pl.col("frame") == GRIPPER_FRAME).sort("t_ns")
    target = log.poses.filter(pl.col("frame") == "panda_grasptarget").sort("t_ns")
    assert grip.get_column("t_ns").to_list() == target.get_column("t_ns").to_list()
    for axis in "xyz":
        gap = (grip.get_column(axis) - target.get_column(axis)).abs().max()
        assert gap < 1e-6  # type: ignore[operator]
    assert WORLD_FRAME not in log.frames
