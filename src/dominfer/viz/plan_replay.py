"""Execute a plan in simulation and keep the poses, for showing a validation problem's solution.

:func:`replay_plan` builds the PyBullet world of a :class:`~dominfer.logic.tasks.TaskProblem` (as
the TAMP validator does), runs the plan's steps with the skills at kinematic fidelity, and samples
every object's pose, the gripper's pose and its width at a fixed rate of sim time. A step that
fails physically ends the replay there; the goal is then checked in the simulated state, as the
classifiers see it.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from dominfer.log_format import GRIPPER_FRAME
from dominfer.logic.action import GroundAction
from dominfer.logic.task_problem import TaskProblem
from dominfer.logic.vocabulary import Vocabulary
from dominfer.sim.skills import SkillRunner
from dominfer.sim.world import Fidelity, World

PAUSE_S = 0.2  # sim time between two steps and at both ends, as in a demonstration


@dataclass(frozen=True)
class ReplayStep:
    """One plan step as it ran in the replay."""

    action: GroundAction
    start_ns: int
    end_ns: int
    success: bool
    message: str = ""  # why it failed


@dataclass(frozen=True, eq=False)
class Replay:
    """The sampled poses of one plan execution.

    ``frames`` are the objects' names then ``gripper``; ``t_ns`` (T,) sim time; ``positions``
    (T, F, 3) and ``quaternions`` (T, F, 4, xyzw) in the world frame; ``gripper_width`` (T,).
    """

    frames: tuple[str, ...]
    t_ns: NDArray[np.int64]
    positions: NDArray[np.float64]
    quaternions: NDArray[np.float64]
    gripper_width: NDArray[np.float64]
    steps: tuple[ReplayStep, ...]
    goal_reached: bool
    unmet: tuple[str, ...] = field(default=())  # goal atoms that do not hold at the end

    @property
    def complete(self) -> bool:
        """True when every step of the plan ran."""
        return all(s.success for s in self.steps)


class _Sampler:
    """The skill runner's frame hook: the poses and the gripper width at each frame."""

    def __init__(self, frames: tuple[str, ...]) -> None:
        self.frames = frames
        self.t_ns: list[int] = []
        self.positions: list[NDArray[np.float64]] = []
        self.quaternions: list[NDArray[np.float64]] = []
        self.width: list[float] = []

    def __call__(self, world: World) -> None:
        poses = world.poses()
        self.t_ns.append(world.clock_ns)
        self.positions.append(np.array([poses[f][0] for f in self.frames], dtype=np.float64))
        self.quaternions.append(np.array([poses[f][1] for f in self.frames], dtype=np.float64))
        self.width.append(float(world.arm.gripper_width()))


def replay_plan(
    problem: TaskProblem,
    plan: Sequence[GroundAction],
    *,
    rate_hz: float = 30.0,
    seed: int = 0,
    vocabulary: Vocabulary | None = None,
) -> Replay:
    """Run ``plan`` on ``problem``'s world at kinematic fidelity, sampled at ``rate_hz``."""
    vocab = vocabulary or Vocabulary.default()
    frames = (*(o.name for o in problem.objects), GRIPPER_FRAME)
    sampler = _Sampler(frames)
    steps: list[ReplayStep] = []
    with World(problem, Fidelity.KINEMATIC) as world:
        runner = SkillRunner(world, np.random.default_rng(seed), on_frame=sampler, frame_hz=rate_hz)
        runner.idle(PAUSE_S)
        for step in plan:
            result = runner.execute(step)
            message = "" if result.success else _failure(result.failure, result.message)
            end = max(result.end_ns, result.start_ns + 1)
            steps.append(ReplayStep(step, result.start_ns, end, result.success, message))
            if not result.success:
                break
            runner.idle(PAUSE_S)
        runner.idle(PAUSE_S)
        final = world.state(vocab)
    unmet = tuple(sorted(str(a) for a in problem.goal - final))
    return Replay(
        frames,
        np.asarray(sampler.t_ns, dtype=np.int64),
        np.asarray(sampler.positions, dtype=np.float64).reshape(-1, len(frames), 3),
        np.asarray(sampler.quaternions, dtype=np.float64).reshape(-1, len(frames), 4),
        np.asarray(sampler.width, dtype=np.float64),
        tuple(steps),
        not unmet,
        unmet,
    )


def _failure(kind: object, message: str) -> str:
    name = getattr(kind, "value", str(kind))
    return f"{name}: {message}" if message else str(name)
