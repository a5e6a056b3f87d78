"""The Franka Panda arm in PyBullet: joints, limits, forward kinematics and inverse kinematics.

:class:`PandaArm` wraps a Panda loaded from pybullet_data's ``franka_panda/panda.urdf``;
:func:`solve_ik` finds joint configurations that put its tool centre point (TCP) at a pose, and
:func:`grasp_down_quaternion` gives the orientation of a top-down grasp. Poses are
``(position, quaternion)`` pairs in the world frame, quaternions in PyBullet's ``xyzw`` order.
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pybullet as p
import pybullet_data
from numpy.typing import ArrayLike

from dominfer.errors import SimError
from dominfer.logic.geometry import ArrayPose, FloatArray

if TYPE_CHECKING:
    from dominfer.sim.collision import CollisionChecker


PANDA_URDF = "franka_panda/panda.urdf"
ARM_JOINT_NAMES = tuple(f"panda_joint{i}" for i in range(1, 8))
FINGER_JOINT_NAMES = ("panda_finger_joint1", "panda_finger_joint2")
TCP_LINK_NAME = "panda_grasptarget"
HAND_LINK_NAME = "panda_hand"
# The grasp target of the Panda URDF sits 10.5 cm along the hand's z axis, between the fingertips.
HAND_TO_TCP = (0.0, 0.0, 0.105)
HOME = (0.0, -math.pi / 4, 0.0, -3 * math.pi / 4, 0.0, math.pi / 2, math.pi / 4)
MAX_GRIPPER_WIDTH = 0.08

POSITION_TOLERANCE = 2e-3  # metres between the reached and the asked TCP position
ORIENTATION_TOLERANCE = math.radians(2.0)  # radians between the reached and asked orientation
_LIMIT_SLACK = 1e-6  # radians past a limit that are clipped off without another refinement
_REFINEMENTS = 4  # calls of PyBullet's IK per attempt, each starting where the last one ended


class PandaArm:
    """A Franka Panda body in a PyBullet client, with its 7 arm joints, 2 fingers and TCP.

    The TCP is the ``panda_grasptarget`` link where the URDF has one, else a point 10.5 cm in
    front of ``panda_hand``. Setting a configuration teleports the joints (``resetJointState``);
    driving the joint motors in a running simulation is the caller's business.
    """

    def __init__(self, client: int, body: int) -> None:
        """Wrap the Panda ``body`` already loaded in ``client``; joints are found by name."""
        self.client = client
        self.body = body
        joints: dict[str, int] = {}
        links: dict[str, int] = {}
        lower: dict[int, float] = {}
        upper: dict[int, float] = {}
        for j in range(p.getNumJoints(body, physicsClientId=client)):
            info = p.getJointInfo(body, j, physicsClientId=client)
            joints[info[1].decode()] = j
            links[info[12].decode()] = j
            lower[j], upper[j] = float(info[8]), float(info[9])
        missing = [n for n in (*ARM_JOINT_NAMES, *FINGER_JOINT_NAMES) if n not in joints]
        if missing or HAND_LINK_NAME not in links:
            raise SimError(
                f"body {body} is not a Franka Panda: it has no "
                f"{', '.join(missing) or HAND_LINK_NAME}"
                f" (load {PANDA_URDF} from pybullet_data, or use PandaArm.load)"
            )
        self.arm_joints: tuple[int, ...] = tuple(joints[n] for n in ARM_JOINT_NAMES)
        self.finger_joints: tuple[int, int] = (
            joints[FINGER_JOINT_NAMES[0]],
            joints[FINGER_JOINT_NAMES[1]],
        )
        if TCP_LINK_NAME in links:
            self.tcp_link = links[TCP_LINK_NAME]
            offset: tuple[float, float, float] = (0.0, 0.0, 0.0)
        else:
            self.tcp_link = links[HAND_LINK_NAME]
            offset = HAND_TO_TCP
        # The TCP in the frame of ``tcp_link``: identity for panda_grasptarget.
        self.tcp_offset: tuple[float, float, float] = offset
        self.lower = _frozen([lower[j] for j in self.arm_joints])
        self.upper = _frozen([upper[j] for j in self.arm_joints])
        self.home = _frozen(HOME)
        # Every joint PyBullet's IK solves for (the fingers too), in its order.
        self._ik_joints = tuple(
            j
            for j in range(p.getNumJoints(body, physicsClientId=client))
            if p.getJointInfo(body, j, physicsClientId=client)[2] != p.JOINT_FIXED
        )
        self._ik_arm_slots = [self._ik_joints.index(j) for j in self.arm_joints]
        self.base_link = p.getBodyInfo(body, physicsClientId=client)[0].decode()

    @classmethod
    def load(
        cls,
        client: int,
        base_position: Sequence[float] = (0.0, 0.0, 0.0),
        base_orientation: Sequence[float] = (0.0, 0.0, 0.0, 1.0),
    ) -> PandaArm:
        """Load pybullet_data's Panda with a fixed base, at home with the gripper open."""
        path = Path(pybullet_data.getDataPath()) / PANDA_URDF
        body = p.loadURDF(
            str(path),
            basePosition=list(base_position),
            baseOrientation=list(base_orientation),
            useFixedBase=True,
            physicsClientId=client,
        )
        arm = cls(client, body)
        arm.set_configuration(arm.home)
        arm.set_gripper(MAX_GRIPPER_WIDTH)
        return arm

    @property
    def dof(self) -> int:
        """Number of arm joints (7)."""
        return len(self.arm_joints)

    def set_configuration(self, q: ArrayLike) -> None:
        """Teleport the 7 arm joints to ``q`` (radians), at rest; limits are not checked."""
        values = self.validated(q, "q")
        p.resetJointStatesMultiDof(
            self.body,
            self.arm_joints,
            [[float(v)] for v in values],
            physicsClientId=self.client,
        )

    def configuration(self) -> FloatArray:
        """The 7 arm joint positions now, in radians."""
        states = p.getJointStates(self.body, self.arm_joints, physicsClientId=self.client)
        return np.array([s[0] for s in states], dtype=np.float64)

    def set_gripper(self, width: float) -> None:
        """Teleport both fingers so that they stand ``width`` metres apart (0 to 0.08)."""
        if not 0.0 <= width <= MAX_GRIPPER_WIDTH + 1e-9:
            raise SimError(f"gripper width {width} m is outside [0, {MAX_GRIPPER_WIDTH}] m")
        half = min(width, MAX_GRIPPER_WIDTH) / 2
        for j in self.finger_joints:
            p.resetJointState(self.body, j, half, physicsClientId=self.client)

    def gripper_width(self) -> float:
        """The distance between the fingers now, in metres."""
        states = p.getJointStates(self.body, self.finger_joints, physicsClientId=self.client)
        return float(states[0][0] + states[1][0])

    @property
    def state_joints(self) -> tuple[str, ...]:
        """The joints of :meth:`joint_positions`: the 7 arm joints, then the 2 fingers."""
        return (*ARM_JOINT_NAMES, *FINGER_JOINT_NAMES)

    def joint_positions(self) -> tuple[float, ...]:
        """The positions of :attr:`state_joints` now: radians, then metres."""
        joints = (*self.arm_joints, *self.finger_joints)
        states = p.getJointStates(self.body, joints, physicsClientId=self.client)
        return tuple(float(s[0]) for s in states)

    def base_pose(self) -> ArrayPose:
        """The world pose of the base link's URDF frame (PyBullet reports its centre of mass)."""
        com = p.getBasePositionAndOrientation(self.body, physicsClientId=self.client)
        inertial = p.getDynamicsInfo(self.body, -1, physicsClientId=self.client)[3:5]
        position, quaternion = p.multiplyTransforms(*com, *p.invertTransform(*inertial))
        return np.array(position, dtype=np.float64), np.array(quaternion, dtype=np.float64)

    def tcp_pose(self) -> ArrayPose:
        """The TCP's world position and xyzw quaternion in the current configuration."""
        state = p.getLinkState(
            self.body, self.tcp_link, computeForwardKinematics=True, physicsClientId=self.client
        )
        position, quaternion = state[4], state[5]
        if self.tcp_offset != (0.0, 0.0, 0.0):
            position, quaternion = p.multiplyTransforms(
                position, quaternion, self.tcp_offset, (0, 0, 0, 1), physicsClientId=self.client
            )
        return np.array(position, dtype=np.float64), np.array(quaternion, dtype=np.float64)

    def within_limits(self, q: ArrayLike) -> bool:
        """Whether every joint of ``q`` lies within its URDF limits."""
        values = self.validated(q, "q")
        return bool(np.all(values >= self.lower) and np.all(values <= self.upper))

    def sample_configuration(self, rng: np.random.Generator) -> FloatArray:
        """A configuration drawn uniformly within the joint limits."""
        return rng.uniform(self.lower, self.upper)

    @contextmanager
    def preserving_state(self) -> Iterator[None]:
        """Restore the arm joints and the fingers on leaving the block."""
        q = self.configuration()
        fingers = p.getJointStates(self.body, self.finger_joints, physicsClientId=self.client)
        try:
            yield
        finally:
            self.set_configuration(q)
            for j, state in zip(self.finger_joints, fingers, strict=True):
                p.resetJointState(self.body, j, state[0], physicsClientId=self.client)

    def validated(self, q: ArrayLike, name: str = "q") -> FloatArray:
        """``q`` as a float64 array of shape (7,); SimError unless it is 7 finite numbers."""
        values = np.asarray(q, dtype=np.float64)
        if values.shape != (self.dof,) or not np.all(np.isfinite(values)):
            raise SimError(f"{name} must be {self.dof} finite joint angles, got {values!r}")
        return values

    def _tcp_link_target(self, position: FloatArray, quaternion: FloatArray) -> ArrayPose:
        """The pose of ``tcp_link`` that puts the TCP at the given pose."""
        if self.tcp_offset == (0.0, 0.0, 0.0):
            return position, quaternion
        inv_pos, inv_quat = p.invertTransform(self.tcp_offset, (0, 0, 0, 1))
        pos, quat = p.multiplyTransforms(
            position, quaternion, inv_pos, inv_quat, physicsClientId=self.client
        )
        return np.array(pos, dtype=np.float64), np.array(quat, dtype=np.float64)


def grasp_down_quaternion(yaw: float = 0.0) -> FloatArray:
    """The xyzw quaternion of a top-down grasp: TCP z axis pointing down (world -z).

    The TCP x axis points along ``(cos yaw, sin yaw, 0)``; the fingers close along the TCP y axis,
    ``(sin yaw, -cos yaw, 0)``. ``yaw = 0`` is the orientation of the Panda's home configuration;
    ``yaw`` and ``yaw + pi`` give the same grasp with the fingers swapped.
    """
    # Rz(yaw) * Rx(pi) in closed form.
    return np.array([math.cos(yaw / 2), math.sin(yaw / 2), 0.0, 0.0], dtype=np.float64)


def orientation_error(q1: ArrayLike, q2: ArrayLike) -> float:
    """The angle in radians of the rotation between two xyzw quaternions."""
    a = np.asarray(q1, dtype=np.float64)
    b = np.asarray(q2, dtype=np.float64)
    dot = abs(float(np.dot(a, b))) / (float(np.linalg.norm(a)) * float(np.linalg.norm(b)))
    return 2.0 * math.acos(min(1.0, dot))


def solve_ik(
    arm: PandaArm,
    position: ArrayLike,
    quaternion: ArrayLike,
    *,
    attempts: int = 20,
    rng: np.random.Generator,
    seed_q: ArrayLike | None = None,
    checker: CollisionChecker | None = None,
) -> FloatArray | None:
    """A configuration that puts the TCP at ``position``/``quaternion``, or None if none is found.

    The first attempt starts from ``seed_q`` (default: the arm's configuration now), every later
    one from a configuration drawn from ``rng``, so the answer is a function of the seed. A
    solution is returned only when forward kinematics puts the TCP within 2 mm and 2° of the
    target, every joint lies within its limits and, when ``checker`` is given, the configuration is
    collision-free. The arm (and a checker's attached body) is left as it was found.
    """
    if attempts < 1:
        raise SimError(f"attempts must be at least 1, got {attempts}")
    target_pos = np.asarray(position, dtype=np.float64)
    target_quat = np.asarray(quaternion, dtype=np.float64)
    if target_pos.shape != (3,) or not np.all(np.isfinite(target_pos)):
        raise SimError(f"position must be 3 finite numbers, got {target_pos!r}")
    norm = float(np.linalg.norm(target_quat)) if target_quat.shape == (4,) else 0.0
    if not np.isfinite(norm) or abs(norm - 1.0) > 1e-3:
        raise SimError(f"quaternion must be a unit xyzw quaternion, got {target_quat!r}")
    target_quat = target_quat / norm
    if checker is not None and checker.arm is not arm:
        raise SimError("the collision checker was built for another arm")
    link_pos, link_quat = arm._tcp_link_target(target_pos, target_quat)
    first = arm.configuration() if seed_q is None else arm.validated(seed_q, "seed_q")
    state = checker.preserving_state() if checker is not None else arm.preserving_state()
    with state:
        for attempt in range(attempts):
            start = first if attempt == 0 else arm.sample_configuration(rng)
            q = _ik_attempt(arm, link_pos, link_quat, target_pos, target_quat, start)
            if q is not None and (checker is None or not checker.in_collision(q)):
                return q
    return None


def _ik_attempt(
    arm: PandaArm,
    link_pos: FloatArray,
    link_quat: FloatArray,
    target_pos: FloatArray,
    target_quat: FloatArray,
    start: FloatArray,
) -> FloatArray | None:
    """One IK restart from ``start``: a verified, within-limits solution or None."""
    # PyBullet's null-space IK (with limits and rest poses) converges far less often than its
    # plain damped least squares; limits are enforced here instead, by wrapping and clipping.
    q = start
    for _ in range(_REFINEMENTS):
        arm.set_configuration(q)
        solution = p.calculateInverseKinematics(
            arm.body,
            arm.tcp_link,
            link_pos.tolist(),
            link_quat.tolist(),
            maxNumIterations=100,
            residualThreshold=1e-6,
            physicsClientId=arm.client,
        )
        q = _wrap_into_limits(np.array(solution, dtype=np.float64)[arm._ik_arm_slots], arm)
        inside = bool(
            np.all(q >= arm.lower - _LIMIT_SLACK) and np.all(q <= arm.upper + _LIMIT_SLACK)
        )
        q = np.clip(q, arm.lower, arm.upper)
        arm.set_configuration(q)
        reached_pos, reached_quat = arm.tcp_pose()
        if (
            inside
            and float(np.linalg.norm(reached_pos - target_pos)) < POSITION_TOLERANCE
            and orientation_error(reached_quat, target_quat) < ORIENTATION_TOLERANCE
        ):
            return q
    return None


def _wrap_into_limits(q: FloatArray, arm: PandaArm) -> FloatArray:
    """``q`` with each angle shifted by whole turns into its limits where a shift gets it there."""
    two_pi = 2.0 * math.pi
    shifted = q + np.ceil((arm.lower - q) / two_pi) * two_pi
    inside = (shifted >= arm.lower) & (shifted <= arm.upper)
    return np.where(inside, shifted, q)


def _frozen(values: Sequence[float] | FloatArray) -> FloatArray:
    """A read-only float64 copy of ``values``."""
    array = np.array(values, dtype=np.float64)
    array.setflags(write=False)
    return array
