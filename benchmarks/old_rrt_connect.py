"""The hand-written RRT-Connect that OMPL replaced in dominfer.sim.motion, for bench_motion only.

Kept, unchanged but for this docstring, so that one benchmark run compares it with the OMPL
planners on the same queries; it goes once the comparison is recorded.

RRT-Connect: J. J. Kuffner and S. M. LaValle, "RRT-Connect: An Efficient Approach to
Single-Query Path Planning", ICRA 2000. Paths are then shortened by random shortcuts (Geraerts
and Overmars, "Creating High-quality Paths for Motion Planning", IJRR 2007) and re-interpolated.
"""

from __future__ import annotations

import enum
import itertools
import math
import time
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from dominfer.errors import SimError
from dominfer.sim.collision import DEFAULT_RESOLUTION, Attachment, CollisionChecker, interpolate
from dominfer.sim.ik import FloatArray, PandaArm, grasp_down_quaternion, solve_ik

__all__ = [
    "DEFAULT_RESOLUTION",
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

DEFAULT_STEP = 0.4  # radians (joint-space Euclidean) an RRT-Connect extension moves at most
DEFAULT_MAX_ITERATIONS = 2000  # RRT-Connect iterations (sample, extend, connect) per query
DEFAULT_SMOOTHING_ITERATIONS = 60  # random shortcut attempts on a found path
_DUPLICATE = 1e-2  # radians per joint under which two IK solutions count as one


class MotionFailure(enum.Enum):
    """Why a motion query found no path."""

    NO_IK = "no_ik"  # no joint configuration reaches the target pose
    NO_PATH = "no_path"  # the planner ran out of iterations or time
    START_IN_COLLISION = "start_in_collision"
    GOAL_IN_COLLISION = "goal_in_collision"  # the goal, or every IK solution of the pose, collides


@dataclass(frozen=True)
class PlanningStats:
    """The cost of one motion query (or, summed with ``+``, of several)."""

    iterations: int = 0  # RRT-Connect iterations; 0 when the straight segment was free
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
    max_iterations: int = DEFAULT_MAX_ITERATIONS,
    step: float = DEFAULT_STEP,
    resolution: float = DEFAULT_RESOLUTION,
    smoothing_iterations: int = DEFAULT_SMOOTHING_ITERATIONS,
    time_limit_s: float | None = None,
) -> MotionResult:
    """A collision-free joint-space path from ``q_start`` to ``q_goal``, by RRT-Connect.

    The straight segment is tried first. A found path is shortened by ``smoothing_iterations``
    random shortcuts and interpolated so that no joint moves more than ``resolution`` radians
    between rows; every interpolated row has been checked. The arm and any held body are left as
    they were found.
    """
    started = time.perf_counter()
    checks = checker.num_checks
    arm = checker.arm
    _check_settings(max_iterations, step, resolution, smoothing_iterations, time_limit_s)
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
            waypoints, iterations = _rrt_connect(
                checker, start, goal, rng, max_iterations, step, resolution, deadline
            )
            if waypoints is None:
                failure = MotionFailure.NO_PATH
            else:
                waypoints = _shortcut(
                    checker, waypoints, rng, smoothing_iterations, resolution, deadline
                )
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
    max_iterations: int = DEFAULT_MAX_ITERATIONS,
    step: float = DEFAULT_STEP,
    resolution: float = DEFAULT_RESOLUTION,
    smoothing_iterations: int = DEFAULT_SMOOTHING_ITERATIONS,
    time_limit_s: float | None = None,
) -> MotionResult:
    """A collision-free path from ``q_start`` (default: now) that ends with the TCP at the pose.

    IK restarts (at most ``ik_attempts``, the first seeded at ``q_start``, so the nearest solution
    tends to come first) yield goal configurations; each new, collision-free one is handed to
    :func:`plan_path` (up to ``max_iterations`` each) until a path is found or ``ik_solutions``
    goals have been tried. The failure is NO_IK when no configuration reaches the pose,
    GOAL_IN_COLLISION when every one found collides, NO_PATH when goals were tried in vain.
    """
    started = time.perf_counter()
    checks = checker.num_checks
    arm = checker.arm
    _check_settings(max_iterations, step, resolution, smoothing_iterations, time_limit_s)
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
                max_iterations=max_iterations,
                step=step,
                resolution=resolution,
                smoothing_iterations=smoothing_iterations,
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


# --- RRT-Connect -------------------------------------------------------------------------------

_TRAPPED, _ADVANCED, _REACHED = 0, 1, 2


class _Tree:
    """A tree of configurations rooted at the start or the goal, stored in a growing array."""

    def __init__(self, root: FloatArray, capacity: int) -> None:
        self.nodes = np.empty((max(capacity, 16), root.shape[0]), dtype=np.float64)
        self.parents = np.empty(max(capacity, 16), dtype=np.intp)
        self.nodes[0] = root
        self.parents[0] = -1
        self.size = 1

    def add(self, q: FloatArray, parent: int) -> int:
        if self.size == len(self.nodes):
            self.nodes = np.concatenate([self.nodes, np.empty_like(self.nodes)])
            self.parents = np.concatenate([self.parents, np.empty_like(self.parents)])
        self.nodes[self.size] = q
        self.parents[self.size] = parent
        self.size += 1
        return self.size - 1

    def nearest(self, q: FloatArray) -> int:
        diff = self.nodes[: self.size] - q
        return int(np.argmin(np.einsum("ij,ij->i", diff, diff)))

    def branch(self, index: int) -> list[FloatArray]:
        """The configurations from node ``index`` up to the root."""
        out = []
        while index != -1:
            out.append(self.nodes[index].copy())
            index = int(self.parents[index])
        return out


def _rrt_connect(
    checker: CollisionChecker,
    start: FloatArray,
    goal: FloatArray,
    rng: np.random.Generator,
    max_iterations: int,
    step: float,
    resolution: float,
    deadline: float | None,
) -> tuple[list[FloatArray] | None, int]:
    """Waypoints from start to goal (a tree path) and the iterations used, or None."""
    arm = checker.arm
    capacity = 2 * max_iterations + 2
    tree_a, tree_b = _Tree(start, capacity), _Tree(goal, capacity)
    a_is_start = True
    for iteration in range(1, max_iterations + 1):
        if _late(deadline):
            return None, iteration - 1
        target = arm.sample_configuration(rng)
        status, new = _extend(checker, tree_a, target, step, resolution)
        if status != _TRAPPED:
            q_new = tree_a.nodes[new].copy()
            status, other = _extend(checker, tree_b, q_new, step, resolution)
            while status == _ADVANCED:
                status, other = _extend(checker, tree_b, q_new, step, resolution)
            if status == _REACHED:
                half_a = tree_a.branch(new)[::-1]
                half_b = tree_b.branch(other)[1:]  # its first node is q_new again
                path = half_a + half_b
                return (path if a_is_start else path[::-1]), iteration
        tree_a, tree_b = tree_b, tree_a
        a_is_start = not a_is_start
    return None, max_iterations


def _extend(
    checker: CollisionChecker, tree: _Tree, target: FloatArray, step: float, resolution: float
) -> tuple[int, int]:
    """Grow ``tree`` at most ``step`` towards ``target``: a status and the node it ended at."""
    near = tree.nearest(target)
    q_near = tree.nodes[near]
    delta = target - q_near
    distance = float(np.linalg.norm(delta))
    if distance < 1e-12:
        return _REACHED, near
    if distance <= step:
        q_new, status = target.copy(), _REACHED
    else:
        q_new, status = q_near + delta * (step / distance), _ADVANCED
    if not checker.segment_free(q_near, q_new, resolution, check_start=False):
        return _TRAPPED, near
    return status, tree.add(q_new, near)


# --- smoothing ---------------------------------------------------------------------------------


def _shortcut(
    checker: CollisionChecker,
    waypoints: list[FloatArray],
    rng: np.random.Generator,
    iterations: int,
    resolution: float,
    deadline: float | None,
) -> list[FloatArray]:
    """``waypoints`` with random pieces replaced by straight, collision-free shortcuts."""
    path = list(waypoints)
    for _ in range(iterations):
        if len(path) < 3 or _late(deadline):
            break
        lengths = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(path, axis=0), axis=1))])
        s1, s2 = np.sort(rng.uniform(0.0, lengths[-1], size=2))
        i = min(int(np.searchsorted(lengths, s1, side="right")) - 1, len(path) - 2)
        j = min(int(np.searchsorted(lengths, s2, side="right")) - 1, len(path) - 2)
        if i == j:
            continue  # both points on one straight segment: nothing to gain
        a = _point_on(path, lengths, i, s1)
        b = _point_on(path, lengths, j, s2)
        # The pieces kept on either side are re-interpolated later at other points than those
        # checked along their old segments, so they are checked again: every segment of the
        # result is checked exactly as it will be interpolated.
        if (
            checker.segment_free(a, b, resolution)
            and checker.segment_free(path[i], a, resolution, check_start=False)
            and checker.segment_free(b, path[j + 1], resolution, check_start=False)
        ):
            path = [*path[: i + 1], a, b, *path[j + 1 :]]
    return _drop_repeats(path)


def _point_on(path: list[FloatArray], lengths: FloatArray, i: int, s: float) -> FloatArray:
    """The configuration at arc length ``s`` on segment ``i`` of ``path``."""
    span = float(lengths[i + 1] - lengths[i])
    t = 0.0 if span <= 0.0 else (s - float(lengths[i])) / span
    return path[i] + min(max(t, 0.0), 1.0) * (path[i + 1] - path[i])


def _drop_repeats(path: list[FloatArray]) -> list[FloatArray]:
    """``path`` without consecutive duplicates (the ends are kept)."""
    out = [path[0]]
    for q in path[1:-1]:
        if float(np.max(np.abs(q - out[-1]))) > 1e-12:
            out.append(q)
    out.append(path[-1])
    return out


def _densify(waypoints: list[FloatArray], resolution: float) -> FloatArray:
    """The waypoints joined by :func:`interpolate`, as one read-only array."""
    pieces = [interpolate(a, b, resolution)[:-1] for a, b in itertools.pairwise(waypoints)]
    path = np.concatenate([*pieces, waypoints[-1][None]])
    path.setflags(write=False)
    return path


# --- checks ------------------------------------------------------------------------------------


def _check_settings(
    max_iterations: int,
    step: float,
    resolution: float,
    smoothing_iterations: int,
    time_limit_s: float | None,
) -> None:
    """A SimError naming the first planner setting out of range."""
    if max_iterations < 0 or smoothing_iterations < 0:
        raise SimError(
            f"max_iterations ({max_iterations}) and smoothing_iterations "
            f"({smoothing_iterations}) must be >= 0"
        )
    if not (step > 0 and math.isfinite(step)) or not (resolution > 0 and math.isfinite(resolution)):
        raise SimError(f"step ({step}) and resolution ({resolution}) must be positive radians")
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
