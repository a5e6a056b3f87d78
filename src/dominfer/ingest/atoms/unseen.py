"""What the tracker did not see: when each frame was lost, and which atoms depend on it.

Real pose trackers lose objects: a hand covers the cube it carries, one object hides another, an
object leaves the camera's view. A frame (an object, or the gripper) is **lost** where it went
without a pose for longer than ``max_unseen_frames`` of its own sample periods (the median time
between two of its poses, so that a tracker at 10 Hz and a gripper at 100 Hz are each measured
by their own rate): over the open gap between two of its poses, before its first pose and after
its last one (:func:`lost_ticks`). Shorter dropouts are bridged: the last pose holds. Fixtures
and frames with a single pose never move and are never lost.

An atom **depends** on a frame when the frame's pose can change its value. Which atoms do is
found by probing the classifiers themselves, so that a plugin's predicates are covered as the
built-in ones are (:func:`frame_probes`): in a probe scene where every object floats far from
the others, each frame in turn is put on, under and into every other object, beyond all of them
along each axis, turned over, and taken out of the closed gripper; an atom that one of these
moves changes depends on that frame. So ``on(a,b)`` depends on a and b, ``clear(b)`` on b and
on every movable object (any could have been put on b), ``hand_empty()`` on the gripper and
every movable object; ``smaller(a,b)`` (sizes) and ``cleaned(a)`` (a property, sampled on its
own) on no pose.

A carried object that is not seen is somewhere in the air in the hand (:func:`carried_probes`):
the atoms that stay the same wherever it is held (above each object, low or high, beyond the
others, tilted) follow from its being carried and are known; the others are unknown.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import polars as pl
from numpy.typing import NDArray

from dominfer.ingest.tables import IngestedLog
from dominfer.logic.classifiers import BoolArray
from dominfer.logic.geometry import FloatArray
from dominfer.logic.scene import SceneArrays

IntArray = NDArray[np.int64]

FAR = 100.0
"""Metres between the objects of a probe scene: far enough that no relation joins two of them."""
CARRY_HEIGHTS = (0.05, 0.3)
"""Heights (m) above an object's top at which a carried object is probed over it."""
TILT = np.radians(30.0)
"""How far a carried object is probed tilted in the hand."""


# --- lost frames -------------------------------------------------------------------------------


def lost_ticks(
    log: IngestedLog,
    ticks: IntArray,
    frames: Sequence[str],
    max_unseen_frames: float | None,
) -> BoolArray:
    """(T, F): where each of ``frames`` is lost on the clock ``ticks`` (see the module docstring);
    all False when ``max_unseen_frames`` is None."""
    lost = np.zeros((len(ticks), len(frames)), dtype=np.bool_)
    if max_unseen_frames is None or len(ticks) == 0:
        return lost
    fixtures = {o.name for o in log.scene.objects if o.fixture}
    wanted = [f for f in frames if f not in fixtures]
    samples = log.poses.filter(pl.col("frame").is_in(wanted)).select("frame", "t_ns")
    for j, frame in enumerate(frames):
        if frame not in wanted:
            continue
        times = np.unique(samples.filter(pl.col("frame") == frame).get_column("t_ns").to_numpy())
        if len(times) < 2:
            continue
        limit = max_unseen_frames * float(np.median(np.diff(times)))
        lost[:, j] = _lost_on(ticks, times, limit)
    return lost


def _lost_on(ticks: IntArray, times: IntArray, limit: float) -> BoolArray:
    """(T,): the ticks inside a gap of ``times`` (sorted, unique) longer than ``limit`` ns,
    the stretches before the first and after the last sample included."""
    bounds = [times[:-1][np.diff(times) > limit], times[1:][np.diff(times) > limit]]
    lo = np.searchsorted(ticks, bounds[0], side="right")  # the first tick after the gap opens
    hi = np.searchsorted(ticks, bounds[1], side="left")  # the first tick at or after it closes
    if times[0] - ticks[0] > limit:
        lo = np.append(lo, 0)
        hi = np.append(hi, np.searchsorted(ticks, times[0], side="left"))
    if ticks[-1] - times[-1] > limit:
        lo = np.append(lo, np.searchsorted(ticks, times[-1], side="right"))
        hi = np.append(hi, len(ticks))
    marks = np.zeros(len(ticks) + 1, dtype=np.int64)
    np.add.at(marks, lo, 1)
    np.add.at(marks, hi, -1)
    lost: BoolArray = np.cumsum(marks[:-1]) > 0
    return lost


# --- probes ------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class Probes:
    """A probe scene and the comparisons it was built for: tick ``probe[k]`` is tick ``base[k]``
    with row ``row[k]`` moved (a row is an object index, or the gripper after the objects)."""

    scene: SceneArrays
    base: IntArray
    probe: IntArray
    row: IntArray
    rows: int

    def dependence(self, values: BoolArray) -> BoolArray:
        """(rows, A): the atoms each row's moves change, from ``values`` (P, A), the probe
        scene classified."""
        out = np.zeros((self.rows, values.shape[1]), dtype=np.bool_)
        changed = values[self.base] != values[self.probe]
        np.logical_or.at(out, self.row, changed)
        return out


class _Builder:
    """Probe ticks over a neutral layout of ``scene``'s objects: each floating far from the
    others (spread along x and y, so that every ``left_of``-like order is strict), upright; the
    gripper far from all of them, open."""

    def __init__(self, scene: SceneArrays) -> None:
        self.scene = scene
        count = scene.num_objects
        spread = FAR * np.arange(1, count + 1, dtype=np.float64)
        self.home = np.stack([spread, spread, np.full(count, FAR)], axis=1)  # (N, 3)
        self.half = scene.sizes / 2.0
        self.away = np.full(3, -FAR)
        self.ticks: list[tuple[FloatArray, FloatArray, FloatArray, float]] = []

    def add(
        self,
        moved: dict[int, tuple[FloatArray, FloatArray]] | None = None,
        gripper: FloatArray | None = None,
        closed: bool = False,
    ) -> int:
        """A tick with the objects of ``moved`` at their (position, quaternion), the rest at
        home; the gripper at ``gripper`` (far away when None), closed or open. Its index."""
        positions = self.home.copy()
        quaternions = np.tile([0.0, 0.0, 0.0, 1.0], (len(self.home), 1))
        for index, (position, quaternion) in (moved or {}).items():
            positions[index], quaternions[index] = position, quaternion
        where = self.away if gripper is None else gripper
        self.ticks.append((positions, quaternions, where, 0.0 if closed else 0.08))
        return len(self.ticks) - 1

    def on(self, moving: int, below: int, above_top: float = 0.0) -> FloatArray:
        """Where ``moving`` rests on ``below`` (its bottom ``above_top`` over ``below``'s top)."""
        top = self.home[below, 2] + self.half[below, 2]
        return np.array([*self.home[below, :2], top + above_top + self.half[moving, 2]])

    def under(self, moving: int, above: int) -> FloatArray:
        """Where ``moving`` carries ``above`` on its top."""
        bottom = self.home[above, 2] - self.half[above, 2]
        return np.array([*self.home[above, :2], bottom - self.half[moving, 2]])

    def extremes(self, index: int) -> list[FloatArray]:
        """``index`` moved before and beyond every other object along each axis."""
        out = []
        for axis in range(3):
            for value in (0.0, FAR * (len(self.home) + 2)):
                position = self.home[index].copy()
                position[axis] = value
                out.append(position)
        return out

    def build(self) -> SceneArrays:
        positions, quaternions, grippers, widths = zip(*self.ticks, strict=True)
        steps = len(self.ticks)
        first = {
            key: np.broadcast_to(values[:1], (steps, values.shape[1]))
            for key, values in self.scene.properties.items()
        }
        return SceneArrays(
            names=self.scene.names,
            types=self.scene.types,
            sizes=self.scene.sizes,
            positions=np.stack(positions),
            quaternions=np.stack(quaternions),
            gripper_position=np.stack(grippers),
            gripper_quaternion=np.broadcast_to((1.0, 0.0, 0.0, 0.0), (steps, 4)),
            gripper_width=np.asarray(widths, dtype=np.float64),
            properties=first,
        )


def _turn(axis: int, angle: float) -> FloatArray:
    q = np.zeros(4)
    q[axis] = np.sin(angle / 2)
    q[3] = np.cos(angle / 2)
    return q


_UPRIGHT = np.array([0.0, 0.0, 0.0, 1.0])


def frame_probes(scene: SceneArrays, rows: Sequence[int], movable: Sequence[int]) -> Probes:
    """The probes of the frames ``rows`` (object indices of ``scene``; ``scene.num_objects`` is
    the gripper) that tell which atoms depend on each (see the module docstring); ``movable``
    are the objects the gripper can hold."""
    build = _Builder(scene)
    count = scene.num_objects
    base, probe, row = [], [], []

    def compare(first: int, second: int, frame: int) -> None:
        base.append(first)
        probe.append(second)
        row.append(frame)

    home = build.add()
    for frame in rows:
        if frame == count:  # the gripper, closed: far away, then at each object it can hold
            closed = build.add(closed=True)
            for other in movable:
                compare(closed, build.add(gripper=build.home[other], closed=True), frame)
            continue
        others = [o for o in range(count) if o != frame]
        places = [build.on(frame, o) for o in others] + [build.under(frame, o) for o in others]
        places += [build.home[o] for o in others]
        places += build.extremes(frame)
        for place in places:
            compare(home, build.add({frame: (place, _UPRIGHT)}), frame)
        for axis in (0, 1):
            turned = (build.home[frame], _turn(axis, np.pi / 2))
            compare(home, build.add({frame: turned}), frame)
        if frame in movable:  # held, then taken out of the closed gripper
            held = build.add(gripper=build.home[frame], closed=True)
            away = (build.extremes(frame)[-1], _UPRIGHT)
            compare(held, build.add({frame: away}, gripper=build.home[frame], closed=True), frame)
    return Probes(
        build.build(),
        np.asarray(base, dtype=np.int64),
        np.asarray(probe, dtype=np.int64),
        np.asarray(row, dtype=np.int64),
        count + 1,
    )


def carried_probes(scene: SceneArrays, carried: int) -> SceneArrays:
    """Ticks of object ``carried`` held in the closed gripper at the poses it may have in the
    air (see the module docstring): an atom whose value differs between two of them is unknown
    while it is carried unseen."""
    build = _Builder(scene)
    poses = [(build.home[carried], _UPRIGHT)]
    for other in range(scene.num_objects):
        if other != carried:
            poses += [(build.on(carried, other, h), _UPRIGHT) for h in CARRY_HEIGHTS]
    poses += [(p, _UPRIGHT) for p in build.extremes(carried)]
    poses += [(build.home[carried], _turn(axis, TILT)) for axis in (0, 1)]
    for position, quaternion in poses:
        build.add({carried: (position, quaternion)}, gripper=position, closed=True)
    return build.build()
