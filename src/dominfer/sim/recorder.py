"""The simulator's recorder: one rollout as an MCAP file in the dominfer log format."""

from __future__ import annotations

from dominfer.errors import SimError
from dominfer.log_format import WORLD_FRAME, JointState
from dominfer.log_writer import Compression, LogWriter, best_compression
from dominfer.sim.ik import PandaArm
from dominfer.sim.robot_description import link_transforms, panda_description, panda_joints


class McapRecorder(LogWriter):
    """Records one rollout into an MCAP file, atomically (see :class:`LogWriter`); bad values
    given to it are :class:`SimError`.

    The arm is recorded with :meth:`write_robot` once, then :meth:`write_arm_state` at every
    pose sample (see :mod:`dominfer.log_format`, "The robot").
    """

    error = SimError

    def write_robot(self, arm: PandaArm, t_ns: int) -> None:
        """The arm's description (``/robot_description`` and the URDF's package as
        attachments) and, on ``/tf_static``, its base's pose in the world and its fixed joints,
        at ``t_ns``."""
        self.write_robot_description(panda_description(), t_ns)
        base = arm.base_pose()
        fixed = tuple(j for j in panda_joints() if not j.moving)
        self.write_link_transforms(
            t_ns,
            [(WORLD_FRAME, arm.base_link, base), *link_transforms(fixed, {})],
            static=True,
        )

    def write_arm_state(self, t_ns: int, arm: PandaArm) -> None:
        """The arm at ``t_ns``: its joint positions on ``/joint_states``, and its moving links
        in a ``/tf`` message of their own."""
        names, positions = arm.state_joints, arm.joint_positions()
        self.write_joint_state(JointState(t_ns, names, positions))
        moving = tuple(j for j in panda_joints() if j.moving)
        positions_of = dict(zip(names, positions, strict=True))
        self.write_link_transforms(t_ns, link_transforms(moving, positions_of))


__all__ = ["Compression", "McapRecorder", "best_compression"]
