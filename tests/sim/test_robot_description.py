"""The Panda as a log carries it: its drawing URDF and meshes, and its links' transforms."""

from __future__ import annotations

import math
import struct
import xml.etree.ElementTree as ET
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pybullet as p
import pybullet_data
import pytest

from dominfer.errors import SimError
from dominfer.logic.geometry import Pose
from dominfer.sim.ik import PANDA_URDF, PandaArm
from dominfer.sim.robot_description import (
    PACKAGE,
    link_transforms,
    obj_to_stl,
    panda_description,
    panda_joints,
)


@pytest.fixture(scope="module")
def client() -> Iterator[int]:
    cid = p.connect(p.DIRECT)
    yield cid
    p.disconnect(cid)


def test_the_description_draws_every_link_with_a_mesh_it_carries() -> None:
    description = panda_description()
    assert description.package == PACKAGE and description.urdf_name == "panda.urdf"
    root = ET.fromstring(description.urdf)
    source = ET.parse(Path(pybullet_data.getDataPath()) / PANDA_URDF).getroot()
    assert [j.get("name") for j in root.findall("joint")] == [
        j.get("name") for j in source.findall("joint")
    ]
    for link, original in zip(root.findall("link"), source.findall("link"), strict=True):
        assert link.get("name") == original.get("name")
        assert link.find("collision") is None  # for drawing only
        assert len(link.findall("visual")) == len(original.findall("collision"))
    uris = [m.get("filename", "") for m in root.iter("mesh")]
    assert uris and all(u.startswith(f"package://{PACKAGE}/meshes/") for u in uris)
    assert {u.removeprefix(description.uri_prefix) for u in uris} == set(description.meshes)
    triangles = 0
    for data in description.meshes.values():
        (count,) = struct.unpack_from("<I", data, 80)
        assert len(data) == 84 + 50 * count
        triangles += count
    assert 3000 < triangles < 4000  # the collision meshes, not the 100k-triangle visual ones
    assert sum(len(d) for d in description.meshes.values()) < 250_000


def test_obj_polygons_become_stl_triangles() -> None:
    text = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvn 0 0 1\nf 1//1 2//1 3//1 4//1\nf -4 -3 -2\n"
    data = obj_to_stl(text, "quad")
    assert data[:14] == b"dominfer: quad"
    (count,) = struct.unpack_from("<I", data, 80)
    assert count == 3  # the quad fanned into two, and one triangle by negative indices
    records = np.frombuffer(
        data, dtype=[("n", "<f4", 3), ("v", "<f4", (3, 3)), ("a", "<u2")], offset=84
    )
    np.testing.assert_array_equal(records["n"], [[0, 0, 1]] * 3)
    np.testing.assert_array_equal(records["v"][1], [[0, 0, 0], [1, 1, 0], [0, 1, 0]])
    with pytest.raises(SimError, match="no faces"):
        obj_to_stl("v 0 0 0\n", "empty")


def _world_frames(base: Pose, transforms: list[tuple[str, str, Pose]]) -> dict[str, Pose]:
    frames = {"panda_link0": base}
    for parent, child, (xyz, quat) in transforms:
        position, orientation = p.multiplyTransforms(*frames[parent], xyz, quat)
        frames[child] = (tuple(position), tuple(orientation))  # type: ignore[assignment]
    return frames


def test_joint_transforms_chain_to_pybullets_link_frames(client: int) -> None:
    base = ((0.1, -0.2, 0.05), (0.0, 0.0, math.sin(0.2), math.cos(0.2)))
    arm = PandaArm.load(client, *base)
    rng = np.random.default_rng(4)
    arm.set_configuration(arm.sample_configuration(rng))
    arm.set_gripper(0.05)
    position, quaternion = arm.base_pose()
    np.testing.assert_allclose(position, base[0], atol=1e-9)
    positions = dict(zip(arm.state_joints, arm.joint_positions(), strict=True))
    frames = _world_frames(
        (tuple(position), tuple(quaternion)),  # type: ignore[arg-type]
        link_transforms(panda_joints(), positions),
    )
    for j in range(p.getNumJoints(arm.body, physicsClientId=client)):
        state = p.getLinkState(arm.body, j, computeForwardKinematics=True, physicsClientId=client)
        name = p.getJointInfo(arm.body, j, physicsClientId=client)[12].decode()
        np.testing.assert_allclose(frames[name][0], state[4], atol=1e-6, err_msg=name)
        dot = abs(float(np.dot(frames[name][1], state[5])))
        assert dot == pytest.approx(1.0, abs=1e-6), name  # PyBullet's own are off by 3e-8
    tcp, _ = arm.tcp_pose()
    np.testing.assert_allclose(frames["panda_grasptarget"][0], tcp, atol=1e-6)


def test_a_zero_of_the_joints_geometry_is_a_signless_zero() -> None:
    # proto3 leaves +0.0 out of a message but writes -0.0, so a sign would change its layout
    joints = {j.name: j for j in panda_joints()}
    for name, q in (("panda_joint1", -0.7), ("panda_joint2", -1.1), ("panda_finger_joint2", 0.0)):
        xyz, quat = joints[name].transform(q)
        zeros = [v for v in (*xyz, *quat) if v == 0.0]
        assert zeros and all(math.copysign(1.0, v) == 1.0 for v in zeros), name
