"""Skills: the motion planner C of every action of the vocabulary, and the runner executing them.

A skill (registered with :meth:`dominfer.plugins.Plugin.skill`: dominfer's own in
:mod:`dominfer.sim.builtin_skills`, a plugin's in its module) takes the motion primitives of the
world (:class:`~dominfer.sim.primitives.Motion`) and the action's arguments, checks the action is
physically possible, finds grasps or placements, solves IK and plans the arm's motion. Planning
happens first, on a copy of the state that is put back: a skill that fails leaves the world as it
was and reports a typed failure. :class:`SkillRunner` then executes the planned segments,
attaching an object at the grasp and releasing it at the placement. Every call is one
motion-planner query.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from dominfer.errors import SimError
from dominfer.logic.action import GroundAction
from dominfer.logic.action_names import skill_name
from dominfer.logic.registry import BUILTIN, Skill, registry
from dominfer.logic.skill_api import SkillFailure
from dominfer.sim import builtin_skills  # noqa: F401  # registers dominfer's own skills
from dominfer.sim.motion import DEFAULT_PLANNER, PLANNERS
from dominfer.sim.primitives import (
    Grasp,
    Motion,
    Move,
    Open,
    Ramp,
    Release,
    Segment,
    SkillFailedError,
    Teleport,
)
from dominfer.sim.world import World

FRAME_HZ = 30  # how often the frame hook sees the world, in sim time
JOINT_SPEED = 1.2  # rad/s of the fastest joint while moving
PROCESS_S = 2.0  # s a wash, a cook, a drawing or a label takes


@dataclass(frozen=True)
class SkillResult:
    """The outcome of one skill call (one motion-planner query)."""

    action: GroundAction
    failure: SkillFailure | None = None
    message: str = ""
    start_ns: int = 0
    end_ns: int = 0
    planning_time_s: float = 0.0
    collision_checks: int = 0

    @property
    def success(self) -> bool:
        """True when the skill ran to its end."""
        return self.failure is None


FrameHook = Callable[[World], None]


def _run_skill(skill: Skill, motion: Motion, action: GroundAction, plugin: str) -> None:
    """Plan ``action`` with ``skill``. A skill fails through the motion primitives (a
    :class:`SkillFailedError`); anything else a plugin's skill raises is a :class:`SimError` naming
    the plugin (dominfer's own skills' errors are bugs and pass through as they are)."""
    try:
        skill(motion, *action.objects)
    except SkillFailedError:
        raise
    except Exception as exc:
        if plugin == BUILTIN:
            raise
        raise SimError(
            f"the skill of {action} (plugin {plugin!r}) raised {type(exc).__name__}: {exc}",
            hint="a skill that cannot run calls motion.fail(SkillFailure.…, message) or "
            "motion.require(condition, message)",
        ) from exc


@dataclass
class SkillRunner:
    """Executes ground actions in a world with the skills, counting motion-planner queries.

    ``on_frame`` is called with the world every 1/``frame_hz`` s of sim time while skills execute
    (a recorder samples the world there); the world's clock advances as the arm moves.
    ``motion_planner`` names the planner of FULL-fidelity paths, one of
    :data:`dominfer.sim.motion.PLANNERS`.
    """

    world: World
    rng: np.random.Generator
    on_frame: FrameHook | None = None
    frame_hz: float = FRAME_HZ
    motion_planner: str = DEFAULT_PLANNER
    queries: int = 0
    results: list[SkillResult] = field(default_factory=list)
    _next_frame_ns: int = 0

    def __post_init__(self) -> None:
        if self.motion_planner not in PLANNERS:
            raise SimError(
                f"unknown motion planner {self.motion_planner!r} (known: {', '.join(PLANNERS)})"
            )

    def execute(self, action: GroundAction) -> SkillResult:
        """Run the skill of ``action``; the world changes only when it succeeds."""
        reg = registry()
        name = skill_name(action.name)
        skill = reg.skills.get(name)
        if skill is None:
            raise SimError(
                f"no skill for action {action.name!r} (known: {', '.join(reg.skills)})",
                hint="register one with plugin.skill(ACTION) in the plugin of the action",
            )
        self.queries += 1
        started = time.perf_counter()
        start_ns = self.world.clock_ns
        planner = Motion(self.world, self.rng, self.motion_planner)
        try:
            with self.world.preserved():
                _run_skill(skill, planner, action, reg.plugin_of("skill", name))
            segments = planner.segments
        except SkillFailedError as failed:
            result = SkillResult(
                action,
                failed.failure,
                failed.message,
                start_ns,
                start_ns,
                time.perf_counter() - started,
                planner.checks,
            )
            self.results.append(result)
            return result
        planning_time = time.perf_counter() - started
        for segment in segments:
            self._run(segment)
        self.world.settle()
        result = SkillResult(
            action,
            None,
            "",
            start_ns,
            self.world.clock_ns,
            planning_time,
            planner.checks,
        )
        self.results.append(result)
        return result

    def idle(self, seconds: float) -> None:
        """Let sim time pass with nothing moving (frames are still sampled)."""
        self._advance_to(self.world.clock_ns + int(seconds * 1e9), lambda _: None)

    def _run(self, segment: Segment) -> None:
        w = self.world
        if isinstance(segment, Grasp):
            w.grasp(segment.name, segment.width)
        elif isinstance(segment, Release):
            w.release()
        elif isinstance(segment, Open):
            w.arm.set_gripper(segment.width)
        elif isinstance(segment, Teleport):
            w.set_pose(segment.name, segment.position, segment.quaternion)
        elif isinstance(segment, Move):
            self._follow(segment.path, None)
        else:
            self._follow(segment.path, segment)

    def _follow(self, path: np.ndarray, ramp: Ramp | None) -> None:
        steps = np.abs(np.diff(path, axis=0)).max(axis=1) if len(path) > 1 else np.zeros(0)
        cumulative = np.concatenate([[0.0], np.cumsum(steps)])
        total = float(cumulative[-1])
        duration = max(total / JOINT_SPEED, PROCESS_S if ramp else 0.25)
        start = self.world.clock_ns
        end = start + int(duration * 1e9)

        def pose_at(t_ns: int) -> None:
            alpha = min(1.0, (t_ns - start) / max(end - start, 1))
            if total > 0:
                s = alpha * total
                i = int(np.searchsorted(cumulative, s, side="right") - 1)
                i = min(i, len(path) - 2)
                local = (s - cumulative[i]) / max(cumulative[i + 1] - cumulative[i], 1e-12)
                self.world.set_arm(path[i] + min(local, 1.0) * (path[i + 1] - path[i]))
            if ramp is not None:
                value = ramp.start + alpha * (ramp.end - ramp.start)
                self.world.set_property(ramp.name, ramp.key, value)

        self._advance_to(end, pose_at)
        self.world.set_arm(path[-1])

    def _advance_to(self, end_ns: int, pose_at: Callable[[int], None]) -> None:
        period = round(1e9 / self.frame_hz)
        while self._next_frame_ns <= end_ns:
            pose_at(self._next_frame_ns)
            self.world.clock_ns = self._next_frame_ns
            if self.on_frame is not None:
                self.on_frame(self.world)
            self._next_frame_ns += period
        pose_at(end_ns)
        self.world.clock_ns = end_ns


__all__ = ["FRAME_HZ", "SkillFailure", "SkillResult", "SkillRunner"]
