"""The one plan-and-execute loop: ground the state, plan with Fast Downward, run the skills.

For one problem the loop grounds the continuous state of the world with the vocabulary's
classifiers, plans with Fast Downward on the given domain, and refines every step with the skills
(the motion planners). When a step fails for a reason the configuration replans around, it
replans from the state where it failed with that step forbidden there, within a replanning
budget and a wall-clock limit. After execution the goal must hold in the simulated continuous
state as the classifiers see it, not only in the domain's symbolic state.

The scripted demonstrator (:mod:`dominfer.rollout.demonstrator`) and plan(D, Q_v)
(:class:`dominfer.planning.tamp.TampValidator`) both run it: the demonstrator with the task's
reference domain and a recorder watching every step, the validator with candidate domains and a
cache of identical motion queries.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from enum import StrEnum
from typing import Protocol

from dominfer.errors import PlannerError
from dominfer.logic.action import Action, GroundAction, State
from dominfer.logic.action_names import (
    FIRST_SUFFIX,
    LATER_SUFFIX,
    RESERVED_PREDICATE_PREFIX,
    SPLIT_SUFFIXES,
    unsplit,
)
from dominfer.logic.atoms import Atom, LiftedAtom, Predicate
from dominfer.logic.domain import Domain
from dominfer.logic.problem import Problem
from dominfer.logic.task_problem import TaskProblem
from dominfer.logic.terms import Object
from dominfer.logic.vocabulary import Vocabulary
from dominfer.planning.fast_downward import PlannerConfig, PlanStatus, solve
from dominfer.sim.motion import DEFAULT_PLANNER, PLANNERS
from dominfer.sim.skills import SkillFailure, SkillResult, SkillRunner
from dominfer.sim.world import Fidelity, WorldState

_AT_START = f"{RESERVED_PREDICATE_PREFIX}at_start"  # true until the first action

# Failures of the geometry that a symbolic domain cannot see: a replan may route around them.
MOTION_FAILURES = frozenset(f for f in SkillFailure if f is not SkillFailure.PRECONDITION)


@dataclass(frozen=True)
class TampConfig:
    """How the plan-and-execute loop runs."""

    # Skill execution: KINEMATIC for speed (tests, search), FULL for collision-free paths.
    fidelity: Fidelity = Fidelity.KINEMATIC
    # Wall-clock limit per problem, seconds (task planning and motion together; inf: none).
    timeout_s: float = 30.0
    # Replans allowed per problem after physical failures.
    max_replans: int = 5
    # Which skill failures are replanned around. By default only motion failures: a step whose
    # physical precondition is violated (drawing without holding the pen) shows that the domain
    # is wrong, and replanning around it would let an under-specified domain pass validation.
    replan_after: frozenset[SkillFailure] = MOTION_FAILURES
    # Wall-clock limit of one Fast Downward call, seconds (never beyond what the problem has left).
    planner_timeout_s: float = 10.0
    # Seed of the skills' random choices (IK restarts, placements).
    seed: int = 0
    # The OMPL planner of FULL-fidelity arm paths (see dominfer.sim.motion.PLANNERS).
    motion_planner: str = DEFAULT_PLANNER

    def __post_init__(self) -> None:
        if not self.timeout_s > 0 or not self.planner_timeout_s > 0:
            raise PlannerError("timeouts must be positive")
        if self.max_replans < 0:
            raise PlannerError(f"max_replans must be >= 0, got {self.max_replans}")
        if self.motion_planner not in PLANNERS:
            raise PlannerError(
                f"unknown motion planner {self.motion_planner!r}", f"known: {', '.join(PLANNERS)}"
            )


class Reason(StrEnum):
    """How a problem's run ended."""

    SOLVED = "solved"
    GOAL_OUTSIDE_DOMAIN = "the goal needs predicates outside D"
    NO_PLAN = "no plan"
    PLANNER_ERROR = "planner error"
    TIMEOUT = "timeout"
    STEP_FAILED = "step failed"  # a skill failed for a reason that is not replanned around
    GOAL_NOT_REACHED = "goal not reached in simulation"
    REPLANS_SPENT = "replanning budget spent"
    NOT_VALIDATED = "not validated"


@dataclass(frozen=True)
class ProblemOutcome:
    """What the loop did for one problem."""

    problem: str
    success: bool
    reason: Reason
    task_planner_calls: int
    queries: int  # motion-planner queries issued (skills run)
    cached_queries: int  # identical queries answered from a cache
    time_s: float
    plan: tuple[GroundAction, ...] = ()  # the steps executed, in order
    planned: bool = False  # the task planner found a plan at least once
    detail: str = ""  # the facts behind the reason: the failed step, the planner's message
    failure: SkillFailure | None = None  # the last skill failure, if any
    # The world before each step of ``plan`` and after its last one (len(plan) + 1 snapshots):
    # what the execution observed, so that a probe of the plan need not run it again.
    states: tuple[WorldState, ...] = field(default=(), repr=False, compare=False)

    def describe(self) -> str:
        """The reason with its detail, in one line."""
        return f"{self.reason}: {self.detail}" if self.detail else str(self.reason)


StepQuery = Callable[[SkillRunner, GroundAction, WorldState], tuple[SkillResult, bool]]


def run_step(
    runner: SkillRunner, step: GroundAction, before: WorldState
) -> tuple[SkillResult, bool]:
    """Run ``step``'s skill from the world's current state ``before`` (never cached)."""
    return runner.execute(step), False


class StepObserver(Protocol):
    """Watches the loop execute steps (a recorder, a progress display)."""

    def before_step(self, index: int, step: GroundAction) -> None:
        """Called before the ``index``-th executed step runs."""

    def after_step(self, index: int, step: GroundAction, result: SkillResult) -> None:
        """Called after the ``index``-th executed step ran successfully."""


def plan_and_execute(
    domain: Domain,
    problem: TaskProblem,
    runner: SkillRunner,
    vocabulary: Vocabulary,
    config: TampConfig,
    *,
    query: StepQuery = run_step,
    observer: StepObserver | None = None,
) -> ProblemOutcome:
    """Solve ``problem`` in ``runner``'s world with ``domain``: plan, execute, replan, check."""
    started = time.perf_counter()
    deadline = started + config.timeout_s
    world = runner.world
    calls = queries = cached = 0
    found_plan = False
    executed: list[GroundAction] = []
    visited: list[WorldState] = []  # the world before each executed step
    last = world.snapshot()  # and after the last one
    forbidden: dict[frozenset[object], set[GroundAction]] = {}
    last_failure: SkillFailure | None = None
    last_failed = ""  # the last failed step and why, in words

    def outcome(reason: Reason, detail: str = "") -> ProblemOutcome:
        return ProblemOutcome(
            problem.name,
            reason is Reason.SOLVED,
            reason,
            calls,
            queries,
            cached,
            time.perf_counter() - started,
            tuple(executed),
            found_plan,
            detail,
            last_failure,
            (*visited, last),
        )

    missing = unstated_goal(domain, problem)
    if missing:
        return outcome(Reason.GOAL_OUTSIDE_DOMAIN, str(sorted(missing)))

    def progress() -> str:
        """Where the run stood, in words, for the detail of a failure."""
        done = f"after {len(executed)} executed step(s)"
        return f"{done}; last failed {last_failed}" if last_failed else done

    for _attempt in range(config.max_replans + 1):
        remaining = deadline - time.perf_counter()
        if remaining <= 0:
            return outcome(Reason.TIMEOUT, progress())
        here = symbolic(world.state(vocabulary), domain)
        blocked = forbidden.get(here, set())
        planning_domain = forbidding(domain, blocked) if blocked else domain
        calls += 1
        result = solve(
            planning_domain,
            pddl_problem(domain, problem, here, blocked),
            PlannerConfig(timeout_s=max(0.05, min(config.planner_timeout_s, remaining))),
        )
        if result.status is PlanStatus.TIMEOUT:
            return outcome(Reason.TIMEOUT, f"task planner, {progress()}")
        if result.status is not PlanStatus.SOLVED or result.plan is None:
            if result.status is PlanStatus.UNSOLVABLE:
                context = (
                    "from the initial state"
                    if not executed and not last_failed
                    else (f"replanning {progress()}" if last_failed else progress())
                )
                return outcome(Reason.NO_PLAN, context)
            return outcome(Reason.PLANNER_ERROR, result.message[:200])
        found_plan = True
        failed = False
        for planned in result.plan:
            step = unsplit(planned)
            if time.perf_counter() > deadline:
                return outcome(Reason.TIMEOUT, progress())
            if observer is not None:
                observer.before_step(len(executed), step)
            before = world.snapshot()
            skill, hit = query(runner, step, before)
            cached += hit
            queries += not hit
            if not skill.success:
                last_failure = skill.failure
                last_failed = f"{step}: {skill.failure.value if skill.failure else 'failed'}"
                if skill.message:
                    last_failed += f": {skill.message}"
                if skill.failure not in config.replan_after:
                    return outcome(Reason.STEP_FAILED, last_failed)
                where = symbolic(world.state(vocabulary), domain)
                forbidden.setdefault(where, set()).add(step)
                failed = True
                break
            if observer is not None:
                observer.after_step(len(executed), step, skill)
            executed.append(step)
            visited.append(before)
            last = world.snapshot()
        if failed:
            continue
        reached = world.state(vocabulary)
        if problem.goal <= reached:
            return outcome(Reason.SOLVED)
        unmet = ", ".join(str(a) for a in sorted(problem.goal - reached))
        return outcome(Reason.GOAL_NOT_REACHED, f"the plan ran, but {unmet} do(es) not hold")
    return outcome(Reason.REPLANS_SPENT, f"after {config.max_replans} replans; last {last_failed}")


def unstated_goal(domain: Domain, problem: TaskProblem) -> frozenset[str]:
    """The predicates of ``problem``'s goal that ``domain`` lacks (none: the goal can be stated)."""
    return frozenset(a.predicate for a in problem.goal) - domain.predicate_names


def symbolic(state: State, domain: Domain) -> State:
    """The atoms of ``state`` that ``domain`` can speak of."""
    return frozenset(a for a in state if a.predicate in domain.predicate_names)


def pddl_problem(
    domain: Domain, sample: TaskProblem, state: State, blocked: Iterable[GroundAction] = ()
) -> Problem:
    """The PDDL problem of ``sample`` from ``state``, for ``forbidding(domain, blocked)``."""
    init = set(state)
    blocked = tuple(blocked)
    if blocked:
        init.add(Atom(_AT_START))
        init |= {Atom(_forbid_name(g.name), g.objects) for g in blocked}
    objects = (Object(o.name, o.type) for o in sample.objects)
    return Problem(sample.name, domain.name, objects, init, sample.goal)


def _forbid_name(action: str) -> str:
    return f"{RESERVED_PREDICATE_PREFIX}forbid_{action}"


def forbidding(domain: Domain, blocked: Iterable[GroundAction]) -> Domain:
    """D with the blocked ground actions impossible as the first step, and only there.

    Each action with a blocked grounding splits into ``a__first`` (needs ``at_start`` and not
    ``forbid_a(args)``) and ``a__later`` (needs not ``at_start``); every action ends ``at_start``.
    """
    names = {g.name for g in blocked}
    clash = [a for a in domain.action_names if a.endswith(SPLIT_SUFFIXES)]
    if clash:
        raise PlannerError(f"actions {clash} use the reserved suffixes {SPLIT_SUFFIXES}")
    start = LiftedAtom(_AT_START)
    predicates = [*domain.predicates, Predicate(_AT_START)]
    actions: list[Action] = []
    for a in domain.sorted_actions():
        if a.name not in names:
            actions.append(
                Action(
                    a.name,
                    a.parameters,
                    a.preconditions,
                    a.negative_preconditions,
                    a.add_effects,
                    a.delete_effects | {start},
                )
            )
            continue
        forbid = LiftedAtom(_forbid_name(a.name), tuple(p.name for p in a.parameters))
        predicates.append(Predicate(_forbid_name(a.name), a.parameters))
        actions.append(
            Action(
                f"{a.name}{FIRST_SUFFIX}",
                a.parameters,
                a.preconditions | {start},
                a.negative_preconditions | {forbid},
                a.add_effects,
                a.delete_effects | {start},
            )
        )
        actions.append(
            Action(
                f"{a.name}{LATER_SUFFIX}",
                a.parameters,
                a.preconditions,
                a.negative_preconditions | {start},
                a.add_effects,
                a.delete_effects,
            )
        )
    return Domain(domain.name, domain.types, predicates, actions)
