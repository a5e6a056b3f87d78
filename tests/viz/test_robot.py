"""The robot in a log's recording: drawn from its URDF, moved by its joint states."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import polars as pl
import pybullet as pb
import pytest

from dominfer.errors import VizError
from dominfer.ingest import IngestConfig, IngestResult
from dominfer.log_format import GRIPPER_FRAME, JointState, SceneInfo, SceneObject
from dominfer.log_writer import LogWriter
from dominfer.viz.log_recording import LOG_TIMELINE, object_entity
from dominfer.viz.recording import LogRecording, VizConfig, write_log_recording
from dominfer.viz.robot import FRAME_PREFIX

from .conftest import Rrd, read_rrd

ROOT = "/world/panda"
LINKS = {f"panda_link{i}" for i in range(8)}
LINKS |= {"panda_hand", "panda_leftfinger", "panda_rightfinger"}
Pose = tuple[tuple[float, ...], tuple[float, ...]]


def _rows(rrd: Rrd, entity: str) -> list[dict[str, Any]]:
    """Every row of ``entity``'s transforms: time (None when static), frames, pose."""
    out = []
    for batch in rrd.batches(entity):
        names = batch.schema.names
        if "Transform3D:child_frame" not in names:
            continue
        n = batch.num_rows

        def column(name: str, default: Any, batch: Any = batch, n: int = n) -> Any:
            if name not in batch.schema.names:
                return [default] * n
            return [default if v is None else v[0] for v in batch.column(name).to_pylist()]

        times = (
            batch.column(LOG_TIMELINE).cast("int64").to_pylist()
            if LOG_TIMELINE in names
            else [None] * n
        )
        rows = zip(
            times,
            column("Transform3D:parent_frame", None),
            column("Transform3D:child_frame", None),
            column("Transform3D:translation", [0.0, 0.0, 0.0]),
            column("Transform3D:quaternion", [0.0, 0.0, 0.0, 1.0]),
            strict=True,
        )
        out += [
            {"t": t, "parent": p, "child": c, "xyz": tuple(xyz), "quat": tuple(q)}
            for t, p, c, xyz, q in rows
        ]
    return out


def _world_poses(rrd: Rrd, t_ns: int) -> dict[str, Pose]:
    """The world pose of every robot frame at ``t_ns``, as the viewer composes it: the URDF's
    static joints, the latest moving-joint transform at or before ``t_ns``, the base."""
    tree: dict[str, tuple[str, Pose]] = {}
    entities = [f"{ROOT}/urdf_joints", f"{ROOT}/base"]
    entities += sorted(e for e in rrd.entities if e.startswith(f"{ROOT}/joints/"))
    for entity in entities:
        rows = sorted(_rows(rrd, entity), key=lambda r: -1 if r["t"] is None else r["t"])
        for row in rows:
            if row["t"] is None or row["t"] <= t_ns:
                tree[row["child"]] = (row["parent"], (row["xyz"], row["quat"]))
    frames: dict[str, Pose] = {"tf#/world": ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0))}

    def world(frame: str) -> Pose:
        if frame not in frames:
            parent, (xyz, quat) = tree[frame]
            position, orientation = pb.multiplyTransforms(*world(parent), xyz, quat)
            frames[frame] = (tuple(position), tuple(orientation))
        return frames[frame]

    return {frame: world(frame) for frame in tree}


@pytest.fixture(scope="module")
def robot_rrd(log_recording: LogRecording) -> Rrd:
    return read_rrd(log_recording.path)


def test_the_arm_is_drawn_from_the_urdf_the_log_carries(
    log_recording: LogRecording, robot_rrd: Rrd
) -> None:
    assert log_recording.summary.robot == "panda"
    assert log_recording.summary.robot_joints == 9
    meshes = {
        e.split("/")[-2]
        for e in robot_rrd.entities
        if e.startswith(f"{ROOT}/visual_geometries/") and robot_rrd.column(e, "Asset3D:blob")
    }
    assert meshes == LINKS
    assert not any("collision_geometries" in e for e in robot_rrd.entities)
    # the links are the robot's, not frames of the world of their own
    assert not any(object_entity(link) in robot_rrd.entities for link in LINKS)


def test_the_arm_moves_on_the_logs_timeline_to_where_the_gripper_is(
    robot_rrd: Rrd, ingested: IngestResult
) -> None:
    log = ingested.log
    states = log.joints.filter(pl.col("joint") == "panda_joint2").sort("t_ns")
    assert robot_rrd.times(f"{ROOT}/joints/panda_joint2", LOG_TIMELINE) == (
        states.get_column("t_ns").to_list()
    )
    first, second = (step.start_ns for step in ingested.trajectory.steps[:2])
    poses = {t: _world_poses(robot_rrd, t) for t in (first, second)}
    hand = FRAME_PREFIX + "panda_hand"
    moved = np.linalg.norm(np.subtract(poses[first][hand][0], poses[second][hand][0]))
    assert moved > 0.05  # the hand is somewhere else when the second action starts
    gripper = log.poses.filter(pl.col("frame") == GRIPPER_FRAME)
    for t, frames in poses.items():
        at = gripper.filter(pl.col("t_ns") <= t).sort("t_ns").row(-1, named=True)
        target = frames[FRAME_PREFIX + "panda_grasptarget"][0]
        np.testing.assert_allclose(target, (at["x"], at["y"], at["z"]), atol=1e-5)


def _urdf(path: Path, joints: tuple[str, ...]) -> Path:
    """A two-link arm of boxes whose revolute joints are named ``joints``."""
    links = "".join(
        f'<link name="l{i}"><visual><geometry><box size="0.1 0.1 0.3"/></geometry></visual></link>'
        for i in range(len(joints) + 1)
    )
    moving = "".join(
        f'<joint name="{name}" type="revolute"><parent link="l{i}"/><child link="l{i + 1}"/>'
        '<origin xyz="0 0 0.3"/><axis xyz="0 1 0"/>'
        '<limit lower="-3" upper="3" effort="1" velocity="1"/></joint>'
        for i, name in enumerate(joints)
    )
    path.write_text(f'<robot name="arm">{links}{moving}</robot>')
    return path


def _bag(path: Path, joints: tuple[str, ...]) -> Path:
    """A real robot's log: a block, the gripper, joint states; no robot description."""
    scene = SceneInfo((SceneObject("red", "block", (0.04, 0.04, 0.04)),))
    pose = ((0.5, 0.0, 0.02), (0.0, 0.0, 0.0, 1.0))
    with LogWriter(path, scene) as log:
        for k in range(10):
            t = k * 100_000_000
            log.write_poses(t, {"red": pose, GRIPPER_FRAME: pose})
            log.write_joint_state(JointState(t, joints, tuple(0.1 * k for _ in joints)))
    return path


def test_a_real_robots_log_is_drawn_with_the_urdf_given(tmp_path: Path) -> None:
    joints = ("shoulder", "elbow")
    bag = _bag(tmp_path / "bag.mcap", joints)
    bare = write_log_recording(bag, tmp_path / "bare.rrd")
    assert bare.summary.robot is None
    assert any("--urdf" in note for note in bare.summary.notes)
    config = VizConfig(urdf=_urdf(tmp_path / "arm.urdf", joints))
    made = write_log_recording(bag, tmp_path / "arm.rrd", config)
    assert (made.summary.robot, made.summary.robot_joints) == ("arm", 2)
    rrd = read_rrd(made.path)
    rows = _rows(rrd, "/world/arm/joints/elbow")
    assert [r["t"] for r in rows] == [k * 100_000_000 for k in range(10)]
    assert {(r["parent"], r["child"]) for r in rows} == {(f"{FRAME_PREFIX}l1", f"{FRAME_PREFIX}l2")}
    assert len({r["quat"] for r in rows}) == 10  # it turns
    assert rrd.column("/world/arm/visual_geometries/l2/visual_0", "Boxes3D:half_sizes")


def test_a_urdf_whose_joints_are_not_the_logs_fails_naming_both(tmp_path: Path) -> None:
    bag = _bag(tmp_path / "bag.mcap", ("shoulder", "elbow"))
    config = VizConfig(urdf=_urdf(tmp_path / "other.urdf", ("shoulder", "wrist")))
    out = tmp_path / "arm.rrd"
    with pytest.raises(VizError) as info:
        write_log_recording(bag, out, config)
    message = str(info.value)
    assert "do not move: elbow" in message or "does not move: elbow" in message
    assert "the log's joints: elbow, shoulder" in message
    assert "the URDF's moving joints: shoulder, wrist" in message
    assert not out.exists()
    with pytest.raises(VizError, match="no such URDF"):
        write_log_recording(bag, out, VizConfig(urdf=tmp_path / "missing.urdf"))


def test_rerun_s_own_import_draws_the_arm_too(stacking_log: Path, tmp_path: Path) -> None:
    made = write_log_recording(stacking_log, tmp_path / "both.rrd", with_import=True)
    rrd = read_rrd(made.path)
    imported = {  # Rerun's import: /robot_description's meshes, found in the log's package
        e.split("/")[-2]
        for e in rrd.entities
        if e.startswith("/panda/visual_geometries/") and rrd.column(e, "Asset3D:blob")
    }
    assert imported == LINKS
    children = {r["child"] for r in _rows(rrd, "/tf")}
    assert {f"panda_link{i}" for i in range(1, 8)} <= children


def test_a_robot_s_ros1_bag_is_drawn_with_the_urdf_given(tmp_path: Path) -> None:
    """viz reads every container ingest reads: the same log as a ROS 1 bag, with a scene file."""
    from dominfer.ingest import read_log
    from dominfer.ingest.scene.scene_file import SceneFile, write_scene
    from tests.ingest.read.bags import content_of, write_container

    joints = ("shoulder", "elbow")
    log = read_log(_bag(tmp_path / "bag.mcap", joints))
    (bag,) = write_container(content_of(log, joints=log.joints), "ros1-bag", tmp_path / "arm.bag")
    scene = write_scene(SceneFile.from_info(log.scene, {}), tmp_path / "scene.yaml")
    config = VizConfig(urdf=_urdf(tmp_path / "arm.urdf", joints), ingest=_with_scene(scene))
    made = write_log_recording(bag, tmp_path / "arm.rrd", config)
    assert made.ids.recording_id.startswith("log-")
    assert (made.summary.robot, made.summary.robot_joints) == ("arm", 2)
    rows = _rows(read_rrd(made.path), "/world/arm/joints/elbow")
    assert len({r["quat"] for r in rows}) == 10  # it turns, from the bag's joint states
    with pytest.raises(VizError, match="reads MCAP files only"):
        write_log_recording(bag, tmp_path / "both.rrd", config, with_import=True)


def _with_scene(scene: Path) -> IngestConfig:
    from dominfer.ingest.scene.scene_file import read_scene, reader_config

    return IngestConfig(reader=reader_config(read_scene(scene)))
