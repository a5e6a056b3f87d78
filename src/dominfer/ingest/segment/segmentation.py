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
   - Where the tracker lost an object (:mod:`dominfer.ingest.atoms.unseen`), a move whose
     middle it did not see (the object vanished at one rest and reappeared at another) is still
     the move, its confidence times ``hidden_move_confidence`` (in proportion to how much of it
     was lost); one that cannot have been the carry — the hand moved another object meanwhile,
     or the object was gone too long — is **inferred** from the changed rest: its steps have
     source ``"inferred"`` and their confidence is times ``inferred_move_confidence``. While a
     carried object is unseen, the atoms that follow from its being in the hand (``holding``,
     resting on nothing) are known and the others unknown; what depends on an object lost at
     rest is unknown.

2. **Calm periods.** A tick is calm when the gripper (without one: every movable object, on its
   denoised track) is slower than ``speed_threshold`` and no property (the gripper's width
   included) changes faster than ``property_rate_threshold``. Two consecutive actions are
   separated at the longest calm period between their events or, with none, at the stillest tick
   between them; a grasp and the release of the same move, without a gripper, at a calm period
   in the air or else at the move's apex, where the object is surely carried. The first action
   starts after the last calm period before it, the last ends at the first calm period after it.
3. **Naming.** The change between a segment's pre-image and post-image is matched against
   :func:`~dominfer.ingest.segment.action_effects.effects` by
   :func:`~dominfer.ingest.segment.action_effects.name_change`, on the best estimate of every
   atom (the last known value of an unknown one, or the denoised tracks' without a gripper).
   A step records the atoms observed true in its pre- and post-image and those unknown there;
   where the tick just before (after) it has unknown atoms, they are read at the tick of the
   calm period before (after) it with the fewest, as nothing moves in a calm period.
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
    unknown_atoms,
)
from dominfer.ingest.atoms.trajectory import LogicalTrajectory, StepSource, TrajectoryStep
from dominfer.ingest.atoms.unseen import lost_ticks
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
from dominfer.logic.atoms import Atom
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
    # A move the tracker lost in its middle (seen only where it rests before and after) has its
    # confidence times this; one lost for part of it, times a share of this in proportion.
    hidden_move_confidence: float = 0.6
    # A move never seen at all, inferred from an object resting elsewhere after the tracker lost
    # it, has its confidence times this (its steps are "inferred").
    inferred_move_confidence: float = 0.3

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
        for name in ("min_confidence", "hidden_move_confidence", "inferred_move_confidence"):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and 0.0 <= value <= 1.0):
                raise IngestError(f"{name} must lie in [0, 1], got {value!r}")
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
    reading = _Reading(series, series.bridged(), calm)
    events = _event_ticks(series.atoms, reading.estimate, effects)
    groups = _group(events, max(1, round(cfg.merge_events_s * rate)))
    while True:  # drop the events whose segment no action explains, and place the others again
        steps: list[TrajectoryStep | None] = []
        for start, end in _windows(groups, calm, activity):
            steps.append(_step(reading, start, end, effects, series.predicates, types, vocab, cfg))
        if all(s is not None for s in steps):
            break
        groups = [g for g, step in zip(groups, steps, strict=True) if step is not None]
    found = tuple(s for s in steps if s is not None)
    return LogicalTrajectory(series.source, found, series.state_at(0), series.state_at(-1))


@dataclass(frozen=True, eq=False)
class _Reading:
    """Where steps are read: ``series`` (three-valued) for what was observed, ``estimate``
    (T, A) for naming, and the ``calm`` periods in which a pre- or post-image may move off the
    step's ends to a tick with fewer unknown atoms."""

    series: AtomSeries
    estimate: BoolArray
    calm: Sequence[tuple[int, int]]

    def state(self, index: int) -> frozenset[Atom]:
        """The estimated state at tick ``index``."""
        atoms = self.series.atoms
        return frozenset(atoms[a] for a in np.flatnonzero(self.estimate[index]))

    def observed(self, index: int, step: int) -> int:
        """The tick to read the observed state at instead of ``index``, searching the calm period
        around it in direction ``step`` (-1 before a step, +1 after one) for the fewest unknown
        atoms; ``index`` itself when nothing is unknown there."""
        series = self.series
        if not series.has_unknown or not series.unknowns[index].any():
            return index
        for a, b in self.calm:
            if a <= index < b:
                span = np.arange(index, a - 1, -1) if step < 0 else np.arange(index, b)
                counts = series.unknowns[span].sum(axis=1)
                return int(span[int(np.argmin(counts))])
        return index


def _step(
    reading: _Reading,
    start: int,
    end: int,
    effects: Sequence[ActionEffect],
    observable: frozenset[str],
    types: Mapping[str, str],
    vocab: Vocabulary,
    cfg: SegmentationConfig,
    evidence: float = 1.0,
    source: StepSource = "segmented",
) -> TrajectoryStep | None:
    """The named step of the window ``[start, end)``, or None when no action explains it with
    at least ``cfg.min_confidence``."""
    series = reading.series
    start_ns = int(series.ticks[start])
    end_ns = int(series.ticks[end]) if end < series.num_steps else series.end_ns
    before, after = series.index_before(start_ns), series.index_from(end_ns)
    named = name_change(
        reading.state(before), reading.state(after), effects, observable, types, vocab
    )
    if named is None:
        return None
    action, confidence = named
    confidence *= evidence
    if confidence < cfg.min_confidence:
        return None
    before, after = reading.observed(before, -1), reading.observed(after, 1)
    return TrajectoryStep(
        action,
        start_ns,
        end_ns,
        series.state_at(before),
        series.state_at(after),
        source,
        confidence,
        series.unknown_at(before),
        series.unknown_at(after),
    )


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
    indices = scene.indices_of_type("movable")
    movables = tuple(scene.names[i] for i in indices)
    lost = lost_ticks(log, series.ticks, scene.names, series.config.max_unseen_frames)
    estimate = replace(series.config, max_unseen_frames=None)  # the tracks' best guess, in full
    merge: frozenset[tuple[int, int]] = frozenset()
    for _ in range(3):  # rests in the air join the moves around them; a few rounds settle it
        tracks = track_objects(
            log, series.ticks, movables, cfg.motion, merge=merge, lost=lost[:, indices]
        )
        clean = evaluate(_hand_log(log, series.ticks, tracks), vocab, estimate)
        in_air = _rests_in_air(clean, tracks) - merge
        if not in_air:
            break
        merge = merge | in_air
    carried = tracks.carried()
    supported = _supported(clean, tracks.names)
    positions = scene.positions.copy()
    positions[:, indices] = tracks.positions
    activity = _activity(scene, positions, False, cfg, rate)
    calm = _calm_runs(activity <= 1.0, max(1, round(cfg.min_calm_s * rate)))
    observed = clean
    if lost.any():  # what the tracker did not see is unknown, except what the carry implies
        in_hand = np.zeros(lost.shape, dtype=np.bool_)
        in_hand[:, indices] = carried
        unknown = unknown_atoms(vocab, scene, clean.atoms, lost, in_hand)
        observed = replace(clean, values=clean.values & ~unknown, unknown=unknown)
    reading = _Reading(observed, clean.values, calm)
    events = [_Event(m.grasp, m.grasp, "grasp", m) for m in tracks.moves]
    events += [_Event(m.release, m.release, "release", m) for m in tracks.moves]
    processes = [e for e in effects if e.event != HOLDING]
    gap = max(1, round(cfg.merge_events_s * rate))
    ticks = _event_ticks(clean.atoms, clean.values, processes)
    events += [_Event(a, b, "process") for a, b in _group(ticks, gap)]
    while True:  # drop the events whose segment no action explains, and place the others again
        events.sort(key=lambda e: e.order)
        steps: list[TrajectoryStep | None] = []
        for event, (start, end) in zip(
            events, _hand_windows(events, calm, activity, supported, carried), strict=True
        ):
            evidence = _evidence(event, cfg)
            inferred = event.move is not None and event.move.inferred
            source: StepSource = "inferred" if inferred else "segmented"
            steps.append(
                _step(
                    reading, start, end, effects, clean.predicates, types, vocab, cfg,
                    evidence, source,
                )
            )  # fmt: skip
        if all(s is not None for s in steps):
            break
        events = [e for e, step in zip(events, steps, strict=True) if step is not None]
    found = tuple(s for s in steps if s is not None)
    return LogicalTrajectory(series.source, found, observed.state_at(0), observed.state_at(-1))


def _evidence(event: _Event, cfg: SegmentationConfig) -> float:
    """How surely a grasp or release happened: full once the object went 1.5 × ``min_lift_m``
    and the tracker saw the moment; half for one the tracker never saw; times
    ``hidden_move_confidence`` for a move the tracker lost in its middle (a share of it for one
    lost in part), ``inferred_move_confidence`` for one it never saw. 1 for a process."""
    move = event.move
    if move is None:
        return 1.0
    distance = min(1.0, move.excursion / (1.5 * cfg.motion.min_lift_m))
    if move.inferred:
        return distance * cfg.inferred_move_confidence
    seen = move.grasp_seen if event.kind == "grasp" else move.release_seen
    hidden = 1.0 - (1.0 - cfg.hidden_move_confidence) * move.hidden
    return distance * (0.5 + 0.5 * min(1.0, seen / 0.6)) * hidden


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


def _event_ticks(
    atoms: Sequence[Atom], values: BoolArray, effects: Iterable[ActionEffect]
) -> list[int]:
    """Sorted ticks at which an event predicate of ``effects`` switches in ``values`` (T, A) of
    ``atoms`` (the first tick of its new value)."""
    predicates = {e.event for e in effects}
    columns = [values[:, i] for i, atom in enumerate(atoms) if atom.predicate in predicates]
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
