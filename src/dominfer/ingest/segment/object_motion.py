"""Where hand-moved objects rest and when they are carried, from their own tracked poses.

Without a tracked gripper (a person's demonstration, seen by a pose tracker) nothing says when
an object is grasped or released. It is read from the object's motion, robustly to tracker
noise, lost frames and the object tilting in the hand:

1. **Noise.** The tracker's position noise is estimated per object from the second differences
   of consecutive samples (a smooth motion hardly changes them, white noise does: their robust
   spread is √6 σ), so every threshold below scales with the noise actually in the log.
2. **Smoothing.** Positions are the running median of the observed samples within
   ``smooth_s`` of each tick (an outlier frame is ignored), lost frames bridged linearly.
3. **Rest.** A tick is still when the smoothed position moves less than
   ``max(min_motion_m, motion_noise_factor · σ)`` across ``±motion_window_s``; still runs of at
   least ``min_rest_s`` are rests, each with one pose: the median of its observed positions and
   the mean of its orientations.
4. **Moves.** Between two rests the object was moved only if the rests lie more than
   ``min_move_m`` apart or it went farther than ``min_lift_m`` from both in between (lifted and
   put back); otherwise the gap was jitter, an outlier or an occlusion and the rests are one. A
   move's ends are refined to the first tick the object is off its rest pose and the first it
   is on its new one; ``apex`` is the tick it is farthest from both, where it is surely carried.
5. **Lost frames.** Where the tracker lost the object (:func:`~dominfer.ingest.atoms.unseen.
   lost_ticks`: longer than a few frames) nothing is still: a rest is made of seen ticks only
   (shorter than ``min_rest_s`` where the object was lost right after it, or found right
   before), and an object that reappears where it was lost made no move (its two rests are
   one). One that reappears elsewhere was moved while unseen. That move is the carry when it
   fits one — the hand was not seen moving anything else meanwhile, no other move lies wholly
   within it, and the object was gone no longer than ``max_hidden_carry_s`` — carried high
   above everything (the tracker's straight line between the rests would pass through the
   others), its apex in the middle of what was not seen, and ``hidden`` says how much of it
   that was. Where two moves overlap at ends the tracker did not see, the one hand set one
   object down before it took the other: they are split ``hand_free_s`` apart. A move that is
   not the carry is ``inferred``: it happened somewhere in the gap, placed where the hand was
   free (the longest stretch of the gap in which no other object moved, ``hand_free_s`` from
   either end).

:func:`track_objects` returns the denoised poses (each rest one pose, each move smoothed), the
moves and the carried ticks; :mod:`dominfer.ingest.segment.segmentation` evaluates the
classifiers on them with the hand put at the carried object, so ``holding`` and ``hand_empty``
are observed.
"""

from __future__ import annotations

import itertools
import math
import warnings
from dataclasses import dataclass, replace

import numpy as np
import polars as pl
from numpy.typing import NDArray

from dominfer.ingest.tables import IngestedLog
from dominfer.logic.geometry import FloatArray

BoolArray = NDArray[np.bool_]


@dataclass(frozen=True)
class MotionThresholds:
    """The settings of :func:`track_objects` (see the module docstring)."""

    # s: positions are the median of the samples within this of each tick.
    smooth_s: float = 0.1
    # s: motion is the displacement of the smoothed position across ± this.
    motion_window_s: float = 0.1
    # m: the least displacement (across the motion window) that counts as motion.
    min_motion_m: float = 0.006
    # The motion threshold in units of the estimated position noise, when that is larger.
    motion_noise_factor: float = 4.0
    # s: a still run at least this long is a rest.
    min_rest_s: float = 0.2
    # m: rests farther apart than this are different places: the object was moved.
    min_move_m: float = 0.02
    # m: an object this far from its rests in between was lifted (and maybe put back).
    min_lift_m: float = 0.03
    # s: a grasp that starts less than this before another object's release is taken to start
    # at that release (one hand: the person set one object down before taking the next).
    overlap_s: float = 0.3
    # s: an object lost for longer than this before it reappears elsewhere was not carried all
    # that while: its move is inferred, placed where the hand was free.
    max_hidden_carry_s: float = 6.0
    # m: an unseen carry is drawn this far above the highest thing in the scene.
    hidden_carry_clearance_m: float = 0.05
    # s: a move the tracker did not see starts at least this long after the hand set another
    # object down, and ends as long before it takes the next, so that the free hand between
    # them outlasts the series' flicker filter (SeriesConfig.min_duration_s).
    hand_free_s: float = 0.15


@dataclass(frozen=True)
class ObjectMove:
    """One move of object ``index`` (scene order of the movables): carried over the ticks
    ``[grasp, release)``, surely in the air at ``apex``; ``excursion`` is how far (m) it went
    from its rests; ``grasp_seen`` and ``release_seen`` the shares of the ticks near its grasp
    and its release that the tracker saw; ``hidden`` the share of its ticks where the tracker
    had lost it; ``inferred`` whether it was never seen at all, only implied by the object
    resting elsewhere after it was lost (see the module docstring)."""

    index: int
    grasp: int
    release: int
    apex: int
    excursion: float
    grasp_seen: float
    release_seen: float
    hidden: float = 0.0
    inferred: bool = False


@dataclass(frozen=True)
class ObjectTracks:
    """The denoised motion of the movable objects of a log (``names``, in scene order):
    ``positions`` (T, M, 3) and ``quaternions`` (T, M, 4) on the clock, the ``moves`` sorted by
    grasp, the estimated position noise ``noise_m`` (M,) and the ``rests`` (start, end) of each
    object."""

    names: tuple[str, ...]
    positions: FloatArray
    quaternions: FloatArray
    moves: tuple[ObjectMove, ...]
    noise_m: FloatArray
    rests: tuple[tuple[tuple[int, int], ...], ...]

    def carried(self) -> BoolArray:
        """(T, M): the ticks each object is carried."""
        out = np.zeros(self.positions.shape[:2], dtype=np.bool_)
        for m in self.moves:
            out[m.grasp : m.release, m.index] = True
        return out


def track_objects(
    log: IngestedLog,
    ticks: NDArray[np.int64],
    names: tuple[str, ...],
    config: MotionThresholds | None = None,
    *,
    merge: frozenset[tuple[int, int]] = frozenset(),
    lost: BoolArray | None = None,
) -> ObjectTracks:
    """The denoised motion of the objects ``names`` of ``log`` on the clock ``ticks``.

    ``merge`` names rests, as (object index, rest start tick), that are not rests: the object
    was held still in the air there, so the moves on either side are one move. ``lost`` (T, M)
    says where the tracker lost each object (None: nowhere).
    """
    cfg = config or MotionThresholds()
    period = float(ticks[1] - ticks[0]) if len(ticks) > 1 else 1e9 / 30
    rate = 1e9 / period
    steps = len(ticks)
    positions = np.zeros((steps, len(names), 3))
    quaternions = np.zeros((steps, len(names), 4))
    noise = np.zeros(len(names))
    moves: list[ObjectMove] = []
    rests: list[tuple[tuple[int, int], ...]] = []
    for k, name in enumerate(names):
        rows = log.poses.filter(pl.col("frame") == name).sort("t_ns")
        index = np.clip(
            np.round((rows["t_ns"].to_numpy() - ticks[0]) / period).astype(np.int64), 0, steps - 1
        )
        raw_p = np.full((steps, 3), np.nan)
        raw_q = np.full((steps, 4), np.nan)
        raw_p[index] = rows.select("x", "y", "z").to_numpy()
        raw_q[index] = rows.select("qx", "qy", "qz", "qw").to_numpy()
        unseen = np.zeros(steps, dtype=np.bool_) if lost is None else lost[:, k]
        track = _Track(raw_p, raw_q, cfg, rate, unseen)
        skip = {start for obj, start in merge if obj == k}
        p, q, found, runs = track.solve(skip)
        positions[:, k], quaternions[:, k], noise[k] = p, q, track.sigma
        moves.extend(ObjectMove(k, *move) for move in found)
        rests.append(tuple(runs))
    moves = _one_hand(moves, positions, round(cfg.overlap_s * rate))
    if lost is not None and lost.any():
        height = _scene_top(log) + cfg.hidden_carry_clearance_m
        moves = _hidden_moves(moves, lost, positions, height, cfg, rate)
    moves.sort(key=lambda m: (m.grasp, m.index))
    return ObjectTracks(names, positions, quaternions, tuple(moves), noise, tuple(rests))


def _scene_top(log: IngestedLog) -> float:
    """The highest point an object of the scene reaches (m): its highest centre plus half its
    height."""
    half = {o.name: o.size[2] / 2 for o in log.scene.objects}
    scene = log.poses.filter(pl.col("frame").is_in(list(half)))
    tops = scene.group_by("frame").agg(pl.col("z").max())
    return max((z + half[f] for f, z in tops.iter_rows()), default=0.0)


def _hidden_moves(
    moves: list[ObjectMove],
    lost: BoolArray,
    positions: FloatArray,
    height: float,
    cfg: MotionThresholds,
    rate: float,
) -> list[ObjectMove]:
    """The moves, each with the share of it the tracker lost; those it lost for the most part
    and that cannot be the carry inferred; the lost ticks of every move carried at ``height``
    in ``positions`` (see the module docstring)."""
    carried = np.zeros(lost.shape, dtype=np.bool_)
    for m in moves:
        carried[m.grasp : m.release, m.index] = True
    out = []
    for move in moves:
        unseen = lost[move.grasp : move.release, move.index]
        if unseen.any():
            others = np.delete(carried, move.index, axis=1)
            seen = ~np.delete(lost, move.index, axis=1)
            busy = np.asarray((others & seen).any(axis=1), dtype=np.bool_)  # seen carrying
            taken = np.asarray(others.any(axis=1), dtype=np.bool_)  # perhaps carrying
            within = any(
                o.index != move.index and move.grasp <= o.grasp and o.release <= move.release
                for o in moves
            )
            move = _hidden_move(move, unseen, busy | (taken & within), taken, positions, cfg, rate)
        out.append(move)
    out = _one_hand_unseen(out, lost, positions, max(1, round(cfg.hand_free_s * rate)))
    for move in out:
        if move.hidden:
            span = slice(move.grasp, move.release)
            lifted = positions[span, move.index, 2]
            positions[span, move.index, 2] = np.where(
                lost[span, move.index], np.maximum(lifted, height), lifted
            )
    return out


def _one_hand_unseen(
    moves: list[ObjectMove], lost: BoolArray, positions: FloatArray, free: int
) -> list[ObjectMove]:
    """The moves, where a grasp starts before (or less than ``free`` ticks after) another
    object's release and the tracker lost either move, with the two ``free`` ticks apart: one
    hand set the one object down before it took the other, so the release holds where the
    first object was seen landing, the grasp where the second was seen leaving, and else they
    meet halfway through what was not seen. Each object rests where it was seen to rest until
    its grasp and from its release."""
    out = sorted(moves, key=lambda m: (m.grasp, m.index))
    for i in range(len(out) - 1):
        first, second = out[i], out[i + 1]
        if first.index == second.index or not (first.hidden or second.hidden):
            continue
        if second.grasp >= first.release + free:
            continue
        overlap = slice(min(second.grasp, first.release), max(second.grasp, first.release))
        if not lost[overlap, first.index].any():  # its landing was seen
            release, grasp = first.release, first.release + free
        elif not lost[overlap, second.index].any():  # its lift was seen
            release, grasp = second.grasp - free, second.grasp
        else:
            release = (second.grasp + first.release) // 2
            grasp = release + free
        if release <= first.grasp + 1 or grasp >= second.release - 1:
            continue
        a, b = first.index, second.index
        if release < first.release:
            positions[release : first.release, a] = positions[first.release, a]
        if grasp > second.grasp:
            positions[second.grasp : grasp, b] = positions[second.grasp - 1, b]
        out[i] = replace(first, release=release, apex=min(first.apex, release - 1))
        out[i + 1] = replace(second, grasp=grasp, apex=max(second.apex, grasp))
    return out


def _hidden_move(
    move: ObjectMove,
    unseen: BoolArray,
    busy: BoolArray,
    taken: BoolArray,
    positions: FloatArray,
    cfg: MotionThresholds,
    rate: float,
) -> ObjectMove:
    """``move``, of whose ticks the tracker lost ``unseen``, while the hand moved another object
    at the ticks ``busy`` (T,: seen carrying it, or carrying one whose whole move lies within
    this one), and perhaps at ``taken``: the carry, its apex where it was not seen; or, when
    the hand was busy meanwhile or the object gone too long,
    inferred and placed in the longest stretch where the hand was free of every other move, at
    its rests before and after that in ``positions``."""
    a, b, k = move.grasp, move.release, move.index
    hidden = float(unseen.mean())
    if hidden < 0.5:  # seen in the air: its apex is an observed one
        return replace(move, hidden=hidden)
    if busy[a:b].sum() <= round(cfg.overlap_s * rate) and b - a <= cfg.max_hidden_carry_s * rate:
        where = np.flatnonzero(unseen)
        return replace(move, hidden=hidden, apex=a + int(where[len(where) // 2]))
    free = _runs(~taken[a:b])
    if free:
        first, last = max(free, key=lambda run: (run[1] - run[0], -run[0]))
        margin = max(1, round(cfg.hand_free_s * rate))
        if last - first > 4 * margin:  # the hand is seen free before and after it
            first += margin if first > 0 else 0
            last -= margin if last < b - a else 0
        positions[a : a + first, k] = positions[max(a - 1, 0), k]
        positions[a + last : b, k] = positions[min(b, len(positions) - 1), k]
        a, b = a + first, a + last
    return replace(move, grasp=a, release=b, apex=(a + b) // 2, hidden=1.0, inferred=True)


class _Track:
    """The motion analysis of one object (see the module docstring)."""

    def __init__(
        self,
        raw_p: FloatArray,
        raw_q: FloatArray,
        cfg: MotionThresholds,
        rate: float,
        lost: BoolArray,
    ):
        self.raw_p, self.raw_q, self.cfg, self.lost = raw_p, raw_q, cfg, lost
        self.seen = np.isfinite(raw_p[:, 0])
        self.steps = len(raw_p)
        self.half = max(1, round(cfg.motion_window_s * rate))
        self.sigma = _noise(raw_p, self.seen)
        self.smooth = _running_median(raw_p, max(1, round(cfg.smooth_s * rate)))
        self.threshold = max(cfg.min_motion_m, cfg.motion_noise_factor * self.sigma)
        self.min_rest = max(2, round(cfg.min_rest_s * rate))

    def solve(
        self, skip: set[int]
    ) -> tuple[
        FloatArray,
        FloatArray,
        list[tuple[int, int, int, float, float, float]],
        list[tuple[int, int]],
    ]:
        """Denoised positions (T, 3), quaternions (T, 4), the moves (grasp, release, apex,
        excursion, grasp seen, release seen) and the rests (start, end)."""
        s, h = self.smooth, self.half
        index = np.arange(self.steps)
        motion = np.linalg.norm(
            s[np.minimum(index + h, self.steps - 1)] - s[np.maximum(index - h, 0)], axis=1
        )
        still = (motion <= self.threshold) & ~self.lost  # nothing lost is seen to rest
        runs = [(a, b) for a, b in _runs(still) if b - a >= self.min_rest or self._cut(a, b)]
        if not runs:  # never at rest: no move can be told apart
            return s, self._smooth_quaternions(), [], []
        rests = [(a, b, *self._rest_pose(a, b)) for a, b in runs]
        merged = [rests[0]]
        for rest in rests[1:]:
            last = merged[-1]
            if self._moved(last, rest) is None:
                a, b = last[0], rest[1]
                merged[-1] = (a, b, *self._rest_pose(a, b))
            else:
                merged.append(rest)
        # rests named in ``skip`` were the object held still in the air: part of a move
        merged = [r for i, r in enumerate(merged) if r[0] not in skip or i in (0, len(merged) - 1)]
        positions = s.copy()
        quaternions = self._smooth_quaternions()
        for a, b, p, q in merged:
            positions[a:b], quaternions[a:b] = p, q
        moves = []
        tolerance = max(0.003, self.threshold / 2)
        for before, after in itertools.pairwise(merged):
            excursion = self._moved(before, after)
            if excursion is None:  # pragma: no cover - merged above
                continue
            # the grasp is the first tick off the old rest pose, the release the first on the new
            grasp = before[1]
            while grasp > before[0] + 1 and np.linalg.norm(s[grasp - 1] - before[2]) > tolerance:
                grasp -= 1
            while grasp < after[0] - 1 and np.linalg.norm(s[grasp] - before[2]) <= tolerance:
                grasp += 1
            release = after[0]
            while release > grasp + 1 and np.linalg.norm(s[release - 1] - after[2]) <= tolerance:
                release -= 1
            while release < after[1] - 1 and np.linalg.norm(s[release] - after[2]) > tolerance:
                release += 1
            release = max(release, grasp + 1)
            positions[before[0] : grasp], quaternions[before[0] : grasp] = before[2], before[3]
            positions[release : after[1]], quaternions[release : after[1]] = after[2], after[3]
            apex = self._apex(grasp, release, before[2], after[2])
            seen = (self._seen_near(grasp), self._seen_near(release))
            moves.append((grasp, release, apex, excursion, *seen))
        return positions, quaternions, moves, [(a, b) for a, b, _, _ in merged]

    def _cut(self, a: int, b: int) -> bool:
        """Whether the still run ``[a, b)`` was cut short by the tracker losing the object right
        after it (or finding it right before): the object was seen at rest until then."""
        return bool((b < self.steps and self.lost[b]) or (a > 0 and self.lost[a - 1]))

    def _rest_pose(self, a: int, b: int) -> tuple[FloatArray, FloatArray]:
        """The pose of a rest: the median position and the mean orientation of its observed
        samples, away from its ends where it may already be moving."""
        inner = slice(a + self.half, b - self.half) if b - a > 4 * self.half else slice(a, b)
        seen = self.seen[inner]
        if not seen.any():
            return self.smooth[(a + b) // 2], self._smooth_quaternions()[(a + b) // 2]
        p = np.median(self.raw_p[inner][seen], axis=0)
        return p, _mean_quaternion(self.raw_q[inner][seen])

    def _moved(
        self,
        before: tuple[int, int, FloatArray, FloatArray],
        after: tuple[int, int, FloatArray, FloatArray],
    ) -> float | None:
        """How far the object went between two rests, or None when it stayed put."""
        gap = self.smooth[before[1] : after[0]]
        if len(gap):
            far = np.minimum(
                np.linalg.norm(gap - before[2], axis=1), np.linalg.norm(gap - after[2], axis=1)
            )
            excursion = float(far.max())
        else:
            excursion = 0.0
        apart = float(np.linalg.norm(after[2] - before[2]))
        if apart <= self.cfg.min_move_m and excursion <= self.cfg.min_lift_m:
            return None
        return max(excursion, apart)

    def _apex(self, grasp: int, release: int, start: FloatArray, end: FloatArray) -> int:
        """The tick of a move farthest from both its rests (an observed one where there is)."""
        span = np.arange(grasp, release)
        far = np.minimum(
            np.linalg.norm(self.smooth[span] - start, axis=1),
            np.linalg.norm(self.smooth[span] - end, axis=1),
        )
        seen = self.seen[span]
        if seen.any():
            far = np.where(seen, far, -1.0)
        return int(span[int(np.argmax(far))])

    def _seen_near(self, tick: int) -> float:
        """The share of ticks within twice the motion window of ``tick`` the tracker saw."""
        return float(np.mean(self.seen[max(0, tick - 2 * self.half) : tick + 2 * self.half + 1]))

    def _smooth_quaternions(self) -> FloatArray:
        """Orientations: the sign-aligned mean of the observed ones near each tick, normalized,
        held across lost frames."""
        q = self.raw_q.copy()
        seen = self.seen
        if not seen.any():
            out = np.zeros((self.steps, 4))
            out[:, 3] = 1.0
            return out
        first = q[np.flatnonzero(seen)[0]]
        flip = np.where((q @ first)[:, None] < 0, -1.0, 1.0)
        q = np.where(seen[:, None], q * flip, 0.0)
        width = self.half
        kernel = np.ones(2 * width + 1)
        summed = np.stack([np.convolve(q[:, j], kernel, mode="same") for j in range(4)], axis=1)
        norm = np.linalg.norm(summed, axis=1)
        good = norm > 1e-9
        index = np.arange(self.steps)
        nearest = np.flatnonzero(good)
        pick = nearest[np.clip(np.searchsorted(nearest, index), 0, len(nearest) - 1)]
        result: FloatArray = summed[pick] / norm[pick][:, None]
        return result


def _one_hand(moves: list[ObjectMove], positions: FloatArray, tolerance: int) -> list[ObjectMove]:
    """Moves where a grasp starts up to ``tolerance`` ticks before another object's release,
    taken to start at that release (the other object rests until then)."""
    ordered = sorted(moves, key=lambda m: m.release)
    out = list(moves)
    for i, move in enumerate(out):
        for other in ordered:
            if other.index == move.index or not other.grasp < move.grasp < other.release:
                continue
            if other.release - move.grasp <= tolerance and other.release < move.release - 1:
                start = positions[move.grasp - 1, move.index] if move.grasp else None
                if start is not None:
                    positions[move.grasp : other.release, move.index] = start
                apex = max(move.apex, other.release)
                out[i] = replace(move, grasp=other.release, apex=apex)
                move = out[i]
    return out


def _runs(flags: BoolArray) -> list[tuple[int, int]]:
    """The maximal runs ``[start, end)`` of True in ``flags``."""
    padded = np.concatenate([[False], flags, [False]]).astype(np.int8)
    edges = np.diff(padded)
    return list(
        zip(np.flatnonzero(edges == 1).tolist(), np.flatnonzero(edges == -1).tolist(), strict=True)
    )


def _noise(raw: FloatArray, seen: BoolArray) -> float:
    """The tracker's position noise σ (m, per axis) from the second differences of samples
    at three consecutive ticks: their median absolute value is 0.6745 √6 σ for white noise."""
    both = seen[:-2] & seen[1:-1] & seen[2:]
    if both.sum() < 10:
        return 0.0
    second = raw[2:][both] - 2 * raw[1:-1][both] + raw[:-2][both]
    return float(np.median(np.abs(second)) / (0.6745 * math.sqrt(6)))


def _running_median(raw: FloatArray, half: int) -> FloatArray:
    """(T, 3) the median of the observed positions within ``half`` ticks of each tick, linear
    between observed ticks where a window saw nothing, held before the first and after the
    last."""
    steps = len(raw)
    padded = np.concatenate([np.full((half, 3), np.nan), raw, np.full((half, 3), np.nan)])
    windows = np.lib.stride_tricks.sliding_window_view(padded, 2 * half + 1, axis=0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # all-NaN windows: filled below
        median = np.nanmedian(windows, axis=-1)
    good = np.isfinite(median[:, 0])
    if not good.any():
        return np.zeros((steps, 3))
    index = np.arange(steps)
    known = np.flatnonzero(good)
    filled = np.stack([np.interp(index, known, median[known, j]) for j in range(3)], axis=1)
    result: FloatArray = filled
    return result


def _mean_quaternion(q: FloatArray) -> FloatArray:
    """The normalized mean of unit quaternions (rows), signs aligned with the first."""
    flip = np.where((q @ q[0])[:, None] < 0, -1.0, 1.0)
    mean = (q * flip).mean(axis=0)
    result: FloatArray = mean / np.linalg.norm(mean)
    return result
