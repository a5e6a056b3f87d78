"""The motion primitives a skill is composed from: :class:`Motion`.

A skill (dominfer's own in :mod:`dominfer.sim.builtin_skills`, a plugin's registered with
:meth:`dominfer.plugins.Plugin.skill`) plans its action on a :class:`Motion` of the world: checks
(``require``, ``holds``, ``clear``…), queries (``pose``, ``supports``, ``the``…), composites that
know how a Panda grasps and places (``pick``, ``place_on_table``, ``place_in``, ``place_on``,
``process``, ``use_tool``) and the elementary moves they are made of (``move_to``, ``grasp``,
``release``, ``ramp``…). Planning runs on the world, whose state the runner puts back; what it
appends to :attr:`Motion.segments` is executed when the whole skill planned. A skill fails with
:meth:`Motion.fail` (:class:`SkillFailedError`), naming a
:class:`~dominfer.logic.skill_api.SkillFailure`.

Two fidelities (:class:`~dominfer.sim.fidelity.Fidelity`): FULL plans collision-free joint paths
with an OMPL planner (:mod:`dominfer.sim.motion`) between the key poses; KINEMATIC solves
collision-free IK at the key poses only and interpolates between them.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from functools import partial
from typing import NoReturn

import numpy as np
from numpy.typing import ArrayLike

from dominfer.errors import SimError
from dominfer.logic.skill_api import SkillFailure
from dominfer.logic.task_problem import GRIPPER_OPEN
from dominfer.sim.ik import grasp_down_quaternion, solve_ik
from dominfer.sim.motion import MotionFailure, plan_path
from dominfer.sim.placement import (
    CLEARANCE,
    area_spot,
    resting_on,
    supports_of,
    table_spot,
    top_spot,
)
from dominfer.sim.world import Fidelity, World

APPROACH = 0.12  # m above a grasp or a placement, where the straight descent starts
GRASP_MARGIN = 0.004  # m the fingers press into the object's width when closed on it
PRESHAPE = 0.016  # m the fingers open beyond the object's width before a grasp
MAX_GRASP_WIDTH = 0.075  # m: wider objects cannot be grasped
PLACEMENT_TRIES = 4  # free spots sampled for a placement before the arm's failure is final


class SkillFailedError(Exception):
    """A skill did not run: ``failure`` says why, ``message`` in words."""

    def __init__(self, failure: SkillFailure, message: str) -> None:
        super().__init__(message)
        self.failure = failure
        self.message = message


# --- the plan of one skill: segments executed after planning succeeded ---------------------------


@dataclass(frozen=True)
class Move:
    """Follow a joint path; the first configuration is the arm's current one."""

    path: np.ndarray  # (k, 7)


@dataclass(frozen=True)
class Grasp:
    """Close on an object."""

    name: str
    width: float


@dataclass(frozen=True)
class Release:
    """Let go of the held object."""


@dataclass(frozen=True)
class Open:
    """Open the fingers."""

    width: float


@dataclass(frozen=True)
class Ramp:
    """Change a property linearly over the segment while the arm moves along ``path``."""

    name: str
    key: str
    start: float
    end: float
    path: np.ndarray


@dataclass(frozen=True)
class Teleport:
    """Set an object's pose."""

    name: str
    position: tuple[float, float, float]
    quaternion: tuple[float, float, float, float]


Segment = Move | Grasp | Release | Open | Ramp | Teleport


class Motion:
    """The motion primitives of one skill call: plans on the world (whose state is put back
    afterwards) into segments that the runner executes once the whole skill planned.

    It implements :class:`dominfer.logic.skill_api.Motion`, the protocol a plugin's skills are
    written against; dominfer's own skills (:mod:`dominfer.sim.builtin_skills`) use nothing
    else.
    """

    def __init__(self, world: World, rng: np.random.Generator, motion_planner: str) -> None:
        self.world = world
        self.rng = rng
        self.motion_planner = motion_planner  # the name of the planner of FULL-fidelity paths
        self.segments: list[Segment] = []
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
            raise SkillFailedError(failure, f"{failure.value} at TCP {where}")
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
                raise SkillFailedError(failure, f"{failure.value} to TCP {where}")
            path = result.path
        else:
            self.checks += checker.num_checks
            path = np.stack([q_now, q_goal])
        w.set_arm(q_goal)
        self.segments.append(Move(path))
        return q_goal

    def grasp(self, name: str, width: float) -> None:
        """Close the fingers to ``width`` on ``name``, which moves with the hand from now on."""
        self.world.grasp(name, width)
        self.segments.append(Grasp(name, width))

    def release(self) -> None:
        """Let go of the held object."""
        self.world.release()
        self.segments.append(Release())

    def open_to(self, width: float) -> None:
        """Pre-shape the open gripper, so that its fingers pass between close neighbours."""
        width = min(width, GRIPPER_OPEN)
        self.world.arm.set_gripper(width)
        self.segments.append(Open(width))

    def ramp(self, name: str, key: str, start: float, end: float, path: np.ndarray) -> None:
        """Change ``name``'s property ``key`` from ``start`` to ``end`` while the arm follows
        ``path`` (joint configurations)."""
        self.world.set_property(name, key, end)
        self.segments.append(Ramp(name, key, start, end, path))

    def teleport(self, name: str, position: ArrayLike, yaw: float) -> None:
        """Set ``name``'s pose (upright, turned ``yaw`` about z)."""
        quat = (0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2))
        x, y, z = np.asarray(position, dtype=np.float64)
        pos = (float(x), float(y), float(z))
        self.world.set_pose(name, pos, quat)
        self.segments.append(Teleport(name, pos, quat))

    # --- checks --------------------------------------------------------------------------------

    def fail(self, failure: SkillFailure, message: str) -> NoReturn:
        """Stop the skill: it did not run, for ``failure``."""
        if not isinstance(failure, SkillFailure):
            raise SimError(f"a skill failed with {failure!r}, not a SkillFailure")
        raise SkillFailedError(failure, message)

    def require(self, ok: bool, message: str) -> None:
        """A violated precondition unless ``ok``."""
        if not ok:
            raise SkillFailedError(SkillFailure.PRECONDITION, message)

    def hand_empty(self) -> None:
        """A violated precondition unless the gripper is empty."""
        held = self.world.held
        self.require(held is None, f"the gripper already holds {held}")

    def holds(self, name: str) -> None:
        """A violated precondition unless the gripper holds ``name``."""
        held = self.world.held
        self.require(held == name, f"the gripper holds {held or 'nothing'}, not {name}")

    def movable(self, name: str) -> None:
        """A violated precondition if ``name`` is a fixture."""
        self.require(not self.world.obj(name).fixture, f"{name} is a fixture and cannot be moved")

    def clear(self, name: str) -> None:
        """A violated precondition if something rests on ``name``."""
        above = resting_on(self.world, name)
        self.require(not above, f"{name} is not clear: {', '.join(above)} rests on it")

    # --- what the world is like ----------------------------------------------------------------

    @property
    def held(self) -> str | None:
        """The object in the gripper, if any."""
        return self.world.held

    def type_of(self, name: str) -> str:
        """The object type of ``name``."""
        return self.world.obj(name).spec.type

    def is_fixture(self, name: str) -> bool:
        """True when ``name`` stays where it is (its type is a fixture type)."""
        return self.world.obj(name).fixture

    def pose(self, name: str) -> tuple[np.ndarray, np.ndarray]:
        """``name``'s box centre (3,) and orientation quaternion (x, y, z, w) (4,)."""
        return self.world.pose(name)

    def size(self, name: str) -> tuple[float, float, float]:
        """``name``'s full box extents."""
        return self.world.obj(name).spec.size

    def top(self, name: str) -> float:
        """The height of ``name``'s top."""
        return self.world.top(name)

    def bottom(self, name: str) -> float:
        """The height of ``name``'s bottom."""
        return self.world.bottom(name)

    def property(self, name: str, key: str) -> float | None:
        """``name``'s value of property ``key``, None when it has none."""
        return self.world.property(name, key)

    def supports(self, name: str) -> list[str]:
        """The objects ``name`` rests on or in."""
        return supports_of(self.world, name)

    def resting_on(self, name: str) -> list[str]:
        """The objects resting on ``name``."""
        return resting_on(self.world, name)

    def the(self, type_name: str) -> str:
        """The object of type ``type_name`` (the first, when there are several); a violated
        precondition when there is none."""
        found = self.world.of_type(type_name)
        self.require(bool(found), f"there is no {type_name} in this world")
        return found[0].name

    def down(self, yaw: float) -> np.ndarray:
        """The tool-centre-point orientation of a top-down grasp turned ``yaw`` about z."""
        return grasp_down_quaternion(yaw)

    def grasp_candidates(self, name: str) -> list[tuple[float, float]]:
        """Top-down grasps of ``name`` as (TCP yaw, width between the fingers), best first.

        The fingers close across the narrower horizontal side; for a square footprint across
        either. Each grasp also comes turned by half a turn, which the wrist may reach more easily.
        """
        _, quat = self.world.pose(name)
        theta = 2.0 * math.atan2(quat[2], quat[3])  # objects stand upright: their yaw about z
        sx, sy, _ = self.world.obj(name).spec.size
        across_x = (theta + math.pi / 2, sx)  # fingers close along the object's local x axis
        across_y = (theta, sy)
        if abs(sx - sy) < 1e-3:  # a square footprint: either way
            first = [across_y, across_x]
        elif sx < sy:
            first = [across_x]
        else:
            first = [across_y]
        return [(yaw + turn, width) for yaw, width in first for turn in (0.0, math.pi)]

    def grasp_height(self, name: str) -> float:
        """Where the TCP grasps: at the box centre, but with the fingertips above what is below."""
        pos, _ = self.world.pose(name)
        return max(float(pos[2]), self.world.bottom(name) + 0.012)

    # --- composite primitives ------------------------------------------------------------------

    def pick(self, name: str, *, from_: str | None = None) -> None:
        """Grasp movable ``name`` from above (it must be clear, the hand empty) and lift it;
        ``from_``: it must rest on that object."""
        w = self.world
        o = name
        self.movable(o)
        self.hand_empty()
        self.clear(o)
        below = supports_of(w, o)
        if from_ is not None:
            self.require(from_ in below, f"{o} does not rest on {from_}")
        grasps = self.grasp_candidates(o)
        width = grasps[0][1]
        self.require(width <= MAX_GRASP_WIDTH, f"{o} is {width:.3f} m wide, too wide to grasp")
        pos, _ = w.pose(o)
        z = self.grasp_height(o)

        def reach(yaw: float, width: float) -> Callable[[], None]:
            def run() -> None:
                quat = grasp_down_quaternion(yaw)
                self.open_to(width + PRESHAPE)
                self.move_to((pos[0], pos[1], z + APPROACH), quat)
                self.move_to((pos[0], pos[1], z), quat, ignore=[o])
                self.grasp(o, max(width - GRASP_MARGIN, 0.0))
                self.move_to((pos[0], pos[1], z + APPROACH), quat, ignore=below)

            return run

        self._try_each([reach(yaw, width) for yaw, width in grasps])

    def place_on_table(self, name: str) -> None:
        """Put held ``name`` down on a free spot of the table."""
        self.holds(name)
        find = partial(table_spot, self.world, name, self.rng)
        self._place_on_a_free_spot(name, find, ["table"], "on the table")

    def place_in(self, name: str, area: str, *, kind: str | None = None) -> None:
        """Put held ``name`` down on a free spot in or on fixture ``area`` (a tray, a region, a
        stove); ``kind``: ``area`` must be of that type."""
        self.holds(name)
        if kind is not None:
            t = self.world.obj(area).spec.type
            self.require(t == kind, f"{area} is a {t}, not a {kind}")
        find = partial(area_spot, self.world, name, area, self.rng)
        self._place_on_a_free_spot(name, find, [area, "table"], f"in {area}")

    def place_on(self, name: str, support: str) -> None:
        """Put held ``name`` down centred on top of ``support``."""
        self._place_at(name, top_spot(self.world, support), [support])

    def process(self, name: str, key: str, start: float, end: float, *, hover: float) -> None:
        """Hover ``hover`` above ``name`` and work on it in small circles while its property
        ``key`` changes from ``start`` to ``end``."""
        quat = grasp_down_quaternion(0.0)
        centre = self._above(name, hover)
        q0 = self.move_to(centre, quat)
        circle = []
        for k in range(1, 7):
            a = 2 * math.pi * k / 6
            circle.append(
                self.move_to(centre + np.array([0.02 * math.cos(a), 0.02 * math.sin(a), 0.0]), quat)
            )
        self.segments[-6:] = []  # the circle is executed as one ramp, below
        self.ramp(name, key, start, end, np.stack([q0, *circle]))

    def use_tool(self, tool: str, target: str, key: str, *, tool_type: str | None = None) -> None:
        """Move held ``tool``'s lower side onto ``target`` and work it while ``target``'s
        property ``key`` rises to 1; ``tool_type``: the tool must be of that type."""
        w = self.world
        self.holds(tool)
        if tool_type is not None:
            self.require(w.obj(tool).spec.type == tool_type, f"{tool} is not a {tool_type}")
        self.require(w.held != target, f"{target} is held by the gripper")
        self.clear(target)
        value = w.property(target, key) or 0.0
        tcp, quat = w.arm.tcp_pose()
        lift = tcp[2] - w.bottom(tool)  # TCP height over the tool's lower side
        centre = self._above(target, float(lift) + 0.003)
        self.move_to(centre + np.array([0.0, 0.0, APPROACH]), quat)
        q1 = self.move_to(centre, quat, ignore=[target])
        strokes = [
            self.move_to(centre + np.array([0.02 * s, 0.015 * s, 0.0]), quat, ignore=[target])
            for s in (-1, 1)
        ]
        self.segments[-2:] = []
        self.ramp(target, key, value, 1.0, np.stack([q1, *strokes, q1]))
        self.move_to(centre + np.array([0.0, 0.0, APPROACH]), quat, ignore=[target])

    # --- helpers of the composites -------------------------------------------------------------

    def _above(self, name: str, height: float) -> np.ndarray:
        pos, _ = self.world.pose(name)
        return np.array([pos[0], pos[1], self.world.top(name) + height])

    def _try_each(self, options: Sequence[Callable[[], None]]) -> None:
        """Run the first option that plans; the world and segments are put back after each
        failure."""
        failures: list[SkillFailedError] = []
        for option in options:
            mark = len(self.segments)
            before = self.world.snapshot()  # an option may have grasped or let go before failing
            try:
                option()
                return
            except SkillFailedError as failed:
                if failed.failure in (SkillFailure.PRECONDITION, SkillFailure.NO_PLACEMENT):
                    raise
                failures.append(failed)
                del self.segments[mark:]
                self.world.restore(before)
        order = [SkillFailure.NO_PATH, SkillFailure.COLLISION, SkillFailure.NO_IK]
        worst = min(failures, key=lambda f: order.index(f.failure))
        raise SkillFailedError(worst.failure, f"{worst.message} (tried {len(failures)} options)")

    def _place_at(self, o: str, spot: tuple[float, float, float], support: list[str]) -> None:
        """Carry held ``o`` so that its box centre is over (x, y) and its bottom at z, and let
        go."""
        w = self.world
        pos, _ = w.pose(o)
        tcp, quat = w.arm.tcp_pose()
        bottom = w.bottom(o)
        dx, dy = spot[0] - pos[0], spot[1] - pos[1]
        dz = spot[2] + CLEARANCE - bottom
        target = (tcp[0] + dx, tcp[1] + dy, tcp[2] + dz)
        self.move_to((target[0], target[1], target[2] + APPROACH), quat)
        self.move_to(target, quat, ignore=support)
        self.release()
        self.move_to((target[0], target[1], target[2] + APPROACH), quat, ignore=[o, *support])

    def _place_on_a_free_spot(
        self,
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
                raise SkillFailedError(SkillFailure.NO_PLACEMENT, f"no free spot {where} for {o}")
            self._place_at(o, spot, support)

        self._try_each([attempt] * PLACEMENT_TRIES)
