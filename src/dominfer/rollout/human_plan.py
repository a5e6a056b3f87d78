"""What a generated human demonstration shows: the moves of a task's reference plan.

A problem is sampled (:func:`dominfer.logic.tasks.sample_problem`) and solved with the task's
reference domain by the plan-and-execute loop at kinematic fidelity, without recording: the
robot's skills decide where each object is put (a free spot, the top of a tower, a cell of the
sink) and how the processes change the objects' properties. The executed steps are the ground
truth of the demonstration; :mod:`dominfer.rollout.human_motion` turns them into hand motion.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from dominfer.errors import SimError
from dominfer.logic.action import GroundAction
from dominfer.logic.action_names import skill_action
from dominfer.logic.geometry import Pose
from dominfer.logic.layout import DEFAULT_SETTING, ProblemSetting
from dominfer.logic.registry import registry
from dominfer.logic.task_problem import TaskProblem
from dominfer.logic.tasks import sample_problem, task
from dominfer.logic.vocabulary import Vocabulary
from dominfer.planning.execute import TampConfig, plan_and_execute
from dominfer.sim.skills import SkillResult, SkillRunner
from dominfer.sim.world import Fidelity, World


def grasps() -> frozenset[str]:
    """Actions that take an object into the hand (their typical effect adds ``holding``)."""
    return frozenset(a for a, e in registry().effects.items() if e.grasps)


def releases() -> frozenset[str]:
    """Actions that set the held object down somewhere (their typical effect deletes
    ``holding``)."""
    return frozenset(a for a, e in registry().effects.items() if e.releases)


def human_tasks() -> tuple[str, ...]:
    """The tasks a human demonstration is generated for: those registered with
    ``human_demo`` (dominfer's: every task without a held tool)."""
    return tuple(name for name, t in registry().tasks.items() if t.human_demo)


@dataclass(frozen=True)
class Step:
    """One executed step of the reference plan: the objects' poses and properties just before
    and just after it, as the kinematic skills left them."""

    action: GroundAction
    before: dict[str, Pose]
    after: dict[str, Pose]
    properties_before: dict[str, dict[str, float]]
    properties_after: dict[str, dict[str, float]]


@dataclass(frozen=True)
class Placements:
    """What the reference plan does to the objects of a problem (see the module docstring)."""

    problem: TaskProblem
    steps: tuple[Step, ...]


def changed_property(step: Step) -> str | None:
    """The property of the step's first object that the step changed (a wash, a cook: an
    object worked on where it is), or None."""
    name = step.action.objects[0] if step.action.objects else None
    before = step.properties_before.get(name, {}) if name is not None else {}
    after = step.properties_after.get(name, {}) if name is not None else {}
    changed = sorted(k for k in after if after[k] != before.get(k, after[k]))
    return changed[0] if changed else None


def place_objects(
    task_name: str, n_objects: int, seed: int, setting: ProblemSetting = DEFAULT_SETTING
) -> Placements:
    """Sample the problem (in ``setting``: the simulator's table and object sizes by default)
    and run its reference plan kinematically (see the module docstring)."""
    if task_name not in human_tasks():
        task(task_name)  # an unknown task lists the known ones
        raise SimError(
            f"no human demonstration of {task_name}: a held tool is not seen by a tracker of "
            f"objects (tasks: {', '.join(human_tasks())})"
        )
    problem = sample_problem(task_name, n_objects, seed, setting)
    domain = task(task_name).reference_domain()
    vocab = Vocabulary.default()
    loop = TampConfig(fidelity=Fidelity.KINEMATIC, timeout_s=math.inf, max_replans=0)
    with World(problem, Fidelity.KINEMATIC) as world:
        runner = SkillRunner(world, np.random.default_rng([seed, n_objects, 19]))
        watcher = _Watcher(runner)
        outcome = plan_and_execute(domain, problem, runner, vocab, loop, observer=watcher)
    if not outcome.success:
        raise SimError(
            f"the {task_name} problem (seed {seed}) could not be solved for a human demo: "
            f"{outcome.describe()}"
        )
    return Placements(problem, tuple(watcher.steps))


class _Watcher:
    """The loop's observer: the poses and properties around every step."""

    def __init__(self, runner: SkillRunner) -> None:
        self.world = runner.world
        self.steps: list[Step] = []
        self._before: dict[str, Pose] = {}
        self._props: dict[str, dict[str, float]] = {}

    def _poses(self) -> dict[str, Pose]:
        out = {}
        for o in self.world.movables():
            p, q = self.world.pose(o.name)
            out[o.name] = (
                (float(p[0]), float(p[1]), float(p[2])),
                (float(q[0]), float(q[1]), float(q[2]), float(q[3])),
            )
        return out

    def _properties(self) -> dict[str, dict[str, float]]:
        return {n: dict(p) for n, p in self.world.properties.items() if p}

    def before_step(self, index: int, step: GroundAction) -> None:
        self._before, self._props = self._poses(), self._properties()

    def after_step(self, index: int, step: GroundAction, result: SkillResult) -> None:
        self.steps.append(
            Step(skill_action(step), self._before, self._poses(), self._props, self._properties())
        )
