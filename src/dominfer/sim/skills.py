"""Skills: the motion planner C of every action of the vocabulary.

A skill takes the world and the action's arguments, checks the action is physically possible, finds
grasps or placements, solves IK, plans the arm's motion and executes it, attaching an object at the
grasp and releasing it at the placement. Planning happens first, on a copy of the state that is
put back: a skill that fails leaves the world as it was and reports a typed failure. Every call is
one motion-planner query.

Two fidelities (:class:`~dominfer.sim.world.Fidelity`): FULL plans collision-free joint paths with
an OMPL planner (:mod:`dominfer.sim.motion`, RRT-Connect unless the runner names another) between
the key poses and executes them; KINEMATIC solves collision-free IK at the key poses only and
interpolates between them.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from enum import Enum
from functools import partial

import numpy as np
from numpy.typing import ArrayLike

from dominfer.errors import SimError
from dominfer.logic.action import GroundAction
from dominfer.logic.action_names import skill_name
from dominfer.logic.task_problem import GRIPPER_OPEN
from dominfer.sim.ik import grasp_down_quaternion, solve_ik
from dominfer.sim.motion import DEFAULT_PLANNER, PLANNERS, MotionFailure, plan_path
from dominfer.sim.placement import (
    CLEARANCE,
    area_spot,
    resting_on,
    supports_of,
    table_spot,
    top_spot,
)
from dominfer.sim.world import Fidelity, World

FRAME_HZ = 30  # how often the frame hook sees the world, in sim time
JOINT_SPEED = 1.2  # rad/s of the fastest joint while moving
APPROACH = 0.12  # m above a grasp or a placement, where the straight descent starts
GRASP_MARGIN = 0.004  # m the fingers press into the object's width when closed on it
PRESHAPE = 0.016  # m the fingers open beyond the object's width before a grasp
MAX_GRASP_WIDTH = 0.075  # m: wider objects cannot be grasped
OVERHANG = 0.001  # m an object stacked on another may be wider than it before it is unstable
PLACEMENT_TRIES = 4  # free spots sampled for a placement before the arm's failure is final
PROCESS_S = 2.0  # s a wash, a cook, a drawing or a label takes
COOKED_C = 100.0
ROOM_C = 20.0


class SkillFailure(Enum):
    """Why a skill did not run."""

    PRECONDITION = "precondition physically violated"
    NO_PLACEMENT = "no free placement"
    NO_IK = "no inverse-kinematics solution"
    NO_PATH = "no collision-free path"
    COLLISION = "key pose in collision"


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


class _FailedError(Exception):
    def __init__(self, failure: SkillFailure, message: str) -> None:
        super().__init__(message)
        self.failure = failure
        self.message = message


# --- the plan of one skill: segments executed after planning succeeded ---------------------------


@dataclass(frozen=True)
class _Move:
    path: np.ndarray  # (k, 7) joint configurations, the first one the arm's current one


@dataclass(frozen=True)
class _Grasp:
    name: str
    width: float


@dataclass(frozen=True)
class _Release:
    pass


@dataclass(frozen=True)
class _Open:
    width: float


@dataclass(frozen=True)
class _Ramp:
    """Change a property linearly over the segment while the arm moves along ``path``."""

    name: str
    key: str
    start: float
    end: float
    path: np.ndarray


@dataclass(frozen=True)
class _Teleport:
    name: str
    position: tuple[float, float, float]
    quaternion: tuple[float, float, float, float]


_Segment = _Move | _Grasp | _Release | _Open | _Ramp | _Teleport

FrameHook = Callable[[World], None]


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
        skill = SKILLS.get(skill_name(action.name))
        if skill is None:
            raise SimError(f"no skill for action {action.name!r} (known: {', '.join(SKILLS)})")
        self.queries += 1
        started = time.perf_counter()
        start_ns = self.world.clock_ns
        planner = _Planner(self.world, self.rng, self.motion_planner)
        try:
            with self.world.preserved():
                skill(planner, *action.objects)
            segments = planner.segments
        except _FailedError as failed:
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

    def _run(self, segment: _Segment) -> None:
        w = self.world
        if isinstance(segment, _Grasp):
            w.grasp(segment.name, segment.width)
        elif isinstance(segment, _Release):
            w.release()
        elif isinstance(segment, _Open):
            w.arm.set_gripper(segment.width)
        elif isinstance(segment, _Teleport):
            w.set_pose(segment.name, segment.position, segment.quaternion)
        elif isinstance(segment, _Move):
            self._follow(segment.path, None)
        else:
            self._follow(segment.path, segment)

    def _follow(self, path: np.ndarray, ramp: _Ramp | None) -> None:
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


class _Planner:
    """Plans one skill on the world (whose state is put back afterwards) into segments."""

    def __init__(self, world: World, rng: np.random.Generator, motion_planner: str) -> None:
        self.world = world
        self.rng = rng
        self.motion_planner = motion_planner  # the name of the planner of FULL-fidelity paths
        self.segments: list[_Segment] = []
        self.checks = 0  # collision checks made while planning, for the skill's statistics

    # --- primitives ----------------------------------------------------------------------------

    def move_to(
        self, position: ArrayLike, quaternion: np.ndarray, ignore: Sequence[str] = ()
    ) -> np.ndarray:
        """Plan the arm to a TCP pose, append the motion, and leave the arm there."""
        w = self.world
        checker = w.checker(ignore=ignore)
        q_now = w.arm.configuration()
        q_goal = solve_ik(
            w.arm, position, quaternion, attempts=12, rng=self.rng, seed_q=q_now, checker=checker
        )
        if q_goal is None:
            bare = solve_ik(w.arm, position, quaternion, attempts=4, rng=self.rng, seed_q=q_now)
            failure = SkillFailure.NO_IK if bare is None else SkillFailure.COLLISION
            where = np.round(np.asarray(position, dtype=np.float64), 3).tolist()
            raise _FailedError(failure, f"{failure.value} at TCP {where}")
        if w.fidelity is Fidelity.FULL:
            result = plan_path(
                checker,
                q_now,
                q_goal,
                rng=self.rng,
                planner=self.motion_planner,
                max_iterations=1500,
            )
            self.checks += result.stats.collision_checks
            if result.path is None:
                failure = (
                    SkillFailure.COLLISION
                    if result.failure is not MotionFailure.NO_PATH
                    else SkillFailure.NO_PATH
                )
                where = np.round(np.asarray(position, dtype=np.float64), 3).tolist()
                raise _FailedError(failure, f"{failure.value} to TCP {where}")
            path = result.path
        else:
            self.checks += checker.num_checks
            path = np.stack([q_now, q_goal])
        w.set_arm(q_goal)
        self.segments.append(_Move(path))
        return q_goal

    def grasp(self, name: str, width: float) -> None:
        self.world.grasp(name, width)
        self.segments.append(_Grasp(name, width))

    def release(self) -> None:
        self.world.release()
        self.segments.append(_Release())

    def open_to(self, width: float) -> None:
        """Pre-shape the open gripper, so that its fingers pass between close neighbours."""
        width = min(width, GRIPPER_OPEN)
        self.world.arm.set_gripper(width)
        self.segments.append(_Open(width))

    def ramp(self, name: str, key: str, start: float, end: float, path: np.ndarray) -> None:
        self.world.set_property(name, key, end)
        self.segments.append(_Ramp(name, key, start, end, path))

    def teleport(self, name: str, position: ArrayLike, yaw: float) -> None:
        quat = (0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2))
        x, y, z = np.asarray(position, dtype=np.float64)
        pos = (float(x), float(y), float(z))
        self.world.set_pose(name, pos, quat)
        self.segments.append(_Teleport(name, pos, quat))

    # --- checks --------------------------------------------------------------------------------

    def require(self, ok: bool, message: str) -> None:
        if not ok:
            raise _FailedError(SkillFailure.PRECONDITION, message)

    def hand_empty(self) -> None:
        held = self.world.held
        self.require(held is None, f"the gripper already holds {held}")

    def holds(self, name: str) -> None:
        held = self.world.held
        self.require(held == name, f"the gripper holds {held or 'nothing'}, not {name}")

    def movable(self, name: str) -> None:
        self.require(not self.world.obj(name).fixture, f"{name} is a fixture and cannot be moved")

    def clear(self, name: str) -> None:
        above = resting_on(self.world, name)
        self.require(not above, f"{name} is not clear: {', '.join(above)} rests on it")


def _grasp_candidates(world: World, name: str) -> list[tuple[float, float]]:
    """Top-down grasps of ``name`` as (TCP yaw, width between the fingers), best first.

    The fingers close across the narrower horizontal side; for a square footprint across either.
    Each grasp also comes turned by half a turn, which the wrist may reach more easily.
    """
    _, quat = world.pose(name)
    theta = 2.0 * math.atan2(quat[2], quat[3])  # objects stand upright: their yaw about z
    sx, sy, _ = world.obj(name).spec.size
    across_x = (theta + math.pi / 2, sx)  # fingers close along the object's local x axis
    across_y = (theta, sy)
    if abs(sx - sy) < 1e-3:  # a square footprint: either way
        first = [across_y, across_x]
    elif sx < sy:
        first = [across_x]
    else:
        first = [across_y]
    return [(yaw + turn, width) for yaw, width in first for turn in (0.0, math.pi)]


def _try_each(pl: _Planner, options: Sequence[Callable[[], None]]) -> None:
    """Run the first option that plans; the world and segments are put back after each failure."""
    failures: list[_FailedError] = []
    for option in options:
        mark = len(pl.segments)
        before = pl.world.snapshot()  # an option may have grasped or let go before it failed
        try:
            option()
            return
        except _FailedError as failed:
            if failed.failure in (SkillFailure.PRECONDITION, SkillFailure.NO_PLACEMENT):
                raise
            failures.append(failed)
            del pl.segments[mark:]
            pl.world.restore(before)
    order = [SkillFailure.NO_PATH, SkillFailure.COLLISION, SkillFailure.NO_IK]
    worst = min(failures, key=lambda f: order.index(f.failure))
    raise _FailedError(worst.failure, f"{worst.message} (tried {len(failures)} options)")


def _tcp_height_for(world: World, name: str) -> float:
    """Where the TCP grasps: at the box centre, but with the fingertips above what is below."""
    pos, _ = world.pose(name)
    return max(float(pos[2]), world.bottom(name) + 0.012)


# --- the skills ----------------------------------------------------------------------------------


def _pick(pl: _Planner, o: str, *, from_: str | None = None) -> None:
    w = pl.world
    pl.movable(o)
    pl.hand_empty()
    pl.clear(o)
    below = supports_of(w, o)
    if from_ is not None:
        pl.require(from_ in below, f"{o} does not rest on {from_}")
    grasps = _grasp_candidates(w, o)
    width = grasps[0][1]
    pl.require(width <= MAX_GRASP_WIDTH, f"{o} is {width:.3f} m wide, too wide to grasp")
    pos, _ = w.pose(o)
    z = _tcp_height_for(w, o)

    def reach(yaw: float, width: float) -> Callable[[], None]:
        def run() -> None:
            quat = grasp_down_quaternion(yaw)
            pl.open_to(width + PRESHAPE)
            pl.move_to((pos[0], pos[1], z + APPROACH), quat)
            pl.move_to((pos[0], pos[1], z), quat, ignore=[o])
            pl.grasp(o, max(width - GRASP_MARGIN, 0.0))
            pl.move_to((pos[0], pos[1], z + APPROACH), quat, ignore=below)

        return run

    _try_each(pl, [reach(yaw, width) for yaw, width in grasps])


def _place_at(pl: _Planner, o: str, spot: tuple[float, float, float], support: list[str]) -> None:
    """Carry held ``o`` so that its box centre is over (x, y) and its bottom at z, and let go."""
    w = pl.world
    pos, _ = w.pose(o)
    tcp, quat = w.arm.tcp_pose()
    bottom = w.bottom(o)
    dx, dy = spot[0] - pos[0], spot[1] - pos[1]
    dz = spot[2] + CLEARANCE - bottom
    target = (tcp[0] + dx, tcp[1] + dy, tcp[2] + dz)
    pl.move_to((target[0], target[1], target[2] + APPROACH), quat)
    pl.move_to(target, quat, ignore=support)
    pl.release()
    pl.move_to((target[0], target[1], target[2] + APPROACH), quat, ignore=[o, *support])


def _place_on_a_free_spot(
    pl: _Planner,
    o: str,
    find: Callable[[], tuple[float, float, float] | None],
    support: list[str],
    where: str,
) -> None:
    """Place held ``o`` on a free spot that ``find`` samples; when the arm cannot reach one
    (no IK, a key pose in collision, no path), sample another, up to PLACEMENT_TRIES spots."""

    def attempt() -> None:
        spot = find()
        if spot is None:
            raise _FailedError(SkillFailure.NO_PLACEMENT, f"no free spot {where} for {o}")
        _place_at(pl, o, spot, support)

    _try_each(pl, [attempt] * PLACEMENT_TRIES)


def _put_down(pl: _Planner, o: str) -> None:
    pl.holds(o)
    find = partial(table_spot, pl.world, o, pl.rng)
    _place_on_a_free_spot(pl, o, find, ["table"], "on the table")


def _place_in(pl: _Planner, o: str, area: str, kind: str) -> None:
    pl.holds(o)
    t = pl.world.obj(area).spec.type
    pl.require(t == kind, f"{area} is a {t}, not a {kind}")
    find = partial(area_spot, pl.world, o, area, pl.rng)
    _place_on_a_free_spot(pl, o, find, [area, "table"], f"in {area}")


def _the(pl: _Planner, kind: str) -> str:
    found = pl.world.of_type(kind)
    pl.require(bool(found), f"there is no {kind} in this world")
    return found[0].name


def _place(pl: _Planner, o: str, r: str) -> None:
    _place_in(pl, o, r, "region")


def _put_in_sink(pl: _Planner, o: str) -> None:
    _place_in(pl, o, _the(pl, "sink"), "sink")


def _put_on_stove(pl: _Planner, o: str) -> None:
    _place_in(pl, o, _the(pl, "stove"), "stove")


def _put_in_bin(pl: _Planner, o: str) -> None:
    _place_in(pl, o, _the(pl, "bin"), "bin")


def _stack(pl: _Planner, o: str, u: str) -> None:
    pl.holds(o)
    pl.require(u != o, f"{o} cannot be stacked on itself")
    pl.require(not pl.world.obj(u).fixture or pl.world.obj(u).spec.type == "peg",
               f"{u} is a fixture to put things in, not on")  # fmt: skip
    pl.clear(u)
    top, bottom = _footprint_extent(pl.world, o), _footprint_extent(pl.world, u)
    pl.require(
        top <= bottom + OVERHANG,
        f"{o} ({top:.3f} m) would overhang {u} ({bottom:.3f} m): it rests only on one as wide",
    )
    _place_at(pl, o, top_spot(pl.world, u), [u])


def _footprint_extent(world: World, name: str) -> float:
    """The larger horizontal side of an object's box."""
    size = world.obj(name).spec.size
    return max(size[0], size[1])


def _place_on_peg(pl: _Planner, o: str, peg: str) -> None:
    pl.holds(o)
    pl.require(pl.world.obj(peg).spec.type == "peg", f"{peg} is not a peg")
    top = peg
    while True:  # climb the stack threaded on the peg
        above = resting_on(pl.world, top)
        if not above:
            break
        top = above[0]
    _place_at(pl, o, top_spot(pl.world, top), [top])


def _unstack(pl: _Planner, o: str, u: str) -> None:
    _pick(pl, o, from_=u)


def _above(pl: _Planner, name: str, height: float) -> np.ndarray:
    pos, _ = pl.world.pose(name)
    return np.array([pos[0], pos[1], pl.world.top(name) + height])


def _process(pl: _Planner, o: str, key: str, start: float, end: float, *, hover: float) -> None:
    """Hover over ``o``, then work on it in small circles while property ``key`` ramps."""
    quat = grasp_down_quaternion(0.0)
    centre = _above(pl, o, hover)
    q0 = pl.move_to(centre, quat)
    circle = []
    for k in range(1, 7):
        a = 2 * math.pi * k / 6
        circle.append(
            pl.move_to(centre + np.array([0.02 * math.cos(a), 0.02 * math.sin(a), 0.0]), quat)
        )
    pl.segments[-6:] = []  # the circle is executed as one ramp, below
    pl.ramp(o, key, start, end, np.stack([q0, *circle]))


def _wash(pl: _Planner, o: str) -> None:
    pl.hand_empty()
    sink = _the(pl, "sink")
    pl.require(sink in supports_of(pl.world, o), f"{o} is not in the sink")
    dirt = pl.world.property(o, "dirt")
    pl.require(dirt is not None, f"{o} cannot be washed: it has no dirt to wash off")
    _process(pl, o, "dirt", float(dirt or 0.0), 0.0, hover=0.06)


def _cook(pl: _Planner, o: str) -> None:
    pl.hand_empty()
    stove = _the(pl, "stove")
    pl.require(stove in supports_of(pl.world, o), f"{o} is not on the stove")
    temperature = pl.world.property(o, "temperature")
    pl.require(temperature is not None, f"{o} cannot be cooked: it has no temperature")
    _process(pl, o, "temperature", float(temperature or ROOM_C), COOKED_C, hover=0.1)


def _with_pen(pl: _Planner, pen: str, target: str, key: str) -> None:
    """Move the held pen's lower side onto ``target`` and work it while ``key`` ramps to 1."""
    w = pl.world
    pl.holds(pen)
    pl.require(w.obj(pen).spec.type == "pen", f"{pen} is not a pen")
    pl.require(w.held != target, f"{target} is held by the gripper")
    pl.clear(target)
    value = w.property(target, key) or 0.0
    tcp, quat = w.arm.tcp_pose()
    lift = tcp[2] - w.bottom(pen)  # TCP height over the pen's lower side
    centre = _above(pl, target, float(lift) + 0.003)
    pl.move_to(centre + np.array([0.0, 0.0, APPROACH]), quat)
    q1 = pl.move_to(centre, quat, ignore=[target])
    strokes = [
        pl.move_to(centre + np.array([0.02 * s, 0.015 * s, 0.0]), quat, ignore=[target])
        for s in (-1, 1)
    ]
    pl.segments[-2:] = []
    pl.ramp(target, key, value, 1.0, np.stack([q1, *strokes, q1]))
    pl.move_to(centre + np.array([0.0, 0.0, APPROACH]), quat, ignore=[target])


def _draw(pl: _Planner, pen: str, paper: str) -> None:
    pl.require(pl.world.obj(paper).spec.type == "paper", f"{paper} is not paper")
    _with_pen(pl, pen, paper, "ink")


def _label(pl: _Planner, pen: str, o: str) -> None:
    pl.movable(o)
    _with_pen(pl, pen, o, "label")


def _push(pl: _Planner, o: str) -> None:
    pl.hand_empty()
    pl.movable(o)
    pl.clear(o)
    w = pl.world
    pos, quat = w.pose(o)
    behind = pos[0] - w.obj(o).spec.size[0] / 2 - 0.03
    grip = grasp_down_quaternion(math.pi / 2)
    z = max(w.bottom(o) + 0.015, 0.015)
    pl.move_to((behind, pos[1], z + APPROACH), grip)
    pl.move_to((behind, pos[1], z), grip, ignore=[o])
    pl.move_to((behind + 0.05, pos[1], z), grip, ignore=[o, *supports_of(w, o)])
    yaw = 2.0 * math.atan2(quat[2], quat[3])
    pl.teleport(o, (pos[0] + 0.05, pos[1], pos[2]), yaw)
    pl.move_to((behind + 0.05, pos[1], z + APPROACH), grip, ignore=[o])


def _rotate(pl: _Planner, o: str) -> None:
    pl.hand_empty()
    pl.movable(o)
    pl.clear(o)
    w = pl.world
    pos, quat = w.pose(o)
    yaw, width = _grasp_candidates(w, o)[0]
    pl.require(width <= MAX_GRASP_WIDTH, f"{o} is too wide to grasp")
    z = _tcp_height_for(w, o)
    pl.move_to((pos[0], pos[1], z + APPROACH), grasp_down_quaternion(yaw))
    pl.move_to((pos[0], pos[1], z), grasp_down_quaternion(yaw), ignore=[o])
    pl.move_to((pos[0], pos[1], z), grasp_down_quaternion(yaw + math.pi / 2), ignore=[o])
    pl.teleport(o, pos, 2.0 * math.atan2(quat[2], quat[3]) + math.pi / 2)
    pl.move_to((pos[0], pos[1], z + APPROACH), grasp_down_quaternion(yaw + math.pi / 2), ignore=[o])


def _inspect(pl: _Planner, o: str) -> None:
    pl.hand_empty()
    quat = grasp_down_quaternion(0.0)
    pl.move_to(_above(pl, o, 0.15), quat)
    pl.move_to(_above(pl, o, 0.25), quat)


SKILLS: dict[str, Callable[..., None]] = {
    "pick": _pick,
    "put_down": _put_down,
    "place": _place,
    "stack": _stack,
    "unstack": _unstack,
    "put_in_sink": _put_in_sink,
    "put_on_stove": _put_on_stove,
    "put_in_bin": _put_in_bin,
    "place_on_peg": _place_on_peg,
    "wash": _wash,
    "cook": _cook,
    "draw": _draw,
    "label": _label,
    "push": _push,
    "rotate": _rotate,
    "inspect": _inspect,
}
"""The skill of every action of the vocabulary, by action name."""
