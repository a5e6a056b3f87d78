"""Motion planning for the Panda: OMPL planners in joint space, and planning to a TCP pose.

This module is the motion-planning API the skills call; it re-exports the arm
(:mod:`dominfer.sim.ik`) and the collision checker (:mod:`dominfer.sim.collision`) it plans with.
Every query returns a :class:`MotionResult` holding a path or the reason there is none, and the
:class:`PlanningStats` that the TAMP loop counts.

The search runs in OMPL (I. A. Sucan, M. Moll and L. E. Kavraki, "The Open Motion Planning
Library", IEEE Robotics & Automation Magazine 2012) over our PyBullet checks: a state is valid when
:meth:`CollisionChecker.in_collision` finds it free, and a motion when
:meth:`CollisionChecker.segment_free` does at the query's resolution, so that every row of a
returned path is a configuration that was checked. The planners, by name (:data:`PLANNERS`):

- ``rrtconnect`` (the default): RRT-Connect (J. J. Kuffner and S. M. LaValle, "RRT-Connect: An
  Efficient Approach to Single-Query Path Planning", ICRA 2000), which stops at its first path.
- ``bitstar``: Batch Informed Trees (J. D. Gammell, S. S. Srinivasa and T. D. Barfoot, "Batch
  Informed Trees (BIT*)", ICRA 2015), asymptotically optimal in joint-space path length, which
  keeps improving its path for ``optimize_time_s``.

Either path is then shortened by OMPL's path simplifier (shortcuts, B-spline smoothing, vertex
reduction). OMPL draws from one process-wide generator, which each query seeds from ``rng``, so a
query is deterministic given the ``rng`` unless a time limit (``time_limit_s``, or bitstar's
``optimize_time_s``) stops it.
"""

from __future__ import annotations

import enum
import itertools
import math
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

# ompl ships .pyi stubs but no py.typed marker, so to mypy its classes are Any.
from ompl import base as ob  # type: ignore[import-untyped]
from ompl import geometric as og
from ompl import util as ou

from dominfer.errors import SimError
from dominfer.logic.geometry import FloatArray
from dominfer.sim.collision import DEFAULT_RESOLUTION, Attachment, CollisionChecker, interpolate
from dominfer.sim.ik import PandaArm, grasp_down_quaternion, solve_ik

__all__ = [
    "DEFAULT_PLANNER",
    "DEFAULT_RESOLUTION",
    "PLANNERS",
    "Attachment",
    "CollisionChecker",
    "MotionFailure",
    "MotionResult",
    "PandaArm",
    "PlanningStats",
    "grasp_down_quaternion",
    "interpolate",
    "plan_path",
    "plan_to_pose",
    "solve_ik",
]

DEFAULT_PLANNER = "rrtconnect"
DEFAULT_STEP = 0.4  # radians (joint-space Euclidean) an RRT-Connect extension moves at most
DEFAULT_MAX_ITERATIONS = 2000  # planner iterations per query
DEFAULT_OPTIMIZE_TIME_S = 1.0  # seconds an asymptotically optimal planner improves its path
_DUPLICATE = 1e-2  # radians per joint under which two IK solutions count as one
_SEEDS = 2**31 - 1  # OMPL seeds are positive 32-bit integers


@dataclass(frozen=True)
class _PlannerKind:
    """How to build one OMPL planner, and whether it stops at its first path."""

    # Builds the planner on an OMPL SpaceInformation, with the extension step in radians.
    make: Callable[[Any, float], Any]
    # An asymptotically optimal planner improves its path until its time or iteration limit.
    optimizing: bool


def _rrt_connect(si: Any, step: float) -> Any:
    planner = og.RRTConnect(si)
    planner.setRange(step)
    return planner


def _bit_star(si: Any, _step: float) -> Any:
    return og.BITstar(si)  # batches of samples, not extensions: no step


_PLANNERS = {
    "rrtconnect": _PlannerKind(_rrt_connect, optimizing=False),
    "bitstar": _PlannerKind(_bit_star, optimizing=True),
}
PLANNERS = tuple(_PLANNERS)  # the planner names plan_path and plan_to_pose accept


class MotionFailure(enum.Enum):
    """Why a motion query found no path."""

    NO_IK = "no_ik"  # no joint configuration reaches the target pose
    NO_PATH = "no_path"  # the planner ran out of iterations or time
    START_IN_COLLISION = "start_in_collision"
    GOAL_IN_COLLISION = "goal_in_collision"  # the goal, or every IK solution of the pose, collides


@dataclass(frozen=True)
class PlanningStats:
    """The cost of one motion query (or, summed with ``+``, of several)."""

    iterations: int = 0  # planner iterations; 0 when the straight segment was free
    collision_checks: int = 0  # configurations checked for collision
    ik_attempts: int = 0  # IK restarts
    time_s: float = 0.0  # wall-clock seconds

    def __add__(self, other: PlanningStats) -> PlanningStats:
        return PlanningStats(
            self.iterations + other.iterations,
            self.collision_checks + other.collision_checks,
            self.ik_attempts + other.ik_attempts,
            self.time_s + other.time_s,
        )


@dataclass(frozen=True, eq=False)
class MotionResult:
    """A joint-space path, or the reason there is none, and what finding out cost.

    ``path`` is a read-only (n, 7) array of configurations from the start to the goal (both
    included) in which consecutive rows differ by at most the query's resolution in every joint,
    and every row is collision-free for the checker that planned it.
    """

    path: FloatArray | None
    failure: MotionFailure | None
    stats: PlanningStats

    def __post_init__(self) -> None:
        if (self.path is None) == (self.failure is None):
            raise SimError("a motion result holds exactly one of a path and a failure")
        if self.path is not None and (self.path.ndim != 2 or len(self.path) < 2):
            raise SimError(f"a path is an (n >= 2, dof) array, got shape {self.path.shape}")

    @property
    def ok(self) -> bool:
        """Whether a path was found."""
        return self.path is not None


def plan_path(
    checker: CollisionChecker,
    q_start: ArrayLike,
    q_goal: ArrayLike,
    *,
    rng: np.random.Generator,
    planner: str = DEFAULT_PLANNER,
    max_iterations: int = DEFAULT_MAX_ITERATIONS,
    step: float = DEFAULT_STEP,
    resolution: float = DEFAULT_RESOLUTION,
    simplify: bool = True,
    optimize_time_s: float = DEFAULT_OPTIMIZE_TIME_S,
    time_limit_s: float | None = None,
) -> MotionResult:
    """A collision-free joint-space path from ``q_start`` to ``q_goal``, by an OMPL planner.

    The straight segment is tried first; otherwise ``planner`` (one of :data:`PLANNERS`) searches
    for at most ``max_iterations`` iterations and ``time_limit_s`` seconds, an optimizing planner
    for at most ``optimize_time_s`` too. With ``simplify`` the path found is shortened by OMPL's
    simplifier. It is returned interpolated so that no joint moves more than ``resolution``
    radians between rows; every row has been checked. The arm and any held body are left as they
    were found.
    """
    started = time.perf_counter()
    checks = checker.num_checks
    arm = checker.arm
    _check_settings(planner, max_iterations, step, resolution, optimize_time_s, time_limit_s)
    start = _within_limits(arm, q_start, "q_start")
    goal = _within_limits(arm, q_goal, "q_goal")
    deadline = None if time_limit_s is None else started + time_limit_s
    with checker.preserving_state():
        failure: MotionFailure | None = None
        waypoints: list[FloatArray] | None = None
        iterations = 0
        if checker.in_collision(start):
            failure = MotionFailure.START_IN_COLLISION
        elif checker.in_collision(goal):
            failure = MotionFailure.GOAL_IN_COLLISION
        elif checker.segment_free(start, goal, resolution, check_start=False):
            waypoints = [start, goal]
        else:
            waypoints, iterations = _search(
                checker,
                start,
                goal,
                kind=_PLANNERS[planner],
                seed=int(rng.integers(1, _SEEDS)),
                max_iterations=max_iterations,
                step=step,
                resolution=resolution,
                simplify=simplify,
                optimize_time_s=optimize_time_s,
                deadline=deadline,
            )
            if waypoints is None:
                failure = MotionFailure.NO_PATH
    stats = PlanningStats(
        iterations=iterations,
        collision_checks=checker.num_checks - checks,
        time_s=time.perf_counter() - started,
    )
    if waypoints is None:
        return MotionResult(None, failure or MotionFailure.NO_PATH, stats)
    return MotionResult(_densify(waypoints, resolution), None, stats)


def plan_to_pose(
    checker: CollisionChecker,
    position: ArrayLike,
    quaternion: ArrayLike,
    *,
    rng: np.random.Generator,
    q_start: ArrayLike | None = None,
    ik_attempts: int = 20,
    ik_solutions: int = 3,
    planner: str = DEFAULT_PLANNER,
    max_iterations: int = DEFAULT_MAX_ITERATIONS,
    step: float = DEFAULT_STEP,
    resolution: float = DEFAULT_RESOLUTION,
    simplify: bool = True,
    optimize_time_s: float = DEFAULT_OPTIMIZE_TIME_S,
    time_limit_s: float | None = None,
) -> MotionResult:
    """A collision-free path from ``q_start`` (default: now) that ends with the TCP at the pose.

    IK restarts (at most ``ik_attempts``, the first seeded at ``q_start``, so the nearest solution
    tends to come first) yield goal configurations; each new, collision-free one is handed to
    :func:`plan_path` (with the planner settings given here) until a path is found or
    ``ik_solutions`` goals have been tried. The failure is NO_IK when no configuration reaches the
    pose, GOAL_IN_COLLISION when every one found collides, NO_PATH when goals were tried in vain.
    """
    started = time.perf_counter()
    checks = checker.num_checks
    arm = checker.arm
    _check_settings(planner, max_iterations, step, resolution, optimize_time_s, time_limit_s)
    if ik_attempts < 1 or ik_solutions < 1:
        raise SimError(
            f"ik_attempts ({ik_attempts}) and ik_solutions ({ik_solutions}) must be >= 1"
        )
    start = arm.configuration() if q_start is None else _within_limits(arm, q_start, "q_start")
    deadline = None if time_limit_s is None else started + time_limit_s
    iterations = 0
    attempts = 0
    reachable = 0
    tried: list[FloatArray] = []
    path: FloatArray | None = None
    with checker.preserving_state():
        start_free = not checker.in_collision(start)
        while start_free and attempts < ik_attempts and len(tried) < ik_solutions:
            if _late(deadline):
                break
            seed = start if attempts == 0 else arm.sample_configuration(rng)
            attempts += 1
            goal = solve_ik(arm, position, quaternion, attempts=1, rng=rng, seed_q=seed)
            if goal is None:
                continue
            reachable += 1
            if any(float(np.max(np.abs(goal - g))) < _DUPLICATE for g in tried):
                continue
            if checker.in_collision(goal):
                continue
            tried.append(goal)
            result = plan_path(
                checker,
                start,
                goal,
                rng=rng,
                planner=planner,
                max_iterations=max_iterations,
                step=step,
                resolution=resolution,
                simplify=simplify,
                optimize_time_s=optimize_time_s,
                time_limit_s=None
                if deadline is None
                else max(deadline - time.perf_counter(), 1e-9),
            )
            iterations += result.stats.iterations
            if result.path is not None:
                path = result.path
                break
    if not start_free:
        failure = MotionFailure.START_IN_COLLISION
    elif tried or attempts < ik_attempts:
        failure = MotionFailure.NO_PATH  # goals were tried in vain, or time ran out
    else:
        failure = MotionFailure.NO_IK if reachable == 0 else MotionFailure.GOAL_IN_COLLISION
    stats = PlanningStats(
        iterations=iterations,
        collision_checks=checker.num_checks - checks,
        ik_attempts=attempts,
        time_s=time.perf_counter() - started,
    )
    if path is None:
        return MotionResult(None, failure, stats)
    return MotionResult(path, None, stats)


# --- OMPL --------------------------------------------------------------------------------------


class _SegmentValidator(ob.MotionValidator):  # type: ignore[misc]
    """OMPL's motion check, answered by :meth:`CollisionChecker.segment_free` at a resolution.

    Like OMPL's own validators it takes the first state as valid: planners only extend from
    states they have checked.
    """

    def __init__(self, si: Any, checker: CollisionChecker, resolution: float) -> None:
        super().__init__(si)
        self._checker = checker
        self._resolution = resolution
        self._dof = checker.arm.dof

    def checkMotion(self, s1: Any, s2: Any) -> bool:  # noqa: N802 (OMPL's name)
        q1 = np.array(s1[0 : self._dof], dtype=np.float64)
        q2 = np.array(s2[0 : self._dof], dtype=np.float64)
        return self._checker.segment_free(q1, q2, self._resolution, check_start=False)


def _search(
    checker: CollisionChecker,
    start: FloatArray,
    goal: FloatArray,
    *,
    kind: _PlannerKind,
    seed: int,
    max_iterations: int,
    step: float,
    resolution: float,
    simplify: bool,
    optimize_time_s: float,
    deadline: float | None,
) -> tuple[list[FloatArray] | None, int]:
    """One OMPL query in joint space: waypoints from start to goal (or None), and iterations."""
    arm = checker.arm
    with _quiet():
        # Every OMPL generator built from here on (samplers, the simplifier's) is seeded from
        # this, in the order they are built, which is the same in every query.
        ou.RNG.setSeed(seed)
        space = ob.RealVectorStateSpace(arm.dof)
        bounds = ob.RealVectorBounds(arm.dof)
        for i, (low, high) in enumerate(zip(arm.lower, arm.upper, strict=True)):
            bounds.setLow(i, float(low))
            bounds.setHigh(i, float(high))
        space.setBounds(bounds)
        si = ob.SpaceInformation(space)
        si.setStateValidityChecker(
            lambda state: not checker.in_collision(np.array(state[0 : arm.dof]))
        )
        si.setMotionValidator(_SegmentValidator(si, checker, resolution))
        si.setup()
        problem = ob.ProblemDefinition(si)
        problem.setStartAndGoalStates(_state(si, start), _state(si, goal))
        problem.setOptimizationObjective(ob.PathLengthOptimizationObjective(si))
        planner = kind.make(si, step)
        planner.setProblemDefinition(problem)
        planner.setup()
        iterations = 0  # polls of the termination condition that let the planner go on
        stop_at = math.inf if deadline is None else deadline
        if kind.optimizing:
            stop_at = min(stop_at, time.perf_counter() + optimize_time_s)

        def stop() -> bool:
            nonlocal iterations
            if iterations >= max_iterations or time.perf_counter() >= stop_at:
                return True
            iterations += 1
            return False

        planner.solve(ob.PlannerTerminationCondition(stop))
        if not problem.hasExactSolution():
            return None, iterations
        path = problem.getSolutionPath()
        if simplify and not _late(deadline):
            path = _simplified(si, path, deadline)
        return [_configuration(s, arm.dof) for s in path.getStates()], iterations


def _simplified(si: Any, path: Any, deadline: float | None) -> Any:
    """``path`` shortened by OMPL's simplifier, or ``path`` if the simplified one is not free."""
    shorter = og.PathGeometric(path)
    simplifier = og.PathSimplifier(si)
    # The simplifier splits segments it has checked whole (shortcuts from points inside them,
    # B-spline subdivision), which then run through points never checked; the last step of its
    # pass checks every segment as it will be interpolated, and repairs it. A deadline may stop
    # the pass before that step, so then the path is checked here.
    if deadline is None:
        free = simplifier.simplify(shorter, ob.plannerNonTerminatingCondition())
    else:
        stop = ob.PlannerTerminationCondition(lambda: time.perf_counter() >= deadline)
        simplifier.simplify(shorter, stop, False)  # False: stop at the deadline, even mid-pass
        free = shorter.check()
    return shorter if free else path


@contextmanager
def _quiet() -> Iterator[None]:
    """Silence OMPL's log (library code prints nothing) while the block runs."""
    ou.noOutputHandler()
    try:
        yield
    finally:
        ou.restorePreviousOutputHandler()


def _state(si: Any, q: FloatArray) -> Any:
    """An OMPL state holding configuration ``q``."""
    state = si.allocState()
    state[0 : len(q)] = [float(v) for v in q]
    return state


def _configuration(state: Any, dof: int) -> FloatArray:
    """The configuration an OMPL state holds."""
    return np.array(state[0:dof], dtype=np.float64)


def _densify(waypoints: list[FloatArray], resolution: float) -> FloatArray:
    """The waypoints joined by :func:`interpolate`, as one read-only array."""
    pieces = [interpolate(a, b, resolution)[:-1] for a, b in itertools.pairwise(waypoints)]
    path = np.concatenate([*pieces, waypoints[-1][None]])
    path.setflags(write=False)
    return path


# --- checks ------------------------------------------------------------------------------------


def _check_settings(
    planner: str,
    max_iterations: int,
    step: float,
    resolution: float,
    optimize_time_s: float,
    time_limit_s: float | None,
) -> None:
    """A SimError naming the first planner setting out of range."""
    if planner not in _PLANNERS:
        raise SimError(f"unknown motion planner {planner!r} (known: {', '.join(PLANNERS)})")
    if max_iterations < 0:
        raise SimError(f"max_iterations must be >= 0, got {max_iterations}")
    if not (step > 0 and math.isfinite(step)) or not (resolution > 0 and math.isfinite(resolution)):
        raise SimError(f"step ({step}) and resolution ({resolution}) must be positive radians")
    if not optimize_time_s > 0:
        raise SimError(f"optimize_time_s must be positive, got {optimize_time_s}")
    if time_limit_s is not None and not time_limit_s > 0:
        raise SimError(f"time_limit_s must be positive or None, got {time_limit_s}")


def _within_limits(arm: PandaArm, q: ArrayLike, name: str) -> FloatArray:
    """``q`` as a configuration, or a SimError if it lies outside the joint limits."""
    values = arm.validated(q, name)
    if not arm.within_limits(values):
        raise SimError(
            f"{name} {np.round(values, 4).tolist()} is outside the joint limits "
            f"{arm.lower.tolist()} … {arm.upper.tolist()}"
        )
    return values.copy()


def _late(deadline: float | None) -> bool:
    """Whether the deadline has passed."""
    return deadline is not None and time.perf_counter() >= deadline
