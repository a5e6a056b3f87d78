"""Segmentation of an unlabelled demonstration into named actions.

Without action labels (a human demonstration, or a sim demo recorded with ``labels=False``) the
actions are found in the data:

1. **Events.** Each action of the effect registry names the predicate whose change marks the
   moment it happens (:attr:`~dominfer.ingest.segment.action_effects.ActionEffect.event`): an
   object is grasped or released (``holding`` switches), or a process finishes (``cleaned``,
   ``cooked``, ``drawn``, ``labeled`` switch). Events closer than ``merge_events_s`` are one action.

   - With a tracked gripper (its pose and finger width), ``holding`` is the gripper's.
   - Without one (a person's hands), grasps and releases are read from each object's own
     motion and support (:mod:`dominfer.ingest.segment.object_motion`): where it rests, robustly to
     tracker noise, lost frames and tilt, and when it is carried between two rests. A rest
     where the object rests on nothing (held still in the air) is part of the move; a jittering
     or briefly occluded object that stays where it was makes no move. The classifiers are then
     evaluated again on the denoised poses (each rest one pose) with the hand placed at the
     carried object, so ``holding`` and ``hand_empty`` are observed as with a gripper, and
     the pre- and post-images are read from that series. Each action's confidence is the
     naming confidence times the evidence of its move: how far the object went (full at
     1.5 × ``min_lift_m``) and how much of its grasp (or release) the tracker saw.

2. **Calm periods.** A tick is calm when the gripper (without one: every movable object, on its
   denoised track) is slower than ``speed_threshold`` and no property (the gripper's width
   included) changes faster than ``property_rate_threshold``. Two consecutive actions are
   separated at the longest calm period between their events or, with none, at the stillest tick
   between them; a grasp and the release of the same move, without a gripper, at a calm period
   in the air or else at the move's apex, where the object is surely carried. The first action
   starts after the last calm period before it, the last ends at the first calm period after it.
3. **Naming.** The change between a segment's pre-image and post-image is matched against
   :func:`~dominfer.ingest.segment.action_effects.effects` by
   :func:`~dominfer.ingest.segment.action_effects.name_change`.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import Literal

import numpy as np
import polars as pl

from dominfer.errors import IngestError, UnknownNameError
from dominfer.ingest.atoms.series import (
    ABSENT_GRIPPER_POSITION,
    OPEN_GRIPPER_WIDTH,
    AtomSeries,
    IntArray,
    align,
    evaluate,
)
from dominfer.ingest.atoms.trajectory import LogicalTrajectory, TrajectoryStep
from dominfer.ingest.segment.action_effects import (
    GRIPPER_PREDICATES,
    HOLDING,
    effects,
    name_change,
    support_predicates,
)
from dominfer.ingest.segment.object_motion import (
    MotionThresholds,
    ObjectMove,
    ObjectTracks,
    track_objects,
)
from dominfer.ingest.tables import IngestedLog
from dominfer.log_format import GRIPPER_FRAME, GRIPPER_WIDTH
from dominfer.logic.classifiers import BoolArray
from dominfer.logic.effects import ActionEffect
from dominfer.logic.geometry import FloatArray
from dominfer.logic.scene import SceneArrays
from dominfer.logic.vocabulary import Vocabulary

__all__ = [
    "GRIPPER_PREDICATES",
    "SegmentationConfig",
    "name_change",
    "segment",
]


# --- configuration -----------------------------------------------------------------------------


@dataclass(frozen=True)
class SegmentationConfig:
    """Thresholds of :func:`segment`."""

    # m/s: the gripper (or, without one, a movable object) faster than this is moving: the tick
    # is not calm.
    speed_threshold: float = 0.02
    # s: speeds are displacements over this window, which averages out tracker jitter.
    speed_window_s: float = 0.1
    # units/s: a property (temperature, dirt, ink, label, gripper width) changing faster than
    # this makes the tick not calm.
    property_rate_threshold: float = 0.05
    # s: a calm period shorter than this does not separate actions.
    min_calm_s: float = 0.05
    # s: events closer than this belong to the same action.
    merge_events_s: float = 0.1
    # A segment whose best action has a lower confidence is left out of the trajectory.
    min_confidence: float = 0.0
    # The registry entries that may name a segment; None: every one the vocabulary has.
    actions: tuple[str, ...] | None = field(default=None)
    # Without a tracked gripper: how rests and moves are told apart in each object's motion.
    motion: MotionThresholds = field(default_factory=MotionThresholds)

    def __post_init__(self) -> None:
        for name in (
            "speed_threshold",
            "speed_window_s",
            "property_rate_threshold",
            "min_calm_s",
            "merge_events_s",
        ):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and math.isfinite(value) and value >= 0):
                raise IngestError(f"{name} must be a number >= 0, got {value!r}")
        if not 0.0 <= self.min_confidence <= 1.0:
            raise IngestError(f"min_confidence must lie in [0, 1], got {self.min_confidence}")
        if self.actions is not None:
            actions = tuple(self.actions)
            for name in actions:
                if name not in effects():
                    raise UnknownNameError("segmentable action", name, effects())
            object.__setattr__(self, "actions", actions)


# --- segmentation ------------------------------------------------------------------------------


def segment(
    log: IngestedLog,
    series: AtomSeries,
    vocabulary: Vocabulary | None = None,
    config: SegmentationConfig | None = None,
) -> LogicalTrajectory:
    """The logical trajectory of an unlabelled log, found in the data (steps ``"segmented"``).

    ``series`` must be the predicate series of ``log``
    (:func:`dominfer.ingest.atoms.series.evaluate`); the log's scene is aligned again on its clock
    to measure motion. With a tracked gripper, pre- and post-images are read from ``series`` as
    :func:`dominfer.ingest.atoms.trajectory.from_labels` reads them, at the segment's ends; without
    one, from the series of the denoised poses with the hand placed (see the module docstring).
    """
    cfg = config or SegmentationConfig()
    vocab = vocabulary or Vocabulary.default()
    ticks, scene = align(log, series.config)
    if not np.array_equal(ticks, series.ticks):
        raise IngestError(
            f"{log.source}: the atom series has other ticks than the log (evaluate the series "
            "from this log, with the same SeriesConfig)"
        )
    # A gripper counts as tracked only with its finger width: poses alone (a ROS 2 bag of TF)
    # cannot say when it closes, so objects are then followed as in a human demonstration.
    gripper = (
        GRIPPER_FRAME in log.frames
        and not log.properties.filter(
            (pl.col("object") == GRIPPER_FRAME) & (pl.col("property") == GRIPPER_WIDTH)
        ).is_empty()
    )
    effects = _effects(vocab, cfg)
    rate = series.config.rate_hz
    types = dict(zip(scene.names, scene.types, strict=True))
    if not gripper:
        return _segment_by_hand(log, series, scene, effects, types, vocab, cfg)
    activity = _activity(scene, scene.positions, True, cfg, rate)
    calm = _calm_runs(activity <= 1.0, max(1, round(cfg.min_calm_s * rate)))
    events = _event_ticks(series, effects)
    groups = _group(events, max(1, round(cfg.merge_events_s * rate)))
    while True:  # drop the events whose segment no action explains, and place the others again
        steps: list[TrajectoryStep | None] = []
        for start, end in _windows(groups, calm, activity):
            steps.append(
                _step(series, start, end, effects, series.predicates, types, vocab, cfg, 1.0)
            )
        if all(s is not None for s in steps):
            break
        groups = [g for g, step in zip(groups, steps, strict=True) if step is not None]
    found = tuple(s for s in steps if s is not None)
    return LogicalTrajectory(series.source, found, series.state_at(0), series.state_at(-1))


def _step(
    series: AtomSeries,
    start: int,
    end: int,
    effects: Sequence[ActionEffect],
    observable: frozenset[str],
    types: Mapping[str, str],
    vocab: Vocabulary,
    cfg: SegmentationConfig,
    evidence: float,
) -> TrajectoryStep | None:
    """The named step of the window ``[start, end)`` of ``series``, or None when no action
    explains it with at least ``cfg.min_confidence``."""
    start_ns = int(series.ticks[start])
    end_ns = int(series.ticks[end]) if end < series.num_steps else series.end_ns
    pre, post = series.state_before(start_ns), series.state_from(end_ns)
    named = name_change(pre, post, effects, observable, types, vocab)
    if named is None:
        return None
    action, confidence = named
    confidence *= evidence
    if confidence < cfg.min_confidence:
        return None
    return TrajectoryStep(action, start_ns, end_ns, pre, post, "segmented", confidence)


# --- without a gripper -------------------------------------------------------------------------


@dataclass(frozen=True)
class _Event:
    """An event of a log without a gripper: ticks ``[first, last]``; a ``grasp`` or ``release``
    of a move, or a ``process`` switch."""

    first: int
    last: int
    kind: Literal["grasp", "release", "process"]
    move: ObjectMove | None = None

    @property
    def order(self) -> tuple[int, int]:
        """Sort key: a release before a process before a grasp at the same tick (one hand)."""
        return (self.first, {"release": 0, "process": 1, "grasp": 2}[self.kind])


def _segment_by_hand(
    log: IngestedLog,
    series: AtomSeries,
    scene: SceneArrays,
    effects: Sequence[ActionEffect],
    types: Mapping[str, str],
    vocab: Vocabulary,
    cfg: SegmentationConfig,
) -> LogicalTrajectory:
    """Segmentation of a log without a tracked gripper (see the module docstring)."""
    rate = series.config.rate_hz
    movables = tuple(scene.names[i] for i in scene.indices_of_type("movable"))
    merge: frozenset[tuple[int, int]] = frozenset()
    for _ in range(3):  # rests in the air join the moves around them; a few rounds settle it
        tracks = track_objects(log, series.ticks, movables, cfg.motion, merge=merge)
        clean = evaluate(_hand_log(log, series.ticks, tracks), vocab, series.config)
        in_air = _rests_in_air(clean, tracks) - merge
        if not in_air:
            break
        merge = merge | in_air
    carried = tracks.carried()
    supported = _supported(clean, tracks.names)
    positions = scene.positions.copy()
    positions[:, scene.indices_of_type("movable")] = tracks.positions
    activity = _activity(scene, positions, False, cfg, rate)
    calm = _calm_runs(activity <= 1.0, max(1, round(cfg.min_calm_s * rate)))
    events = [_Event(m.grasp, m.grasp, "grasp", m) for m in tracks.moves]
    events += [_Event(m.release, m.release, "release", m) for m in tracks.moves]
    processes = [e for e in effects if e.event != HOLDING]
    gap = max(1, round(cfg.merge_events_s * rate))
    events += [_Event(a, b, "process") for a, b in _group(_event_ticks(clean, processes), gap)]
    while True:  # drop the events whose segment no action explains, and place the others again
        events.sort(key=lambda e: e.order)
        steps: list[TrajectoryStep | None] = []
        for event, (start, end) in zip(
            events, _hand_windows(events, calm, activity, supported, carried), strict=True
        ):
            evidence = _evidence(event, cfg)
            steps.append(
                _step(clean, start, end, effects, clean.predicates, types, vocab, cfg, evidence)
            )
        if all(s is not None for s in steps):
            break
        events = [e for e, step in zip(events, steps, strict=True) if step is not None]
    found = tuple(s for s in steps if s is not None)
    return LogicalTrajectory(series.source, found, clean.state_at(0), clean.state_at(-1))


def _evidence(event: _Event, cfg: SegmentationConfig) -> float:
    """How surely a grasp or release happened: full once the object went 1.5 × ``min_lift_m``
    and the tracker saw the moment; half for one the tracker never saw. 1 for a process."""
    move = event.move
    if move is None:
        return 1.0
    distance = min(1.0, move.excursion / (1.5 * cfg.motion.min_lift_m))
    seen = move.grasp_seen if event.kind == "grasp" else move.release_seen
    return distance * (0.5 + 0.5 * min(1.0, seen / 0.6))


def _hand_log(log: IngestedLog, ticks: IntArray, tracks: ObjectTracks) -> IngestedLog:
    """``log`` with the movable objects on their denoised tracks at every tick, and a hand: at
    the carried object, closed, while one is carried (the one grasped last, should two be);
    far away and open otherwise."""
    steps = len(ticks)
    hand = np.broadcast_to(ABSENT_GRIPPER_POSITION, (steps, 3)).copy()
    width = np.full(steps, OPEN_GRIPPER_WIDTH)
    for move in tracks.moves:  # sorted by grasp: a later grasp takes the hand
        span = slice(move.grasp, move.release)
        hand[span] = tracks.positions[span, move.index]
        width[span] = 0.0
    names = list(tracks.names)
    frames = [*names, GRIPPER_FRAME]
    positions = np.concatenate([tracks.positions, hand[:, None]], axis=1)  # (T, M + 1, 3)
    down = np.broadcast_to((1.0, 0.0, 0.0, 0.0), (steps, 1, 4))
    quaternions = np.concatenate([tracks.quaternions, down], axis=1)
    index = np.repeat(np.arange(len(frames)), steps)
    time = np.tile(ticks, len(frames))
    p = positions.transpose(1, 0, 2).reshape(-1, 3)
    q = quaternions.transpose(1, 0, 2).reshape(-1, 4)
    moved = pl.DataFrame(
        {
            "t_ns": time,
            "frame": pl.Series(frames, dtype=pl.String).gather(index),
            "x": p[:, 0],
            "y": p[:, 1],
            "z": p[:, 2],
            "qx": q[:, 0],
            "qy": q[:, 1],
            "qz": q[:, 2],
            "qw": q[:, 3],
        },
        schema=log.poses.schema,
    )
    kept = log.poses.filter(~pl.col("frame").is_in(frames))
    grip = pl.DataFrame(
        {"t_ns": ticks, "object": GRIPPER_FRAME, "property": GRIPPER_WIDTH, "value": width},
        schema=log.properties.schema,
    )
    properties = log.properties.filter(pl.col("object") != GRIPPER_FRAME)
    return replace(
        log,
        poses=pl.concat([kept, moved]).sort("frame", "t_ns", maintain_order=True),
        properties=pl.concat([properties, grip]),
    )


def _supported(series: AtomSeries, names: Sequence[str]) -> BoolArray:
    """(T, M): each object of ``names`` rests on or in something (a support atom holds)."""
    supported = np.zeros((series.num_steps, len(names)), dtype=np.bool_)
    position = {name: k for k, name in enumerate(names)}
    rests = support_predicates()
    for i, atom in enumerate(series.atoms):
        if atom.predicate in rests and atom.objects and atom.objects[0] in position:
            supported[:, position[atom.objects[0]]] |= series.values[:, i]
    return supported


def _rests_in_air(series: AtomSeries, tracks: ObjectTracks) -> frozenset[tuple[int, int]]:
    """The rests (object index, start) between two moves where the object rests on nothing."""
    supported = _supported(series, tracks.names)
    out = set()
    for k, rests in enumerate(tracks.rests):
        for start, end in rests[1:-1]:
            if not supported[(start + end) // 2, k]:
                out.add((k, start))
    return frozenset(out)


def _hand_windows(
    events: Sequence[_Event],
    calm: Sequence[tuple[int, int]],
    activity: FloatArray,
    supported: BoolArray,
    carried: BoolArray,
) -> list[tuple[int, int]]:
    """The tick window ``[start, end)`` of each event's action (see the module docstring)."""
    steps = len(activity)
    if not events:
        return []
    starts, ends = [0] * len(events), [steps] * len(events)
    before = [b for _, b in calm if b <= events[0].first]
    starts[0] = before[-1] if before else 0
    after = [a for a, _ in calm if a >= events[-1].last]
    ends[-1] = after[0] if after else steps
    for i in range(len(events) - 1):
        e, f = events[i], events[i + 1]
        if e.kind == "grasp" and f.kind == "release" and e.move is f.move and e.move is not None:
            move = e.move
            # a calm period in the air splits the move; else its apex, surely off every support
            inside = [
                (a, b)
                for a, b in calm
                if a >= move.grasp
                and b <= move.release
                and carried[a:b, move.index].all()
                and not supported[a:b, move.index].any()
            ]
            if inside:
                a, b = max(inside, key=lambda run: (run[1] - run[0], -run[0]))
                ends[i], starts[i + 1] = a, b
            else:
                ends[i], starts[i + 1] = move.apex, move.apex + 1
            continue
        last, first = e.last, f.first
        between = [(a, b) for a, b in calm if a >= last and b <= first]
        if between:
            a, b = max(between, key=lambda run: (run[1] - run[0], -run[0]))
            ends[i], starts[i + 1] = a, b
        elif first > last:  # the stillest tick from the event on: it ends one, starts the next
            stillest = last + int(np.argmin(activity[last:first]))
            ends[i], starts[i + 1] = stillest, stillest + 1
        else:  # events at once: read both at the later one
            ends[i], starts[i + 1] = last, last
    return [(start, max(end, start + 1)) for start, end in zip(starts, ends, strict=True)]


def _effects(vocabulary: Vocabulary, config: SegmentationConfig) -> tuple[ActionEffect, ...]:
    """The registry entries in use: those of ``config.actions`` the vocabulary has."""
    known = effects()
    names = config.actions if config.actions is not None else tuple(known)
    found = []
    for name in names:
        if name not in vocabulary.action_names:
            continue
        effect = known[name]
        if vocabulary.action(name).arity != effect.arity:
            raise IngestError(
                f"action {name} takes {vocabulary.action(name).arity} arguments in the "
                f"vocabulary but {effect.arity} in the effect registry"
            )
        found.append(effect)
    return tuple(found)


def _displacement_rate(values: FloatArray, window: int, rate_hz: float) -> FloatArray:
    """(T, K) how fast each of K signals (T, K, D) changes: the norm of its change over a window
    of ``window`` ticks around each tick, per second."""
    steps = values.shape[0]
    ahead = window // 2
    behind = window - ahead
    index = np.arange(steps)
    later = values[np.minimum(index + ahead, steps - 1)]
    earlier = values[np.maximum(index - behind, 0)]
    change: FloatArray = np.linalg.norm(np.nan_to_num(later - earlier), axis=-1)
    return change * (rate_hz / window)


def _activity(
    scene: SceneArrays,
    positions: FloatArray,
    gripper: bool,
    config: SegmentationConfig,
    rate: float,
) -> FloatArray:
    """(T,) the largest ratio of a speed or property rate to its threshold (calm where it is at
    most 1): of the gripper and its width with a gripper, else of the movable objects at
    ``positions`` (T, N, 3), and of every property."""
    window = max(1, round(config.speed_window_s * rate))
    speed = max(config.speed_threshold, 1e-12)
    prop_rate = max(config.property_rate_threshold, 1e-12)
    parts = [np.zeros(scene.num_steps)]
    if gripper:
        grip = _displacement_rate(scene.gripper_position[:, np.newaxis], window, rate)
        parts.append(grip[:, 0] / speed)
        width = _displacement_rate(scene.gripper_width[:, np.newaxis, np.newaxis], window, rate)
        parts.append(width[:, 0] / prop_rate)
    else:
        objects = _displacement_rate(positions[:, scene.indices_of_type("movable")], window, rate)
        if objects.shape[1]:
            parts.append(objects.max(axis=1) / speed)
    for key in sorted(scene.properties):
        rates = _displacement_rate(scene.properties[key][..., np.newaxis], window, rate)
        if rates.shape[1]:
            parts.append(rates.max(axis=1) / prop_rate)
    activity: FloatArray = np.max(np.stack(parts), axis=0)
    return activity


def _runs(flags: BoolArray) -> list[tuple[int, int]]:
    """The maximal runs ``[start, end)`` of True in ``flags``."""
    padded = np.concatenate([[False], flags, [False]]).astype(np.int8)
    edges = np.diff(padded)
    return list(
        zip(np.flatnonzero(edges == 1).tolist(), np.flatnonzero(edges == -1).tolist(), strict=True)
    )


def _calm_runs(calm: BoolArray, min_ticks: int) -> list[tuple[int, int]]:
    """The calm periods ``[start, end)`` of at least ``min_ticks`` ticks."""
    return [(a, b) for a, b in _runs(calm) if b - a >= min_ticks]


def _event_ticks(series: AtomSeries, effects: Iterable[ActionEffect]) -> list[int]:
    """Sorted ticks at which an event predicate of ``effects`` switches (the first tick of its
    new value)."""
    predicates = {e.event for e in effects}
    columns = [
        series.values[:, i] for i, atom in enumerate(series.atoms) if atom.predicate in predicates
    ]
    if not columns:
        return []
    stacked = np.stack(columns, axis=1)
    switched = (stacked[1:] != stacked[:-1]).any(axis=1)
    return (np.flatnonzero(switched) + 1).tolist()


def _group(events: Sequence[int], gap: int) -> list[tuple[int, int]]:
    """Events as ``(first, last)`` groups whose consecutive ticks are at most ``gap`` apart."""
    groups: list[tuple[int, int]] = []
    for tick in events:
        if groups and tick - groups[-1][1] <= gap:
            groups[-1] = (groups[-1][0], tick)
        else:
            groups.append((tick, tick))
    return groups


def _windows(
    groups: Sequence[tuple[int, int]], calm: Sequence[tuple[int, int]], activity: FloatArray
) -> list[tuple[int, int]]:
    """The tick window ``[start, end)`` of each event group's action (see the module doc)."""
    steps = len(activity)
    if not groups:
        return []
    starts, ends = [0] * len(groups), [steps] * len(groups)
    before = [b for _, b in calm if b <= groups[0][0]]
    starts[0] = before[-1] if before else 0
    after = [a for a, _ in calm if a >= groups[-1][1]]
    ends[-1] = after[0] if after else steps
    for i in range(len(groups) - 1):
        last, first = groups[i][1], groups[i + 1][0]
        between = [(a, b) for a, b in calm if a >= last and b <= first]
        if between:
            a, b = max(between, key=lambda run: (run[1] - run[0], -run[0]))
            ends[i], starts[i + 1] = a, b
        else:  # the stillest tick strictly between the events; its state ends one, starts the next
            stillest = last + 1 + int(np.argmin(activity[last + 1 : first]))
            ends[i], starts[i + 1] = stillest, stillest + 1
    # a window holds at least its event's tick (a calm period may start right at the event)
    return [(start, max(end, start + 1)) for start, end in zip(starts, ends, strict=True)]
