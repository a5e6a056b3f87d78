"""Segmentation of an unlabelled demonstration into named actions.

Without action labels (a human demonstration, or a sim demo recorded with ``labels=False``) the
actions are found in the data:

1. **Events.** Each action of the effect registry names the predicate whose change marks the
   moment it happens (:attr:`ActionEffect.event`): an object is grasped or released (``holding``
   switches; without a tracked gripper, the object leaves or reaches a support), or a process
   finishes (``cleaned``, ``cooked``, ``drawn``, ``labeled`` switch). Events closer than
   ``merge_events_s`` are one action.
2. **Calm periods.** A tick is calm when the gripper is slower than ``speed_threshold`` and no
   property (the gripper's width included) changes faster than ``property_rate_threshold``.
   Without a tracked gripper the movable objects' speeds take the gripper's place; with one
   they are left out, since objects move only with the gripper and their tracked poses are the
   noisier. Two consecutive actions are separated at the longest calm period between their
   events or, with none, at the stillest tick between them; the first action starts after the
   last calm period before it, the last ends at the first calm period after it.
3. **Naming.** The change between a segment's pre-image and post-image is matched against
   :data:`EFFECT_REGISTRY`: for each action whose key changes are all observed, with arguments of
   fitting types, the confidence is the fraction of its expected changes (and required context
   atoms) observed. The best action wins: highest confidence, then most changes explained, then
   the most arguments (the more specific explanation), then registry order.

Without a tracked gripper ``holding`` and ``hand_empty`` are not observable, and are left out of
both the key changes and the confidence.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
import polars as pl

from dominfer.errors import IngestError, UnknownNameError
from dominfer.ingest.series import AtomSeries, align, remove_flickers
from dominfer.ingest.tables import IngestedLog
from dominfer.ingest.trajectory import LogicalTrajectory, TrajectoryStep
from dominfer.log_format import GRIPPER_FRAME, GRIPPER_WIDTH
from dominfer.logic.action import GroundAction, State
from dominfer.logic.atoms import Atom, LiftedAtom
from dominfer.logic.classifiers import BoolArray
from dominfer.logic.geometry import FloatArray
from dominfer.logic.scene import SceneArrays
from dominfer.logic.vocabulary import Vocabulary

GRIPPER_PREDICATES = frozenset({"holding", "hand_empty"})
"""Predicates that only a tracked gripper makes observable."""

SUPPORT_PREDICATES = ("on", "on_table", "in_region", "in_sink", "on_stove", "in_bin")
"""Predicates saying that their first argument rests on or in something. Without a tracked
gripper an object is taken to be carried while none of them holds for it or while it moves, and
a grasp or release is the moment it starts or stops being carried. (``on_peg`` is left out: a
disk lifted up a peg's stick is still threaded on it.)"""

HOLDING = "holding"


# --- the effect registry -----------------------------------------------------------------------


@dataclass(frozen=True)
class Change:
    """An expected change: one of ``atoms`` appears (``+``) or disappears (``-``).

    A ``key`` change must be observed (where it is observable) for the action to be named at all.
    Variables that are not parameters of the action match any object.
    """

    sign: Literal["+", "-"]
    atoms: tuple[LiftedAtom, ...]
    key: bool = False

    def __str__(self) -> str:
        return self.sign + "|".join(str(a) for a in self.atoms) + ("!" if self.key else "")


@dataclass(frozen=True)
class ActionEffect:
    """The typical effect of a vocabulary action, by which a segment is named.

    ``parameters`` are the action's parameter names in order; ``event`` is the predicate whose
    switch marks the moment the action happens; ``requires`` are atoms that hold in the
    pre-image (context, e.g. the pen is held while drawing).
    """

    action: str
    parameters: tuple[str, ...]
    changes: tuple[Change, ...]
    event: str
    requires: tuple[LiftedAtom, ...] = ()
    description: str = ""

    @property
    def arity(self) -> int:
        """Number of parameters."""
        return len(self.parameters)


EFFECT_REGISTRY: dict[str, ActionEffect] = {}
"""The effect signature of every action segmentation can name, in order of priority."""


def _lifted(text: str) -> LiftedAtom:
    name, _, rest = text.partition("(")
    args = tuple(a.strip() for a in rest.rstrip(")").split(",") if a.strip())
    return LiftedAtom(name.strip(), args)


def _change(text: str) -> Change:
    """The change written ``+on(o,u)!`` (see :func:`register_effect`)."""
    sign, body = text[0], text[1:]
    if sign not in "+-":
        raise IngestError(f"effect change {text!r} must start with + or -")
    key = body.endswith("!")
    atoms = tuple(_lifted(a) for a in body.rstrip("!").split("|"))
    return Change("+" if sign == "+" else "-", atoms, key)


def register_effect(
    action: str,
    parameters: Sequence[str],
    *changes: str,
    event: str = HOLDING,
    requires: Sequence[str] = (),
    description: str = "",
) -> ActionEffect:
    """Register the typical effect of ``action`` with parameters ``parameters``.

    Each change is written ``+atom`` (appears) or ``-atom`` (disappears), atoms as ``on(o,u)``;
    ``a|b`` lists alternatives of which one suffices, and a trailing ``!`` marks a key change.
    ``event`` is the predicate whose switch marks the moment the action happens; ``requires``
    are atoms (same syntax) that hold in the pre-image.
    """
    if action in EFFECT_REGISTRY:
        raise IngestError(f"the effect of action {action!r} is registered twice")
    effect = ActionEffect(
        action,
        tuple(parameters),
        tuple(_change(c) for c in changes),
        event,
        tuple(_lifted(r) for r in requires),
        description,
    )
    if not any(c.key for c in effect.changes):
        raise IngestError(f"the effect of action {action!r} has no key change")
    EFFECT_REGISTRY[action] = effect
    return effect


_FROM = "on_table(o)|in_sink(o)|on_stove(o)|in_bin(o)|in_region(o,r)"
register_effect(
    "pick", ("o",), "+holding(o)!", "-hand_empty()", f"-{_FROM}!",
    description="o is grasped and lifted off the table, a region, the sink, stove or bin",
)  # fmt: skip
register_effect(
    "unstack", ("o", "u"), "+holding(o)!", "-hand_empty()", "-on(o,u)!", "+clear(u)",
    description="o is grasped and lifted off the support u",
)  # fmt: skip
register_effect(
    "put_down", ("o",), "-holding(o)!", "+hand_empty()", "+on_table(o)!",
    description="held o is released onto the table",
)  # fmt: skip
register_effect(
    "stack", ("o", "u"), "-holding(o)!", "+hand_empty()", "+on(o,u)!", "-clear(u)",
    description="held o is released onto the support u",
)  # fmt: skip
register_effect(
    "place", ("o", "r"), "-holding(o)!", "+hand_empty()", "+in_region(o,r)!",
    description="held o is released into region r",
)  # fmt: skip
register_effect(
    "put_in_sink", ("o",), "-holding(o)!", "+hand_empty()", "+in_sink(o)!",
    description="held o is released into the sink",
)  # fmt: skip
register_effect(
    "put_on_stove", ("o",), "-holding(o)!", "+hand_empty()", "+on_stove(o)!",
    description="held o is released onto the stove",
)  # fmt: skip
register_effect(
    "put_in_bin", ("o",), "-holding(o)!", "+hand_empty()", "+in_bin(o)!",
    description="held o is released into the bin",
)  # fmt: skip
register_effect(
    "place_on_peg", ("o", "p"), "-holding(o)!", "+hand_empty()", "+on_peg(o,p)!",
    description="held o is threaded onto peg p",
)  # fmt: skip
register_effect(
    "wash", ("o",), "+cleaned(o)!", event="cleaned", requires=("in_sink(o)",),
    description="o in the sink becomes clean",
)  # fmt: skip
register_effect(
    "cook", ("o",), "+cooked(o)!", event="cooked", requires=("on_stove(o)",),
    description="o on the stove becomes cooked",
)  # fmt: skip
register_effect(
    "draw", ("pen", "paper"), "+drawn(paper)!", event="drawn", requires=("holding(pen)",),
    description="paper is drawn on with the held pen",
)  # fmt: skip
register_effect(
    "label", ("pen", "o"), "+labeled(o)!", event="labeled", requires=("holding(pen)",),
    description="o is labelled with the held pen",
)  # fmt: skip


# --- configuration -----------------------------------------------------------------------------


@dataclass(frozen=True)
class SegmentationConfig:
    """Thresholds of :func:`segment`."""

    # m/s: the gripper (or, without one, a movable object) faster than this is moving: the tick
    # is not calm. Without a gripper, an object this fast is taken to be carried.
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
                if name not in EFFECT_REGISTRY:
                    raise UnknownNameError("segmentable action", name, EFFECT_REGISTRY)
            object.__setattr__(self, "actions", actions)


# --- segmentation ------------------------------------------------------------------------------


def segment(
    log: IngestedLog,
    series: AtomSeries,
    vocabulary: Vocabulary | None = None,
    config: SegmentationConfig | None = None,
) -> LogicalTrajectory:
    """The logical trajectory of an unlabelled log, found in the data (steps ``"segmented"``).

    ``series`` must be the predicate series of ``log`` (:func:`dominfer.ingest.series.evaluate`);
    the log's scene is aligned again on its clock to measure motion. Pre- and post-images are
    read as :func:`dominfer.ingest.trajectory.from_labels` reads them, at the segment's ends.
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
    speeds, activity = _activity(scene, gripper, cfg, rate)
    calm = _calm_runs(activity <= 1.0, max(1, round(cfg.min_calm_s * rate)))
    carried = None if gripper else _carried(series, scene, speeds > cfg.speed_threshold)
    events = _event_ticks(series, effects, carried)
    groups = _group(events, max(1, round(cfg.merge_events_s * rate)))
    observable = frozenset(p for p in series.predicates if gripper or p not in GRIPPER_PREDICATES)
    types = dict(zip(scene.names, scene.types, strict=True))
    while True:  # drop the events whose segment no action explains, and place the others again
        steps: list[TrajectoryStep | None] = []
        for start, end in _windows(groups, calm, activity):
            start_ns = int(series.ticks[start])
            end_ns = int(series.ticks[end]) if end < series.num_steps else series.end_ns
            pre, post = series.state_before(start_ns), series.state_from(end_ns)
            named = name_change(pre, post, effects, observable, types, vocab)
            if named is None or named[1] < cfg.min_confidence:
                steps.append(None)
                continue
            action, confidence = named
            step = TrajectoryStep(action, start_ns, end_ns, pre, post, "segmented", confidence)
            steps.append(step)
        if all(s is not None for s in steps):
            break
        groups = [g for g, step in zip(groups, steps, strict=True) if step is not None]
    found = tuple(s for s in steps if s is not None)
    return LogicalTrajectory(series.source, found, series.state_at(0), series.state_at(-1))


def _effects(vocabulary: Vocabulary, config: SegmentationConfig) -> tuple[ActionEffect, ...]:
    """The registry entries in use: those of ``config.actions`` the vocabulary has."""
    names = config.actions if config.actions is not None else tuple(EFFECT_REGISTRY)
    effects = []
    for name in names:
        if name not in vocabulary.action_names:
            continue
        effect = EFFECT_REGISTRY[name]
        if vocabulary.action(name).arity != effect.arity:
            raise IngestError(
                f"action {name} takes {vocabulary.action(name).arity} arguments in the "
                f"vocabulary but {effect.arity} in the effect registry"
            )
        effects.append(effect)
    return tuple(effects)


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
    scene: SceneArrays, gripper: bool, config: SegmentationConfig, rate: float
) -> tuple[FloatArray, FloatArray]:
    """The (T, M) speed of each movable object (m/s, scene order) and the (T,) activity: the
    largest ratio of a speed or property rate to its threshold (calm where it is at most 1)."""
    window = max(1, round(config.speed_window_s * rate))
    speed = max(config.speed_threshold, 1e-12)
    prop_rate = max(config.property_rate_threshold, 1e-12)
    objects = _displacement_rate(scene.positions[:, scene.indices_of_type("movable")], window, rate)
    parts = [np.zeros(scene.num_steps)]
    if gripper:
        grip = _displacement_rate(scene.gripper_position[:, np.newaxis], window, rate)
        parts.append(grip[:, 0] / speed)
        width = _displacement_rate(scene.gripper_width[:, np.newaxis, np.newaxis], window, rate)
        parts.append(width[:, 0] / prop_rate)
    elif objects.shape[1]:
        parts.append(objects.max(axis=1) / speed)
    for key in sorted(scene.properties):
        rates = _displacement_rate(scene.properties[key][..., np.newaxis], window, rate)
        if rates.shape[1]:
            parts.append(rates.max(axis=1) / prop_rate)
    activity: FloatArray = np.max(np.stack(parts), axis=0)
    return objects, activity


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
    series: AtomSeries, effects: Iterable[ActionEffect], carried: BoolArray | None
) -> list[int]:
    """Sorted ticks at which an event predicate switches (the first tick of its new value).

    ``carried`` (T, M), when given, stands in for ``holding`` (no gripper is tracked).
    """
    predicates = {e.event for e in effects}
    columns = [
        series.values[:, i]
        for i, atom in enumerate(series.atoms)
        if atom.predicate in predicates and (carried is None or atom.predicate != HOLDING)
    ]
    if carried is not None and HOLDING in predicates:
        columns.extend(carried.T)
    if not columns:
        return []
    stacked = np.stack(columns, axis=1)
    switched = (stacked[1:] != stacked[:-1]).any(axis=1)
    return (np.flatnonzero(switched) + 1).tolist()


def _carried(series: AtomSeries, scene: SceneArrays, moving: BoolArray) -> BoolArray:
    """(T, M) for each movable object: it rests on or in nothing, or it moves; filtered like the
    series (changes shorter than its minimum duration removed)."""
    movables = [scene.names[i] for i in scene.indices_of_type("movable")]
    supported = np.zeros((series.num_steps, len(movables)), dtype=np.bool_)
    position = {name: k for k, name in enumerate(movables)}
    for i, atom in enumerate(series.atoms):
        if atom.predicate in SUPPORT_PREDICATES and atom.objects and atom.objects[0] in position:
            supported[:, position[atom.objects[0]]] |= series.values[:, i]
    return remove_flickers(~supported | moving[:, : len(movables)], series.config.min_ticks)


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


# --- naming ------------------------------------------------------------------------------------


def name_change(
    pre: State,
    post: State,
    effects: Iterable[ActionEffect],
    observable: frozenset[str],
    types: Mapping[str, str],
    vocabulary: Vocabulary,
) -> tuple[GroundAction, float] | None:
    """The action of ``effects`` that best explains the change from ``pre`` to ``post``, with
    its confidence; None when no action's key changes are observed.

    ``observable`` are the predicates that could be seen to change; ``types`` maps each object
    to its type. See the module doc for how actions are ranked.
    """
    evidence = _Evidence.of(pre, post, observable)
    best: tuple[tuple[float, int, int, int], GroundAction, float] | None = None
    for priority, effect in enumerate(effects):
        action = vocabulary.action(effect.action)
        param_types = dict(zip(effect.parameters, (p.type for p in action.parameters), strict=True))
        for binding in _bindings(effect, evidence, types, param_types, vocabulary):
            hits, total = _score(effect, binding, evidence)
            confidence = hits / total
            rank = (confidence, hits, effect.arity, -priority)
            ground = GroundAction(effect.action, tuple(binding[p] for p in effect.parameters))
            if best is None or rank > best[0]:
                best = (rank, ground, confidence)
    return None if best is None else (best[1], best[2])


_Sign = Literal["+", "-", "="]  # appeared, disappeared, held before


@dataclass(frozen=True)
class _Evidence:
    """What a segment shows, by predicate: the atoms it added, deleted, and that held before."""

    atoms: Mapping[tuple[_Sign, str], tuple[Atom, ...]]
    observable: frozenset[str]

    @classmethod
    def of(cls, pre: State, post: State, observable: frozenset[str]) -> _Evidence:
        index: dict[tuple[_Sign, str], list[Atom]] = {}
        parts: tuple[tuple[_Sign, State], ...] = (("+", post - pre), ("-", pre - post), ("=", pre))
        for sign, atoms in parts:
            for atom in sorted(atoms):
                if atom.predicate in observable:
                    index.setdefault((sign, atom.predicate), []).append(atom)
        return cls({k: tuple(v) for k, v in index.items()}, observable)

    def visible(self, patterns: Iterable[LiftedAtom]) -> list[LiftedAtom]:
        """The patterns over observable predicates."""
        return [p for p in patterns if p.predicate in self.observable]

    def matches(
        self,
        sign: _Sign,
        pattern: LiftedAtom,
        binding: Mapping[str, str],
        parameters: Sequence[str],
    ) -> list[dict[str, str]]:
        """``binding`` extended in every way that makes ``pattern`` match an atom of ``sign``."""
        atoms = self.atoms.get((sign, pattern.predicate), ())
        return [b for a in atoms if (b := _unify(pattern, a, binding, parameters)) is not None]


def _unify(
    pattern: LiftedAtom, atom: Atom, binding: Mapping[str, str], parameters: Sequence[str]
) -> dict[str, str] | None:
    """``binding`` extended so that ``pattern`` matches ``atom``; free variables match anything."""
    if len(pattern.variables) != len(atom.objects):
        return None
    out = dict(binding)
    local: dict[str, str] = {}
    for var, obj in zip(pattern.variables, atom.objects, strict=True):
        scope = out if var in parameters else local
        if scope.setdefault(var, obj) != obj:
            return None
    return out


def _bindings(
    effect: ActionEffect,
    evidence: _Evidence,
    types: Mapping[str, str],
    param_types: Mapping[str, str],
    vocabulary: Vocabulary,
) -> list[dict[str, str]]:
    """Every binding of the effect's parameters under which its observable key changes are
    observed, with distinct arguments of fitting types.

    Key changes bind the parameters they mention, then required atoms that held before (where
    one does), then any object of the parameter's type binds what is left.
    """
    params = effect.parameters
    keys = [c for c in effect.changes if c.key and evidence.visible(c.atoms)]
    if not keys:
        return []
    bindings: list[dict[str, str]] = [{}]
    for change in keys:
        bindings = [
            extended
            for b in bindings
            for pattern in evidence.visible(change.atoms)
            for extended in evidence.matches(change.sign, pattern, b, params)
        ]
    for required in evidence.visible(effect.requires):
        bindings = [
            extended
            for b in bindings
            for extended in (evidence.matches("=", required, b, params) or [b])
        ]

    def fits(obj: str, param: str) -> bool:
        return vocabulary.types.is_subtype(types[obj], param_types[param])

    complete: list[dict[str, str]] = []
    for b in bindings:
        free = [p for p in params if p not in b]
        choices = [[o for o in sorted(types) if fits(o, p)] for p in free]
        for objects in itertools.product(*choices):
            full = {**b, **dict(zip(free, objects, strict=True))}
            values = [full[p] for p in params]
            if (
                all(fits(full[p], p) for p in params)
                and len(set(values)) == len(values)
                and full not in complete
            ):
                complete.append(full)
    return complete


def _score(
    effect: ActionEffect, binding: Mapping[str, str], evidence: _Evidence
) -> tuple[int, int]:
    """(observed, observable) counts of the effect's expected changes and required atoms."""
    params = effect.parameters
    hits = total = 0
    for change in effect.changes:
        patterns = evidence.visible(change.atoms)
        if patterns:
            total += 1
            hits += any(evidence.matches(change.sign, p, binding, params) for p in patterns)
    for required in evidence.visible(effect.requires):
        total += 1
        hits += bool(evidence.matches("=", required, binding, params))
    return hits, total
