"""What a skill is given: the motion primitives of the simulator, and the ways a skill fails.

A skill (:meth:`dominfer.logic.registry.Plugin.skill`) is ``fn(motion, *objects)``: it plans the
action on ``motion`` — the simulator's :class:`dominfer.sim.primitives.Motion`, which this
protocol describes so that a plugin can be written, type-checked and imported without loading
the simulator. Planning happens on a copy of the world that is put back; the segments the
primitives append are executed only when the whole skill planned. A skill fails with
:meth:`Motion.fail` (or :meth:`Motion.require`), naming a :class:`SkillFailure`: the TAMP check
replans around a motion failure and counts a violated precondition against the domain.
"""

from __future__ import annotations

from collections.abc import Sequence
from enum import Enum
from typing import NoReturn, Protocol

import numpy as np
from numpy.typing import ArrayLike


class SkillFailure(Enum):
    """Why a skill did not run."""

    PRECONDITION = "precondition physically violated"
    NO_PLACEMENT = "no free placement"
    NO_IK = "no inverse-kinematics solution"
    NO_PATH = "no collision-free path"
    COLLISION = "key pose in collision"


class Motion(Protocol):
    """The motion primitives a skill composes (lengths in metres, world frame, z up)."""

    rng: np.random.Generator  # the skill's seeded random choices

    # --- what the world is like ---------------------------------------------------------------

    @property
    def held(self) -> str | None:
        """The object in the gripper, if any."""
        ...

    def type_of(self, name: str) -> str:
        """The object type of ``name``."""
        ...

    def is_fixture(self, name: str) -> bool:
        """True when ``name`` stays where it is (its type is a fixture type)."""
        ...

    def pose(self, name: str) -> tuple[np.ndarray, np.ndarray]:
        """``name``'s box centre (3,) and orientation quaternion (x, y, z, w) (4,)."""
        ...

    def size(self, name: str) -> tuple[float, float, float]:
        """``name``'s full box extents."""
        ...

    def top(self, name: str) -> float:
        """The height of ``name``'s top."""
        ...

    def bottom(self, name: str) -> float:
        """The height of ``name``'s bottom."""
        ...

    def property(self, name: str, key: str) -> float | None:
        """``name``'s value of property ``key``, None when it has none."""
        ...

    def supports(self, name: str) -> list[str]:
        """The objects ``name`` rests on or in."""
        ...

    def resting_on(self, name: str) -> list[str]:
        """The objects resting on ``name``."""
        ...

    def the(self, type_name: str) -> str:
        """The object of type ``type_name`` (the first, when there are several); a violated
        precondition when there is none."""
        ...

    # --- checks --------------------------------------------------------------------------------

    def fail(self, failure: SkillFailure, message: str) -> NoReturn:
        """Stop the skill: it did not run, for ``failure``."""
        ...

    def require(self, ok: bool, message: str) -> None:
        """A violated precondition unless ``ok``."""
        ...

    def hand_empty(self) -> None:
        """A violated precondition unless the gripper is empty."""
        ...

    def holds(self, name: str) -> None:
        """A violated precondition unless the gripper holds ``name``."""
        ...

    def movable(self, name: str) -> None:
        """A violated precondition if ``name`` is a fixture."""
        ...

    def clear(self, name: str) -> None:
        """A violated precondition if something rests on ``name``."""
        ...

    # --- composite primitives ------------------------------------------------------------------

    def pick(self, name: str, *, from_: str | None = None) -> None:
        """Grasp movable ``name`` from above (it must be clear, the hand empty) and lift it;
        ``from_``: it must rest on that object."""
        ...

    def place_on_table(self, name: str) -> None:
        """Put held ``name`` down on a free spot of the table."""
        ...

    def place_in(self, name: str, area: str) -> None:
        """Put held ``name`` down on a free spot in or on fixture ``area`` (a tray, a region, a
        stove)."""
        ...

    def place_on(self, name: str, support: str) -> None:
        """Put held ``name`` down centred on top of ``support``."""
        ...

    def process(self, name: str, key: str, start: float, end: float, *, hover: float) -> None:
        """Hover ``hover`` above ``name`` and work on it in small circles while its property
        ``key`` changes from ``start`` to ``end``."""
        ...

    def use_tool(self, tool: str, target: str, key: str) -> None:
        """Move held ``tool``'s lower side onto ``target`` and work it while ``target``'s
        property ``key`` rises to 1."""
        ...

    # --- elementary primitives -----------------------------------------------------------------

    def down(self, yaw: float) -> np.ndarray:
        """The tool-centre-point orientation of a top-down grasp turned ``yaw`` about z."""
        ...

    def move_to(
        self, position: ArrayLike, quaternion: np.ndarray, ignore: Sequence[str] = ()
    ) -> np.ndarray:
        """Plan the arm to a tool-centre-point pose, ignoring collisions with ``ignore``; the
        arm's joint configuration there."""
        ...

    def grasp(self, name: str, width: float) -> None:
        """Close the fingers to ``width`` on ``name``, which moves with the hand from now on."""
        ...

    def release(self) -> None:
        """Let go of the held object."""
        ...

    def open_to(self, width: float) -> None:
        """Open the fingers to ``width``."""
        ...

    def ramp(self, name: str, key: str, start: float, end: float, path: np.ndarray) -> None:
        """Change ``name``'s property ``key`` from ``start`` to ``end`` while the arm follows
        ``path`` (joint configurations)."""
        ...

    def teleport(self, name: str, position: ArrayLike, yaw: float) -> None:
        """Set ``name``'s pose (upright, turned ``yaw`` about z)."""
        ...
