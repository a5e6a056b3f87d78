"""The scripted demonstrator: plan with a task's reference domain, execute with skills, record MCAP.

A demonstration samples a problem and runs the one plan-and-execute loop
(:func:`~dominfer.planning.execute.plan_and_execute`) with the task's hand-written reference
domain, while a recorder writes the rollout at a fixed rate of sim time in the log format of
:mod:`dominfer.log_format`, with the logical state before and after every step. A rollout whose
goal does not hold at the end, in the continuous state as the classifiers see it, is an error:
no file is written for it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from dominfer.errors import SimError
from dominfer.log_format import (
    GRIPPER_FRAME,
    GRIPPER_WIDTH,
    PLUGINS_EXTRA,
    ActionLabel,
    PropertySample,
    SceneInfo,
    SceneObject,
)
from dominfer.logic.action import GroundAction, State
from dominfer.logic.action_names import skill_action
from dominfer.logic.geometry import quaternion_multiply
from dominfer.logic.plan import Plan
from dominfer.logic.plugin_loading import plugins_for, plugins_text
from dominfer.logic.task_problem import TaskProblem
from dominfer.logic.tasks import sample_problem, task
from dominfer.logic.vocabulary import Vocabulary
from dominfer.planning.execute import TampConfig, plan_and_execute
from dominfer.sim.motion import DEFAULT_PLANNER, PLANNERS
from dominfer.sim.recorder import McapRecorder
from dominfer.sim.skills import SkillResult, SkillRunner
from dominfer.sim.world import Fidelity, World


@dataclass(frozen=True)
class DemoConfig:
    """How a demonstration is run and recorded."""

    # Skill execution: KINEMATIC (IK at key poses) or FULL (RRT-Connect paths, physics settling).
    fidelity: Fidelity = Fidelity.KINEMATIC
    # Recording rate in samples per second of sim time.
    rate_hz: float = 30.0
    # Write action labels on /actions; False imitates a human demonstration.
    labels: bool = True
    # Standard deviation of the position noise added to recorded object poses, metres.
    pose_noise_m: float = 0.0
    # Standard deviation of the orientation noise added to recorded object poses, degrees.
    pose_noise_deg: float = 0.0
    # Probability that a /tf message is dropped, as a lossy tracker would.
    drop_rate: float = 0.0
    # Sim time recorded before the first and after the last action, seconds.
    idle_s: float = 0.5
    # Sim time the robot rests between two actions, seconds: the states around an action are
    # then seen in whole frames, as a tracker would see a person pause.
    pause_s: float = 0.2
    # Wall-clock limit of the task planner, seconds.
    planner_timeout_s: float = 60.0
    # Replans allowed after a motion failure (0: a failed step fails the demonstration).
    max_replans: int = 0
    # The OMPL planner of FULL-fidelity arm paths (see dominfer.sim.motion.PLANNERS).
    motion_planner: str = DEFAULT_PLANNER

    def __post_init__(self) -> None:
        if not (self.rate_hz > 0 and math.isfinite(self.rate_hz)):
            raise SimError(f"rate_hz must be a positive number, got {self.rate_hz}")
        for name in ("pose_noise_m", "pose_noise_deg", "idle_s", "pause_s"):
            value = getattr(self, name)
            if not (value >= 0 and math.isfinite(value)):
                raise SimError(f"{name} must be a number >= 0, got {value}")
        if not 0.0 <= self.drop_rate < 1.0:
            raise SimError(f"drop_rate must lie in [0, 1), got {self.drop_rate}")
        if self.max_replans < 0:
            raise SimError(f"max_replans must be >= 0, got {self.max_replans}")
        if self.motion_planner not in PLANNERS:
            raise SimError(
                f"unknown motion planner {self.motion_planner!r}",
                hint=f"known: {', '.join(PLANNERS)}",
            )


@dataclass(frozen=True)
class DemoStep:
    """One executed step of a demonstration: the action, when it ran, and the logical state just
    before it started and just after it ended."""

    action: GroundAction  # as the skill ran it (variant suffixes of the reference domain removed)
    start_ns: int
    end_ns: int
    pre: State
    post: State
    pre_unknown: State = frozenset()  # atoms not observed before the step (none in simulation)
    post_unknown: State = frozenset()  # atoms not observed after it


@dataclass(frozen=True)
class DemoResult:
    """What a recorded demonstration did: its problem, plan, steps and where the log is."""

    path: Path
    problem: TaskProblem
    plan: Plan
    transitions: tuple[DemoStep, ...]  # the executed steps, in order
    final_state: State
    duration_ns: int
    frames: int
    skill_results: tuple[SkillResult, ...] = field(repr=False)

    @property
    def queries(self) -> int:
        """Motion-planner queries issued (one per skill call)."""
        return len(self.skill_results)


def scene_info(problem: TaskProblem, extra: dict[str, str] | None = None) -> SceneInfo:
    """The ``dominfer.scene`` metadata of a problem; its ``extra`` names the plugins (other than
    dominfer's own) whose task and object types it has."""
    facts = dict(extra or {})
    plugins = plugins_for(problem.task, (o.type for o in problem.objects))
    if plugins:
        facts[PLUGINS_EXTRA] = plugins_text(plugins)
    return SceneInfo(
        tuple(SceneObject(o.name, o.type, o.size, o.color, o.fixture) for o in problem.objects),
        task=problem.task,
        seed=problem.seed,
        extra=facts,
    )


def record_demo(
    task_name: str,
    n_objects: int,
    seed: int,
    out: str | Path,
    config: DemoConfig | None = None,
    vocabulary: Vocabulary | None = None,
) -> DemoResult:
    """Sample a problem, plan it with the reference domain, execute it and record it to ``out``."""
    cfg = config or DemoConfig()
    vocab = vocabulary or Vocabulary.default()
    problem = sample_problem(task_name, n_objects, seed)
    domain = task(task_name).reference_domain()
    rng = np.random.default_rng([seed, n_objects, 7])
    extra = {"fidelity": cfg.fidelity.value, "rate_hz": f"{cfg.rate_hz:g}"}
    loop = TampConfig(
        fidelity=cfg.fidelity,
        timeout_s=math.inf,
        max_replans=cfg.max_replans,
        planner_timeout_s=cfg.planner_timeout_s,
        motion_planner=cfg.motion_planner,
    )
    path = Path(out)
    with (
        World(problem, cfg.fidelity) as world,
        McapRecorder(path, scene_info(problem, extra)) as rec,
    ):
        rec.write_robot(world.arm, world.clock_ns)
        recorder = _FrameWriter(rec, cfg, rng)
        runner = SkillRunner(
            world, rng, on_frame=recorder, frame_hz=cfg.rate_hz, motion_planner=cfg.motion_planner
        )
        runner.idle(cfg.idle_s)
        steps = _Steps(runner, vocab, cfg, rec)
        outcome = plan_and_execute(domain, problem, runner, vocab, loop, observer=steps)
        if not outcome.success:
            raise SimError(
                f"the {task_name} demo (seed {seed}) with the reference domain {domain.name} "
                f"failed in simulation: {outcome.describe()}"
            )
        runner.idle(cfg.idle_s)
        final = world.state(vocab)
        unmet = problem.goal - final
        if unmet:
            raise SimError(
                f"{task_name} demo (seed {seed}) ended with its goal unmet: "
                + ", ".join(sorted(map(str, unmet)))
            )
        duration = world.clock_ns
    return DemoResult(
        path,
        problem,
        Plan(outcome.plan),
        tuple(steps.transitions),
        final,
        duration,
        recorder.frames,
        tuple(runner.results),
    )


class _Steps:
    """The loop's observer: pauses between steps, keeps the transitions, writes the labels."""

    def __init__(
        self, runner: SkillRunner, vocabulary: Vocabulary, config: DemoConfig, rec: McapRecorder
    ) -> None:
        self.runner = runner
        self.vocabulary = vocabulary
        self.config = config
        self.recorder = rec
        self.transitions: list[DemoStep] = []
        self._pre: State = frozenset()

    def before_step(self, index: int, step: GroundAction) -> None:
        if index:
            self.runner.idle(self.config.pause_s)
        self._pre = self.runner.world.state(self.vocabulary)

    def after_step(self, index: int, step: GroundAction, result: SkillResult) -> None:
        post = self.runner.world.state(self.vocabulary)
        action = skill_action(step)
        end = max(result.end_ns, result.start_ns + 1)
        self.transitions.append(DemoStep(action, result.start_ns, end, self._pre, post))
        if self.config.labels:
            self.recorder.write_action(ActionLabel.from_action(action, result.start_ns, end))


class _FrameWriter:
    """The runner's frame hook: writes poses (with tracker noise and drops), the arm's joint
    states and links, and properties."""

    def __init__(self, recorder: McapRecorder, config: DemoConfig, rng: np.random.Generator):
        self.recorder = recorder
        self.config = config
        self.rng = rng
        self.frames = 0

    def __call__(self, world: World) -> None:
        t = world.clock_ns
        cfg = self.config
        self.frames += 1
        poses = {}
        for name, (pos, quat) in world.poses().items():
            if name != GRIPPER_FRAME and not world.obj(name).fixture:
                pos, quat = self._noisy(pos, quat)
            poses[name] = (pos, quat)
        if cfg.drop_rate == 0.0 or self.rng.random() >= cfg.drop_rate:
            self.recorder.write_poses(t, poses)
        self.recorder.write_arm_state(t, world.arm)  # the robot's own state is never dropped
        values: dict[str, dict[str, float]] = {
            name: dict(props) for name, props in world.properties.items() if props
        }
        values[GRIPPER_FRAME] = {GRIPPER_WIDTH: world.arm.gripper_width()}
        self.recorder.write_properties(PropertySample(t, values))

    def _noisy(self, pos: np.ndarray, quat: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        cfg = self.config
        if cfg.pose_noise_m > 0:
            pos = pos + self.rng.normal(0.0, cfg.pose_noise_m, 3)
        if cfg.pose_noise_deg > 0:
            axis = self.rng.normal(size=3)
            axis /= np.linalg.norm(axis)
            angle = math.radians(float(self.rng.normal(0.0, cfg.pose_noise_deg)))
            dq = np.concatenate([axis * math.sin(angle / 2), [math.cos(angle / 2)]])
            quat = quaternion_multiply(dq, quat)
        return pos, quat
