"""How skills execute in the simulated world, and the one parser of its name.

Apart from :mod:`dominfer.sim.world` so that configs and the command line can name a fidelity
without loading PyBullet.
"""

from __future__ import annotations

from enum import Enum

from dominfer.errors import UnknownNameError


class Fidelity(Enum):
    """How skills execute."""

    FULL = "full"  # collision-free joint paths planned with RRT-Connect and executed
    KINEMATIC = "kinematic"  # IK and collision checks at the key poses; objects moved directly

    @classmethod
    def parse(cls, text: str) -> Fidelity:
        """The fidelity named ``text`` (``full`` or ``kinematic``), else UnknownNameError
        listing the choices."""
        for member in cls:
            if member.value == text:
                return member
        raise UnknownNameError("fidelity mode", text, (m.value for m in cls))
