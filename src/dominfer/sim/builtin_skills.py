"""dominfer's own skills, registered as the built-in plugin's: one per action of its vocabulary.

Each is composed from the motion primitives of :class:`~dominfer.sim.primitives.Motion`, the same
ones a plugin's skills use: it checks that the action is physically possible (a violated check is a
``PRECONDITION`` failure), then grasps, places or works on objects.
"""

from __future__ import annotations

import math

import numpy as np

from dominfer.logic.registry import DOMINFER
from dominfer.sim.primitives import APPROACH, MAX_GRASP_WIDTH, Motion

OVERHANG = 0.001  # m an object stacked on another may be wider than it before it is unstable
COOKED_C = 100.0
ROOM_C = 20.0


@DOMINFER.skill("pick")
def pick(m: Motion, o: str) -> None:
    """Grasp o and lift it."""
    m.pick(o)


@DOMINFER.skill("put_down")
def put_down(m: Motion, o: str) -> None:
    """Put held o down on the table."""
    m.place_on_table(o)


@DOMINFER.skill("place")
def place(m: Motion, o: str, r: str) -> None:
    """Put held o down in region r."""
    m.place_in(o, r, kind="region")


@DOMINFER.skill("put_in_sink")
def put_in_sink(m: Motion, o: str) -> None:
    """Put held o down in the sink."""
    m.place_in(o, m.the("sink"), kind="sink")


@DOMINFER.skill("put_on_stove")
def put_on_stove(m: Motion, o: str) -> None:
    """Put held o down on the stove."""
    m.place_in(o, m.the("stove"), kind="stove")


@DOMINFER.skill("put_in_bin")
def put_in_bin(m: Motion, o: str) -> None:
    """Put held o down in the bin."""
    m.place_in(o, m.the("bin"), kind="bin")


@DOMINFER.skill("stack")
def stack(m: Motion, o: str, u: str) -> None:
    """Put held o down on top of u."""
    m.holds(o)
    m.require(u != o, f"{o} cannot be stacked on itself")
    m.require(not m.is_fixture(u) or m.type_of(u) == "peg",
              f"{u} is a fixture to put things in, not on")  # fmt: skip
    m.clear(u)
    top, bottom = _footprint_extent(m, o), _footprint_extent(m, u)
    m.require(
        top <= bottom + OVERHANG,
        f"{o} ({top:.3f} m) would overhang {u} ({bottom:.3f} m): it rests only on one as wide",
    )
    m.place_on(o, u)


def _footprint_extent(m: Motion, name: str) -> float:
    """The larger horizontal side of an object's box."""
    size = m.size(name)
    return max(size[0], size[1])


@DOMINFER.skill("place_on_peg")
def place_on_peg(m: Motion, o: str, peg: str) -> None:
    """Thread held o onto peg, on top of what is threaded on it already."""
    m.holds(o)
    m.require(m.type_of(peg) == "peg", f"{peg} is not a peg")
    top = peg
    while True:  # climb the stack threaded on the peg
        above = m.resting_on(top)
        if not above:
            break
        top = above[0]
    m.place_on(o, top)


@DOMINFER.skill("unstack")
def unstack(m: Motion, o: str, u: str) -> None:
    """Grasp o off u and lift it."""
    m.pick(o, from_=u)


@DOMINFER.skill("wash")
def wash(m: Motion, o: str) -> None:
    """Wash o in the sink until it has no dirt left."""
    m.hand_empty()
    sink = m.the("sink")
    m.require(sink in m.supports(o), f"{o} is not in the sink")
    dirt = m.property(o, "dirt")
    m.require(dirt is not None, f"{o} cannot be washed: it has no dirt to wash off")
    m.process(o, "dirt", float(dirt or 0.0), 0.0, hover=0.06)


@DOMINFER.skill("cook")
def cook(m: Motion, o: str) -> None:
    """Cook o on the stove until it is hot."""
    m.hand_empty()
    stove = m.the("stove")
    m.require(stove in m.supports(o), f"{o} is not on the stove")
    temperature = m.property(o, "temperature")
    m.require(temperature is not None, f"{o} cannot be cooked: it has no temperature")
    m.process(o, "temperature", float(temperature or ROOM_C), COOKED_C, hover=0.1)


@DOMINFER.skill("draw")
def draw(m: Motion, pen: str, paper: str) -> None:
    """Draw on paper with the held pen."""
    m.require(m.type_of(paper) == "paper", f"{paper} is not paper")
    m.use_tool(pen, paper, "ink", tool_type="pen")


@DOMINFER.skill("label")
def label(m: Motion, pen: str, o: str) -> None:
    """Label o with the held pen."""
    m.movable(o)
    m.use_tool(pen, o, "label", tool_type="pen")


@DOMINFER.skill("push")
def push(m: Motion, o: str) -> None:
    """Push o 5 cm along +x."""
    m.hand_empty()
    m.movable(o)
    m.clear(o)
    pos, quat = m.pose(o)
    behind = pos[0] - m.size(o)[0] / 2 - 0.03
    grip = m.down(math.pi / 2)
    z = max(m.bottom(o) + 0.015, 0.015)
    m.move_to((behind, pos[1], z + APPROACH), grip)
    m.move_to((behind, pos[1], z), grip, ignore=[o])
    m.move_to((behind + 0.05, pos[1], z), grip, ignore=[o, *m.supports(o)])
    yaw = 2.0 * math.atan2(quat[2], quat[3])
    m.teleport(o, (pos[0] + 0.05, pos[1], pos[2]), yaw)
    m.move_to((behind + 0.05, pos[1], z + APPROACH), grip, ignore=[o])


@DOMINFER.skill("rotate")
def rotate(m: Motion, o: str) -> None:
    """Turn o a quarter turn where it stands."""
    m.hand_empty()
    m.movable(o)
    m.clear(o)
    pos, quat = m.pose(o)
    yaw, width = m.grasp_candidates(o)[0]
    m.require(width <= MAX_GRASP_WIDTH, f"{o} is too wide to grasp")
    z = m.grasp_height(o)
    m.move_to((pos[0], pos[1], z + APPROACH), m.down(yaw))
    m.move_to((pos[0], pos[1], z), m.down(yaw), ignore=[o])
    m.move_to((pos[0], pos[1], z), m.down(yaw + math.pi / 2), ignore=[o])
    m.teleport(o, pos, 2.0 * math.atan2(quat[2], quat[3]) + math.pi / 2)
    m.move_to((pos[0], pos[1], z + APPROACH), m.down(yaw + math.pi / 2), ignore=[o])


@DOMINFER.skill("inspect")
def inspect(m: Motion, o: str) -> None:
    """Look at o from above."""
    m.hand_empty()
    quat = m.down(0.0)
    m.move_to(_above(m, o, 0.15), quat)
    m.move_to(_above(m, o, 0.25), quat)


def _above(m: Motion, name: str, height: float) -> np.ndarray:
    pos, _ = m.pose(name)
    return np.array([pos[0], pos[1], m.top(name) + height])
