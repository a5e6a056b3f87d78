"""Running a policy closed-loop in simulation.

``run_policy(policy, problem, RunConfig())`` builds the problem's world and repeats: observe the
simulated state (the logical state by the policy's vocabulary's classifiers, and for a policy that
reads it the continuous state from the world's poses and properties), let the policy choose a
ground action (:class:`Policy`: a :class:`~dominfer.logic.decision.Decision` in, an action out),
run that action's skill. It stops when the goal holds in the continuous state as the classifiers
see it (solved), when a skill fails (the policy asked for something the world refused: it counts
against the policy, as it would on a robot), when the step budget is spent or when the wall-clock
limit passes. Nothing is replanned and no failed step is retried: the policy is the planner.

The outcome reports the steps decided, the skills run (motion-planner queries), the time and, for
a run that failed, why, in the manner of the planner's loop
(:class:`dominfer.planning.execute.ProblemOutcome`).

The behaviour-cloning policies (:class:`dominfer.models.bc.BCPolicy`) are such policies; this
module knows none of them.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from enum import StrEnum
from typing import Protocol

import numpy as np

from dominfer.errors import SimError
from dominfer.logic.action import GroundAction
from dominfer.logic.decision import Decision, continuous_state
from dominfer.logic.task_problem import TaskProblem
from dominfer.logic.vocabulary import Vocabulary
from dominfer.sim.skills import SkillFailure, SkillRunner
from dominfer.sim.world import Fidelity, World

# The default step budget: this many per movable object, plus STEPS_EXTRA. Room for an optimal
# five-disk Hanoi (62 steps) and for every other task's plans at nine objects, with detours.
STEPS_PER_OBJECT = 10
STEPS_EXTRA = 20


class Policy(Protocol):
    """What a closed-loop run needs of a policy: a decision in, a ground action out."""

    @property
    def task(self) -> str:
        """The task it acts in (a problem of another task is refused)."""
        ...

    @property
    def vocabulary(self) -> Vocabulary:
        """The vocabulary whose classifiers give the logical state it reads."""
        ...

    @property
    def continuous(self) -> bool:
        """True when it reads the continuous state (else the decisions leave it empty)."""
        ...

    def act(self, decision: Decision) -> GroundAction:
        """The action to take in ``decision``."""
        ...


@dataclass(frozen=True)
class RunConfig:
    """How a policy runs closed-loop."""

    # Skill execution: KINEMATIC (IK and collision checks at key poses) or FULL (planned paths).
    fidelity: Fidelity = Fidelity.KINEMATIC
    # Most actions the policy may take; None: STEPS_PER_OBJECT per movable object + STEPS_EXTRA.
    max_steps: int | None = None
    # Wall-clock limit per problem, seconds (deciding and the skills together).
    timeout_s: float = 30.0
    # Seed of the skills' random choices (IK restarts, placements).
    seed: int = 0

    def __post_init__(self) -> None:
        if self.max_steps is not None and self.max_steps < 1:
            raise SimError(f"max_steps must be >= 1, got {self.max_steps}")
        if not (self.timeout_s > 0 and not math.isnan(self.timeout_s)):
            raise SimError(f"timeout_s must be positive, got {self.timeout_s}")

    def budget(self, problem: TaskProblem) -> int:
        """The step budget for ``problem``."""
        if self.max_steps is not None:
            return self.max_steps
        return STEPS_PER_OBJECT * len(problem.movables) + STEPS_EXTRA


class RunReason(StrEnum):
    """How a closed-loop run ended."""

    SOLVED = "solved"
    SKILL_FAILED = "skill failed"  # the world refused the chosen action
    STEP_BUDGET = "step budget spent"
    TIMEOUT = "timeout"


@dataclass(frozen=True)
class RunOutcome:
    """What one closed-loop run did."""

    problem: str
    success: bool
    reason: RunReason
    steps: int  # actions the policy chose
    skills: int  # skills run (motion-planner queries), the failed one included
    time_s: float
    budget: int  # the step budget it ran under
    executed: tuple[GroundAction, ...] = ()  # the actions whose skills succeeded, in order
    detail: str = ""  # the failed action and why, in words
    failure: SkillFailure | None = None

    def describe(self) -> str:
        """The reason with its detail, in one line."""
        return f"{self.reason}: {self.detail}" if self.detail else str(self.reason)


def run_policy(policy: Policy, problem: TaskProblem, config: RunConfig | None = None) -> RunOutcome:
    """Run ``policy`` on ``problem`` in simulation until solved, failed or out of budget."""
    cfg = config or RunConfig()
    if problem.task != policy.task:
        raise SimError(
            f"the policy was trained for task {policy.task!r}, the problem is of task "
            f"{problem.task!r}",
            hint="a policy acts in its own task: run one trained for this task",
        )
    started = time.perf_counter()
    deadline = started + cfg.timeout_s
    budget = cfg.budget(problem)
    objects = tuple((o.name, o.type) for o in problem.objects)
    sizes = [(o.name, o.size) for o in problem.objects]
    vocabulary = policy.vocabulary
    executed: list[GroundAction] = []
    steps = skills = 0

    def outcome(
        reason: RunReason, detail: str = "", failure: SkillFailure | None = None
    ) -> RunOutcome:
        return RunOutcome(
            problem.name,
            reason is RunReason.SOLVED,
            reason,
            steps,
            skills,
            time.perf_counter() - started,
            budget,
            tuple(executed),
            detail,
            failure,
        )

    with World(problem, cfg.fidelity) as world:
        runner = SkillRunner(world, np.random.default_rng(cfg.seed))
        while True:
            state = world.state(vocabulary)
            if problem.goal <= state:
                return outcome(RunReason.SOLVED)
            if time.perf_counter() > deadline:
                return outcome(RunReason.TIMEOUT, f"after {steps} steps")
            if steps >= budget:
                return outcome(RunReason.STEP_BUDGET, f"{budget} steps")
            continuous = (
                continuous_state(sizes, world.poses(), world.properties)
                if policy.continuous
                else {}
            )
            action = policy.act(Decision(objects, state, continuous, problem.goal))
            steps += 1
            skills += 1
            result = runner.execute(action)
            if not result.success:
                why = result.failure.value if result.failure else "failed"
                detail = f"{action}: {why}" + (f": {result.message}" if result.message else "")
                return outcome(RunReason.SKILL_FAILED, detail, result.failure)
            executed.append(action)
