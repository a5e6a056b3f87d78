"""Predicates invented for the vocabulary's gaps, from the demonstrations' continuous states.

:func:`invent` takes the steps no atom explains (:mod:`dominfer.inference.gaps`) and proposes,
for each action whose steps they are, a few predicates of the grammar
(:mod:`dominfer.inference.grammar`) that would explain them. Like the predicates of predicate
invention for bilevel planning (Silver, Chitnis et al., AAAI 2023) they are thresholded features
of the objects' poses and properties; unlike a learner that has only demonstrations, dominfer
then lets the domain search keep the fewest that make the domain solve the validation problems
in simulation (:mod:`dominfer.inference.search`), as it selects every other element.

**Examples.** For an action with unexplained steps, a *role* is one or two of its parameters
(``stack``'s (o, u)), or one parameter and a fixture type quantified over (``put_on_stove``'s o
and some ``stove``). At every state the demonstrations show between steps (the initial state, the
pre- and post-image of each step, the final state) every grounding of the role's types is an
example, labelled under one assumption, that the missing predicate is what the unexplained steps
make true:

- *positive* after a step of the action (every one of its steps, also those whose change the
  tracker hid), for its own arguments, and from then on until a step involves one of those
  objects again (takes it as an argument or moves it);
- *unknown* for those objects after such a step (whether it undid the predicate, nobody saw);
- *negative* everywhere else, and before each unexplained step for its arguments;
- and unknown wherever the tracker had lost one of its objects (its pose is the last one seen).

**Thresholds.** A literal bounds a feature around the positives' values; a side is bounded only
where some negative lies beyond it (by more than a resolution: ``length_resolution``, 5 mm, or
2°, or 1 % of a property's range; nearer ones cannot be told apart and count as taken in), halfway
to the nearest one and never more than a tolerance beyond the positives
(``InventConfig.length_tolerance``, 1.5 cm, about what poses are precise to: a relation that held
at rest in the demonstrations holds within that of the values seen; placed further it would
claim states no example showed). Where a signed distance to a box's boundary (how far a's centre
lies outside b's footprint or box) separates them at 0, the boundary itself is the threshold. A
property's threshold lies halfway between the values seen, the only ones the skills give it.

**Candidates and prior.** Per role, every feature's literal, and where none separates the
examples cleanly, every conjunction of two in which each literal rejects a negative the other
takes in; a candidate's *separation* is its balanced accuracy on the examples (its literals take
in every positive, so it is ½ + ½ · the share of negatives it rejects). Those separating at least
``min_separation`` are ranked: first by how many of the step's arguments they speak of (a
relation over both of ``stack``'s arguments explains why it takes them), then separation, a
bounded region before an open one (inside a footprint, an interval, rather than "farther than
35 cm from the sink"), fewest literals, most thresholds on a box's boundary, the margin to the
nearest negative (up to one tolerance), and the grammar's order (relations before an object's
own world position, which depends on the table's layout); candidates true of exactly the same
examples are one. The best of each action scores ``0.5 + 0.4 · (2 · separation − 1)`` (ω_top holds
it), the next ``alternatives − 1`` score ``0.45 · (2 · separation − 1) · 0.9^k``, below ½: they
wait in the priority list, and the search decides.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field, replace

import numpy as np
from numpy.typing import NDArray

from dominfer.errors import InferenceError
from dominfer.inference.gaps import GapKind, StepGap, moved_objects, step_ticks
from dominfer.inference.grammar import (
    BINARY_FEATURES,
    Feature,
    InventedPredicate,
    Literal,
    Unit,
    features_for,
)
from dominfer.inference.scoring import Element, predicate
from dominfer.ingest.atoms.series import AtomSeries, align, evaluate
from dominfer.ingest.atoms.trajectory import LogicalTrajectory
from dominfer.ingest.pipeline import IngestResult
from dominfer.logic.action import Action, State
from dominfer.logic.classifiers import BoolArray, PredicateSpec
from dominfer.logic.geometry import FloatArray
from dominfer.logic.scene import IndexArray, SceneArrays
from dominfer.logic.vocabulary import Vocabulary

Labels = NDArray[np.int8]
POSITIVE, NEGATIVE, UNKNOWN = 1, 0, -1
TABLE = "table"  # what height is measured from: no role quantifies over it
# the witness of a positive for a role over a fixture type: the fixture its centre is most in
_WITNESS = next(f for f in BINARY_FEATURES if f.key == "outside_box")


@dataclass(frozen=True)
class InventConfig:
    """How predicates are invented for the steps the vocabulary cannot explain."""

    # A threshold on a length lies halfway from the positives' values to the nearest negative,
    # and never more than this (m) beyond the positives: about what poses are precise to.
    length_tolerance: float = 0.015
    # The same for angles, degrees.
    angle_tolerance: float = 5.0
    # Negatives closer than this to the positives' values cannot be told from them: lengths
    # (m), angles (degrees); a property's resolution is 1 % of the range of its values.
    length_resolution: float = 0.005
    angle_resolution: float = 2.0
    # The least separation (balanced accuracy on the demonstrations' examples) of a candidate.
    min_separation: float = 0.95
    # Candidates per action with unexplained steps that enter the search (the best in ω_top).
    alternatives: int = 3
    # Literals a candidate may conjoin (1 or 2).
    max_literals: int = 2

    def __post_init__(self) -> None:
        if not (
            self.length_tolerance >= self.length_resolution > 0
            and self.angle_tolerance >= self.angle_resolution > 0
        ):
            raise InferenceError(
                "the invention's tolerances must be positive, at least the resolutions"
            )
        if not 0.5 <= self.min_separation <= 1.0:
            raise InferenceError(f"min_separation must lie in [0.5, 1], got {self.min_separation}")
        if self.alternatives < 1 or self.max_literals not in (1, 2):
            raise InferenceError("need alternatives >= 1 and max_literals 1 or 2")


@dataclass(frozen=True)
class Invention:
    """What :func:`invent` proposed: the candidates, best first per action, and their scores."""

    gaps: tuple[StepGap, ...]
    candidates: tuple[InventedPredicate, ...]
    scores: Mapping[Element, float] = field(default_factory=dict)

    def vocabulary(self, base: Vocabulary) -> Vocabulary:
        """``base`` with the candidates added: the vocabulary the search runs in."""
        return Vocabulary(base.types, (*base.specs, *self.specs()), base.actions)

    def specs(self) -> tuple[PredicateSpec, ...]:
        """The candidates' vocabulary entries."""
        return tuple(c.spec() for c in self.candidates)

    def candidate(self, name: str) -> InventedPredicate:
        """The candidate called ``name``."""
        for c in self.candidates:
            if c.name == name:
                return c
        raise InferenceError(f"no invented predicate {name!r}")


@dataclass(frozen=True)
class Role:
    """Which of an action's parameters a candidate speaks of, and the fixture type it
    quantifies over (None: none)."""

    slots: tuple[int, ...]
    over: str | None = None

    def parameters(self, action: Action) -> tuple[tuple[str, str], ...]:
        """The candidate's typed parameters, named as the action names them."""
        return tuple((action.parameters[i].name, action.parameters[i].type) for i in self.slots)


@dataclass
class _Examples:
    """One role's examples over all demonstrations: every feature's values, and which
    examples are positive (with the fixture that witnesses them) and negative."""

    values: dict[str, FloatArray]  # feature key → (N, K): every example, every witness
    positive: IndexArray  # (P,) example indices
    witness: IndexArray  # (P,) the witness column of each positive
    negative: IndexArray  # (M,) example indices


def invent(
    demos: Sequence[IngestResult],
    gaps: Sequence[StepGap],
    vocabulary: Vocabulary,
    config: InventConfig | None = None,
) -> Invention:
    """Candidate predicates that explain ``gaps`` (found in ``demos`` with ``vocabulary``),
    ranked per action, with their prior scores (see the module docstring)."""
    cfg = config or InventConfig()
    if not gaps:
        return Invention((), ())
    states = [_DemoStates.of(d) for d in demos]
    chosen: dict[str, InventedPredicate] = {}
    scores: dict[Element, float] = {}
    for name in dict.fromkeys(g.name for g in gaps if g.name):  # gaps between steps name none
        action = vocabulary.action(name)
        # every step of the action is an instance, also one whose change the tracker hid
        steps = {
            (d, k) for d, s in enumerate(states) for k, (a, _) in enumerate(s.steps) if a == name
        }
        rests = any(g.kind is GapKind.UNPLACED for g in gaps if g.name == name)
        ranked = [
            replace(c, rests=rests and vocabulary.types.is_subtype(c.parameters[0][1], "movable"))
            for c in _rank(action, steps, states, vocabulary, cfg)
        ]
        fresh = [c for c in ranked if c.name not in vocabulary.predicate_names]
        for rank, found in enumerate(fresh[: cfg.alternatives]):
            known = chosen.get(found.name)
            if known is not None:  # one predicate explains several actions
                chosen[found.name] = replace(known, explains=(*known.explains, name))
                continue
            chosen[found.name] = found
            quality = 2.0 * found.separation - 1.0
            scores[predicate(found.name)] = (
                0.5 + 0.4 * quality if rank == 0 else 0.45 * quality * 0.9 ** (rank - 1)
            )
    return Invention(tuple(gaps), tuple(chosen.values()), scores)


# --- the demonstrations' states ----------------------------------------------------------------


@dataclass(frozen=True)
class _DemoStates:
    """A demonstration at its boundaries: the scene at each state between steps, and where each
    step's pre- and post-image lie among them."""

    scene: SceneArrays  # (B steps): the initial state, every pre- and post-image, the final state
    pre: tuple[int, ...]  # per step, the boundary of its pre-image
    post: tuple[int, ...]
    involved: tuple[frozenset[str], ...]  # per step, its arguments and the objects it moved
    steps: tuple[tuple[str, tuple[str, ...]], ...]  # per step, (action name, arguments)
    fixtures: frozenset[str]  # the types of the scene's fixtures
    # per boundary, the objects the tracker had lost there (some atom about them unknown):
    # their poses are the last ones seen, and no example is made of them
    lost: tuple[frozenset[str], ...] = ()

    @classmethod
    def of(cls, demo: IngestResult) -> _DemoStates:
        ticks, scene = align(demo.log, demo.series.config)
        steps = demo.trajectory.steps
        images = [step_ticks(ticks, s) for s in steps]
        bounds = sorted({0, len(ticks) - 1, *(t for pair in images for t in pair)})
        where = {t: i for i, t in enumerate(bounds)}
        moved = moved_objects(demo)
        return cls(
            _at(scene, np.array(bounds, dtype=np.intp)),
            tuple(where[pre] for pre, _ in images),
            tuple(where[post] for _, post in images),
            tuple(frozenset(s.action.objects) | set(m) for s, m in zip(steps, moved, strict=True)),
            tuple((s.action.name, s.action.objects) for s in steps),
            frozenset(o.type for o in demo.log.scene.objects if o.fixture),
            tuple(
                frozenset(o for a in demo.series.unknown_at(t) for o in a.objects) for t in bounds
            ),
        )


def _at(scene: SceneArrays, index: IndexArray) -> SceneArrays:
    """The scene at the time steps ``index`` only."""
    return SceneArrays(
        names=scene.names,
        types=scene.types,
        sizes=scene.sizes,
        positions=scene.positions[index],
        quaternions=scene.quaternions[index],
        gripper_position=scene.gripper_position[index],
        gripper_quaternion=scene.gripper_quaternion[index],
        gripper_width=scene.gripper_width[index],
        properties={k: v[index] for k, v in scene.properties.items()},
    )


def _groundings(scene: SceneArrays, types: Sequence[str], vocabulary: Vocabulary) -> IndexArray:
    """(G, len(types)) index rows of distinct objects of the types, by name."""
    order = sorted(range(scene.num_objects), key=lambda i: scene.names[i])
    choices = [[i for i in order if vocabulary.types.is_subtype(scene.types[i], t)] for t in types]
    rows = [r for r in itertools.product(*choices) if len(set(r)) == len(r)]
    return np.array(rows, dtype=np.intp).reshape(len(rows), len(types))


def _labels(
    demo: _DemoStates, role: Role, name: str, steps: Iterable[int], rows: IndexArray
) -> Labels:
    """(B, G): which groundings ``rows`` are positive, negative or unknown at each boundary."""
    labels = np.full((demo.scene.num_steps, len(rows)), NEGATIVE, dtype=np.int8)
    column = {tuple(int(i) for i in r): g for g, r in enumerate(rows)}
    names = demo.scene.names
    for k in sorted(steps):
        action, args = demo.steps[k]
        if action != name:
            continue
        objects = tuple(args[i] for i in role.slots)
        g = column.get(tuple(names.index(o) for o in objects))
        if g is None:
            continue
        later = next(
            (j for j in range(k + 1, len(demo.steps)) if demo.involved[j] & set(objects)), None
        )
        end = demo.pre[later] if later is not None else demo.scene.num_steps - 1
        labels[demo.pre[k], g] = NEGATIVE
        labels[demo.post[k] : end + 1, g] = POSITIVE
        if later is not None:
            labels[demo.post[later] :, g] = UNKNOWN
    for b, lost in enumerate(demo.lost):
        if lost:
            labels[b, [any(names[i] in lost for i in r) for r in rows]] = UNKNOWN
    return labels


def _roles(action: Action, fixtures: Iterable[str], vocabulary: Vocabulary) -> list[Role]:
    """Every role of ``action``, in the order ties are broken: each ordered pair of its
    parameters, each movable parameter with each fixture type, each movable parameter alone
    (relations before an object's own pose, whose position depends on the table's layout)."""
    params = action.parameters
    movable = [i for i, p in enumerate(params) if vocabulary.types.is_subtype(p.type, "movable")]
    roles = [Role((i, j)) for i, j in itertools.permutations(range(len(params)), 2)]
    roles += [Role((i,), f) for i in movable for f in sorted(fixtures) if f != TABLE]
    roles += [Role((i,)) for i in movable]
    return roles


def _examples(
    role: Role,
    action: Action,
    steps: set[tuple[int, int]],
    states: Sequence[_DemoStates],
    vocabulary: Vocabulary,
    features: Sequence[Feature],
) -> _Examples | None:
    """The role's examples across the demonstrations (None: it has no positive)."""
    types = [action.parameters[i].type for i in role.slots]
    blocks: dict[str, list[FloatArray]] = {f.key: [] for f in features}
    witness_block: list[FloatArray] = []
    label_blocks: list[Labels] = []
    widest = 1
    for d, demo in enumerate(states):
        rows = _groundings(demo.scene, types, vocabulary)
        if not len(rows):
            continue
        labels = _labels(demo, role, action.name, (k for dd, k in steps if dd == d), rows)
        columns = [rows[:, i] for i in range(rows.shape[1])]
        witnesses: list[int | None] = (
            [None] if role.over is None else [int(i) for i in demo.scene.indices_of_type(role.over)]
        )
        if not witnesses:
            continue
        widest = max(widest, len(witnesses))

        for f in features:
            blocks[f.key].append(_values(f, demo.scene, columns, witnesses))
        if role.over is not None:
            witness_block.append(_values(_WITNESS, demo.scene, columns, witnesses))
        label_blocks.append(labels.ravel())
    if not label_blocks:
        return None
    labels_all = np.concatenate(label_blocks)
    positive = np.flatnonzero(labels_all == POSITIVE)
    negative = np.flatnonzero(labels_all == NEGATIVE)
    if not len(positive) or not len(negative):
        return None
    values = {k: _padded(v, widest) for k, v in blocks.items()}
    if role.over is None:
        witness = np.zeros(len(positive), dtype=np.intp)
    else:
        near_values = np.where(np.isnan(w := _padded(witness_block, widest)), np.inf, w)
        witness = near_values[positive].argmin(axis=-1)
    return _Examples(values, positive, witness, negative)


def _values(
    feature: Feature,
    scene: SceneArrays,
    columns: Sequence[IndexArray],
    witnesses: Sequence[int | None],
) -> FloatArray:
    """(B·G, K): the feature at every boundary and grounding, for every witness fixture."""
    stacked = []
    for fixture in witnesses:
        extra = [] if fixture is None else [np.full_like(columns[0], fixture)]
        with np.errstate(invalid="ignore", over="ignore"):
            stacked.append(feature.values(scene, [*columns, *extra]).ravel())
    return np.stack(stacked, axis=-1)


def _padded(blocks: Sequence[FloatArray], width: int) -> FloatArray:
    """The blocks one under the other, their witness columns padded with NaN to ``width``."""
    out = [np.pad(b, ((0, 0), (0, width - b.shape[1])), constant_values=np.nan) for b in blocks]
    return np.concatenate(out, axis=0)


# --- fitting literals ---------------------------------------------------------------------------


@dataclass(frozen=True)
class _Fit:
    literal: Literal
    admitted: BoolArray  # (M, K): the negatives (per witness) the literal takes in
    pmin: float
    pmax: float


def _tolerance(feature: Feature, cfg: InventConfig) -> float | None:
    return {
        Unit.LENGTH: cfg.length_tolerance,
        Unit.ANGLE: cfg.angle_tolerance,
        Unit.VALUE: None,
    }[feature.unit]


def _resolution(feature: Feature, values: FloatArray, cfg: InventConfig) -> float:
    if feature.unit is Unit.LENGTH:
        return cfg.length_resolution
    if feature.unit is Unit.ANGLE:
        return cfg.angle_resolution
    seen = values[np.isfinite(values)]
    return 0.01 * float(seen.max() - seen.min()) if len(seen) else 0.0


def _round(value: float, unit: Unit) -> float:
    if unit is Unit.LENGTH:
        return round(value, 4)  # 0.1 mm
    if unit is Unit.ANGLE:
        return round(value, 1)
    return float(f"{value:.3g}")


def _bound(edge: float, nearest: float, side: int, feature: Feature, tol: float | None) -> float:
    """The threshold beyond the positives' ``edge`` toward the ``nearest`` negative
    (``side`` -1 below, +1 above): a box's boundary where it lies between them, else halfway,
    at most ``tol`` beyond the edge."""
    if feature.boundary and side * edge < 0 < side * nearest:
        return 0.0
    room = abs(nearest - edge) / 2.0
    step = room if tol is None else min(room, tol)
    value = _round(edge + side * step, feature.unit)
    return min(value, edge) if side < 0 else max(value, edge)


def _fit(feature: Feature, examples: _Examples, cfg: InventConfig) -> _Fit | None:
    """The literal on ``feature`` around the positives (None: a positive lacks the feature,
    or no negative lies clearly beyond them on either side). The negatives it takes in are
    those within its bounds or within the resolution of the positives' values."""
    values = examples.values[feature.key]
    pos = values[examples.positive, examples.witness]
    if not np.isfinite(pos).all():
        return None
    neg = values[examples.negative]
    seen = neg[np.isfinite(neg)]
    pmin, pmax = float(pos.min()), float(pos.max())
    tol = _tolerance(feature, cfg)
    res = _resolution(feature, values, cfg)
    below, above = seen[seen < pmin - res], seen[seen > pmax + res]
    lo = _bound(pmin, float(below.max()), -1, feature, tol) if len(below) else None
    hi = _bound(pmax, float(above.min()), +1, feature, tol) if len(above) else None
    if lo is None and hi is None:
        return None
    literal = Literal(feature, lo, hi)
    wide_lo = pmin - res if lo is None else min(lo, pmin - res)
    wide_hi = pmax + res if hi is None else max(hi, pmax + res)
    admitted = literal.holds(
        neg, wide_lo if lo is not None else None, wide_hi if hi is not None else None
    )
    return _Fit(literal, admitted, pmin, pmax)


def _margin(fits: Sequence[_Fit], examples: _Examples, cfg: InventConfig) -> float:
    """How far the nearest negative that the other literals take in lies from each literal's
    positives, in tolerances (a property: in its range); the least over the literals, at most
    1: a negative more than a tolerance away is as far as any."""
    out = 1.0
    for i, fit in enumerate(fits):
        others = np.ones_like(fit.admitted)
        for j, other in enumerate(fits):
            if j != i:
                others &= other.admitted
        feature = fit.literal.feature
        values = examples.values[feature.key][examples.negative][others]
        values = values[np.isfinite(values)]
        gaps = [fit.pmin - values[values < fit.pmin], values[values > fit.pmax] - fit.pmax]
        nearest = min((float(g.min()) for g in gaps if len(g)), default=math.inf)
        scale = _tolerance(feature, cfg)
        if scale is None:
            every = examples.values[feature.key]
            every = every[np.isfinite(every)]
            scale = float(every.max() - every.min()) or 1.0
        out = min(out, nearest / scale)
    return out


def _rank(
    action: Action,
    steps: set[tuple[int, int]],
    states: Sequence[_DemoStates],
    vocabulary: Vocabulary,
    cfg: InventConfig,
) -> list[InventedPredicate]:
    """The candidates for ``action``'s unexplained ``steps``, best first, one per pattern."""
    fixtures = frozenset().union(*(s.fixtures for s in states)) if states else frozenset()
    properties = sorted({p for s in states for p in s.scene.properties})
    found: list[tuple[tuple[object, ...], InventedPredicate, bytes]] = []
    for order, role in enumerate(_roles(action, fixtures, vocabulary)):
        arity = len(role.slots) + (role.over is not None)
        features = features_for(arity, properties if arity == 1 else ())
        examples = _examples(role, action, steps, states, vocabulary, features)
        if examples is None:
            continue
        fits = [f for f in (_fit(feature, examples, cfg) for feature in features) if f]
        options: list[tuple[_Fit, ...]] = [(f,) for f in fits]
        clean = any(not f.admitted.any() for f in fits)
        if not clean and cfg.max_literals >= 2:
            options += list(itertools.combinations(fits, 2))
        coverage = len(role.slots)  # of the step's arguments it speaks of
        for rank, option in enumerate(options):
            admitted = np.logical_and.reduce([f.admitted for f in option]).any(axis=-1)
            separation = 0.5 + 0.5 * (1.0 - float(admitted.mean()))
            if separation < cfg.min_separation:
                continue
            if len(option) > 1 and any(
                not (admitted < f.admitted.any(axis=-1)).any() for f in option
            ):
                continue  # a literal of the pair adds nothing
            margin = _margin(option, examples, cfg)
            candidate = InventedPredicate(
                role.parameters(action),
                tuple(f.literal for f in option),
                role.over,
                (action.name,),
                separation,
                margin,
            )
            pattern = _pattern(option, examples)
            bounded = any(_bounded(f.literal) for f in option)
            boundaries = sum(_on_boundary(f.literal) for f in option)
            key = (
                -coverage,
                -separation,
                not bounded,
                len(option),
                -boundaries,
                -round(margin, 3),
                order,
                rank,
            )
            found.append((key, candidate, bytes([order]) + pattern))
    found.sort(key=lambda item: item[0])
    out: list[InventedPredicate] = []
    seen: set[bytes] = set()
    names: set[str] = set()
    for _, candidate, pattern in found:
        if pattern in seen:
            continue
        seen.add(pattern)
        if candidate.name in names:
            candidate = replace(candidate, name=f"{candidate.name}_{len(out) + 1}")
        names.add(candidate.name)
        out.append(candidate)
    return out


def _bounded(literal: Literal) -> bool:
    """Whether what the literal holds of is bounded: an interval, or the inside of a box's
    boundary (``outside_fp <= 0``), not the open rest of the space beyond a threshold."""
    if literal.lo is not None and literal.hi is not None:
        return True
    return literal.feature.boundary and literal.hi is not None


def _on_boundary(literal: Literal) -> bool:
    """Whether the literal's threshold is a box's boundary itself (``outside_box <= 0``)."""
    return literal.feature.boundary and literal.lo is None and literal.hi == 0.0


def _pattern(option: Sequence[_Fit], examples: _Examples) -> bytes:
    """Which examples (all of them, unknown ones included) the candidate holds of."""
    truth: BoolArray | None = None
    for fit in option:
        lit = fit.literal
        holds = lit.holds(examples.values[lit.feature.key], lit.lo, lit.hi)
        truth = holds if truth is None else truth & holds
    if truth is None:
        raise InferenceError("a candidate without literals")
    return np.packbits(truth.any(axis=-1)).tobytes()


# --- the demonstrations with invented atoms ----------------------------------------------------


def with_predicates(
    demo: IngestResult, specs: Sequence[PredicateSpec], vocabulary: Vocabulary
) -> IngestResult:
    """``demo`` with the atoms of ``specs`` (invented predicates over ``vocabulary``'s types)
    evaluated on its log and added to its series and to every state of its trajectory; the
    steps stay as they were."""
    if not specs:
        return demo
    extra = Vocabulary(vocabulary.types, tuple(specs), ())  # the rest is evaluated already
    added = evaluate(demo.log, extra, demo.series.config)
    series = _merged(demo.series, added)
    trajectory = demo.trajectory
    steps = []
    for s in trajectory.steps:
        before, after = added.index_before(s.start_ns), added.index_from(s.end_ns)
        steps.append(
            replace(
                s,
                pre=s.pre | added.state_at(before),
                post=s.post | added.state_at(after),
                pre_unknown=s.pre_unknown | added.unknown_at(before),
                post_unknown=s.post_unknown | added.unknown_at(after),
            )
        )
    merged = LogicalTrajectory(
        trajectory.source,
        tuple(steps),
        trajectory.initial_state | added.state_at(0),
        trajectory.final_state | added.state_at(-1),
    )
    return IngestResult(demo.log, series, merged)


def _merged(first: AtomSeries, second: AtomSeries) -> AtomSeries:
    """The atoms of both series (on the same clock), sorted, their unknowns with them."""
    atoms = (*first.atoms, *second.atoms)
    order = sorted(range(len(atoms)), key=atoms.__getitem__)
    values = np.concatenate([first.values, second.values], axis=1)[:, order]
    unknown = np.concatenate([first.unknowns, second.unknowns], axis=1)[:, order]
    return AtomSeries(
        first.source, first.ticks, tuple(atoms[i] for i in order), values, first.config, unknown
    )


def scene_atoms(scene: SceneArrays, vocabulary: Vocabulary, names: Iterable[str]) -> State:
    """The atoms of predicates ``names`` of ``vocabulary`` true at the scene's first step."""
    evaluation = vocabulary.evaluate(scene, tuple(names))
    return frozenset().union(*(series.true_at(0) for series in evaluation.values()))


__all__ = [
    "InventConfig",
    "Invention",
    "Role",
    "invent",
    "scene_atoms",
    "with_predicates",
]
