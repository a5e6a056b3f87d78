"""The grammar of invented predicates: features of the continuous state, threshold literals on
them, and the predicates they make, with classifiers of the vocabulary's own vectorized kind.

A **feature** maps the scene and one or two objects to a number at every time step: a length
(relative position along a world axis or an axis of the second object's frame, distance between
centres, the gap between a's bottom and b's top, how far a's centre lies outside b's footprint or
box, how far a's box sticks out of b's, a's height above the table), an angle (tilt from upright)
or a property's value (temperature, dirt…), or the gripper's relation to a (its distance, the
slack of its fingers). Each is a small module-level function of :class:`SceneArrays` arrays
only, so that a plugin file written for an invented predicate copies it verbatim
(:mod:`dominfer.inference.invented_plugin`) and computes exactly what the search tested.

A **literal** bounds one feature, ``lo <= f <= hi`` (either side may be open); an
:class:`InventedPredicate` is the conjunction of one or two literals over its arguments, or,
with ``over`` a fixture type, a unary predicate that holds when the conjunction holds between its
argument and *some* fixture of that type (``∃ f : stove · gap(a, f) …``). Its
:meth:`~InventedPredicate.spec` is a :class:`~dominfer.logic.classifiers.PredicateSpec` like any
other: ``fn(scene, args, **thresholds) -> (T, G) bool``, the thresholds as its parameters.

Names are read off the literals, lengths in centimetres (``p`` the point, ``m`` minus):
``gap_m1p4_to_1p6cm_and_outside_fp_le_0cm`` is "o's bottom from -1.4 to 1.6 cm above u's top
and o's centre over u's footprint"; ``stove_outside_fp_le_0cm`` "o's centre over some stove's
footprint"; ``temperature_ge_60`` "o's temperature at least 60".
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from enum import StrEnum
from typing import Any

import numpy as np

from dominfer.errors import InferenceError
from dominfer.logic.atoms import Predicate
from dominfer.logic.classifiers import BoolArray, PredicateSpec
from dominfer.logic.geometry import FloatArray
from dominfer.logic.scene import IndexArray, SceneArrays
from dominfer.logic.terms import Parameter

# --- features: what a literal thresholds (self-contained: plugin files copy them) ---------------


def height(scene: SceneArrays, a: IndexArray) -> FloatArray:
    """(T, G): how far a's bottom is above the top of the highest table, m."""
    tables = scene.indices_of_type("table")
    top = scene.tops[:, tables].max(axis=1, keepdims=True) if len(tables) else 0.0
    values: FloatArray = scene.bottoms[:, a] - top
    return values


def position(scene: SceneArrays, a: IndexArray, axis: int) -> FloatArray:
    """(T, G): a's centre along a world axis (0 x, 1 y), m."""
    values: FloatArray = scene.positions[:, a, axis]
    return values


def tilt(scene: SceneArrays, a: IndexArray) -> FloatArray:
    """(T, G): the angle between a's own z axis and world z, degrees."""
    cosine = np.clip(scene.rotations[:, a, 2, 2], -1.0, 1.0)
    values: FloatArray = np.degrees(np.arccos(cosine))
    return values


def gripper_distance(scene: SceneArrays, a: IndexArray) -> FloatArray:
    """(T, G): the distance from a's centre to the gripper's tool centre point, m."""
    offset = scene.positions[:, a] - scene.gripper_position[:, np.newaxis]
    values: FloatArray = np.linalg.norm(offset, axis=-1)
    return values


def finger_slack(scene: SceneArrays, a: IndexArray) -> FloatArray:
    """(T, G): the gripper's finger gap less a's smaller horizontal box side, m."""
    side = scene.sizes[a, :2].min(axis=-1)
    values: FloatArray = scene.gripper_width[:, np.newaxis] - side[np.newaxis, :]
    return values


def property_value(scene: SceneArrays, a: IndexArray, name: str) -> FloatArray:
    """(T, G): a's value of a property (NaN where a has none)."""
    values: FloatArray = scene.property(name)[:, a]
    return values


def offset(scene: SceneArrays, a: IndexArray, b: IndexArray, axis: int) -> FloatArray:
    """(T, G): a's centre less b's along a world axis (0 x, 1 y, 2 z), m."""
    values: FloatArray = scene.positions[:, a, axis] - scene.positions[:, b, axis]
    return values


def local_offset(scene: SceneArrays, a: IndexArray, b: IndexArray, axis: int) -> FloatArray:
    """(T, G): a's centre less b's along an axis of b's own frame (0 x, 1 y, 2 z), m."""
    delta = scene.positions[:, a] - scene.positions[:, b]
    values: FloatArray = np.einsum("tgi,tgi->tg", scene.rotations[:, b][..., axis], delta)
    return values


def distance(scene: SceneArrays, a: IndexArray, b: IndexArray) -> FloatArray:
    """(T, G): the distance between a's centre and b's, m."""
    delta = scene.positions[:, a] - scene.positions[:, b]
    values: FloatArray = np.linalg.norm(delta, axis=-1)
    return values


def xy_distance(scene: SceneArrays, a: IndexArray, b: IndexArray) -> FloatArray:
    """(T, G): the horizontal distance between a's centre and b's, m."""
    delta = scene.positions[:, a, :2] - scene.positions[:, b, :2]
    values: FloatArray = np.linalg.norm(delta, axis=-1)
    return values


def gap(scene: SceneArrays, a: IndexArray, b: IndexArray) -> FloatArray:
    """(T, G): how far a's bottom is above b's top (negative: below it), m."""
    values: FloatArray = scene.bottoms[:, a] - scene.tops[:, b]
    return values


def outside_footprint(scene: SceneArrays, a: IndexArray, b: IndexArray) -> FloatArray:
    """(T, G): how far a's centre lies outside b's footprint (negative: inside it), m."""
    delta = np.abs(scene.positions[:, a, :2] - scene.positions[:, b, :2])
    values: FloatArray = (delta - scene.half_extents[:, b, :2]).max(axis=-1)
    return values


def outside_box(scene: SceneArrays, a: IndexArray, b: IndexArray) -> FloatArray:
    """(T, G): how far a's centre lies outside b's box (negative: inside it), m."""
    delta = np.abs(scene.positions[:, a] - scene.positions[:, b])
    values: FloatArray = (delta - scene.half_extents[:, b]).max(axis=-1)
    return values


def box_overhang(scene: SceneArrays, a: IndexArray, b: IndexArray) -> FloatArray:
    """(T, G): how far a's box sticks out of b's box (negative: a's box lies inside b's), m."""
    delta = np.abs(scene.positions[:, a] - scene.positions[:, b])
    reach = delta + scene.half_extents[:, a] - scene.half_extents[:, b]
    values: FloatArray = reach.max(axis=-1)
    return values


class Unit(StrEnum):
    """What a feature measures, which says how far a threshold may lie from the values seen."""

    LENGTH = "m"
    ANGLE = "deg"
    VALUE = "value"  # a property: only the values the skills give it occur


@dataclass(frozen=True)
class Feature:
    """One feature of the grammar: a function of the scene and ``arity`` objects (and ``extra``
    constant arguments: an axis, a property's name), what it measures, and words for it."""

    key: str  # short, in names and parameter names: "gap", "dz", "temperature"
    arity: int
    function: Callable[..., FloatArray] = field(compare=False)
    extra: tuple[int | str, ...]
    unit: Unit
    phrase: str  # "{a}'s bottom above {b}'s top": what the number is, in words
    # A signed distance to a box's boundary (negative inside): where 0 separates what the
    # demonstrations showed, the threshold is the boundary itself. ``inside`` says, in words,
    # where the feature is at most 0.
    boundary: bool = False
    inside: str = ""

    def values(self, scene: SceneArrays, objects: Sequence[IndexArray]) -> FloatArray:
        """(T, G) of the feature over the objects' index columns (``arity`` of them)."""
        return self.function(scene, *objects, *self.extra)

    @property
    def call(self) -> str:
        """How a plugin file calls it: ``gap(scene, a, b)``, ``offset(scene, a, b, 2)``."""
        names = ("a", "b")[: self.arity]
        extra = [f'"{e}"' if isinstance(e, str) else str(e) for e in self.extra]
        return f"{self.function.__name__}({', '.join(['scene', *names, *extra])})"


_AXES = "xyz"

UNARY_FEATURES: tuple[Feature, ...] = (
    Feature("height", 1, height, (), Unit.LENGTH, "{a}'s bottom above the table"),
    Feature("tilt", 1, tilt, (), Unit.ANGLE, "{a}'s tilt from upright"),
    Feature("grip_dist", 1, gripper_distance, (), Unit.LENGTH, "the gripper's distance to {a}"),
    Feature("finger_slack", 1, finger_slack, (), Unit.LENGTH, "the finger gap beyond {a}'s width"),
    *(
        Feature(f"pos_{_AXES[k]}", 1, position, (k,), Unit.LENGTH, f"{{a}}'s world {_AXES[k]}")
        for k in range(2)
    ),
)
"""Unary features over poses and the gripper, simplest first (properties come per scene)."""

BINARY_FEATURES: tuple[Feature, ...] = (
    Feature("gap", 2, gap, (), Unit.LENGTH, "{a}'s bottom above {b}'s top"),
    Feature(
        "outside_fp",
        2,
        outside_footprint,
        (),
        Unit.LENGTH,
        "{a}'s centre outside {b}'s footprint",
        True,
        "{a}'s centre over {b}'s footprint",
    ),
    Feature(
        "outside_box",
        2,
        outside_box,
        (),
        Unit.LENGTH,
        "{a}'s centre outside {b}'s box",
        True,
        "{a}'s centre inside {b}'s box",
    ),
    Feature(
        "overhang",
        2,
        box_overhang,
        (),
        Unit.LENGTH,
        "{a}'s box sticking out of {b}'s",
        True,
        "{a}'s box inside {b}'s",
    ),
    *(
        Feature(f"d{_AXES[k]}", 2, offset, (k,), Unit.LENGTH, f"{{a}}'s {_AXES[k]} less {{b}}'s")
        for k in range(3)
    ),
    *(
        Feature(
            f"local_{_AXES[k]}",
            2,
            local_offset,
            (k,),
            Unit.LENGTH,
            f"{{a}}'s offset along {{b}}'s own {_AXES[k]} axis",
        )
        for k in range(3)
    ),
    Feature("dist", 2, distance, (), Unit.LENGTH, "the distance between {a}'s and {b}'s centres"),
    Feature("xy_dist", 2, xy_distance, (), Unit.LENGTH, "the horizontal distance from {a} to {b}"),
)
"""Binary features of a relative to b, simplest first."""


def property_feature(name: str) -> Feature:
    """The unary feature of a property's value."""
    return Feature(name, 1, property_value, (name,), Unit.VALUE, f"{{a}}'s {name}")


# --- literals and predicates -------------------------------------------------------------------


@dataclass(frozen=True)
class Literal:
    """``lo <= feature <= hi``; a side that is None is open."""

    feature: Feature
    lo: float | None
    hi: float | None

    def __post_init__(self) -> None:
        for bound in (self.lo, self.hi):
            if bound is not None and not math.isfinite(bound):
                raise InferenceError(f"literal on {self.feature.key}: bound {bound} is not finite")
        if self.lo is None and self.hi is None:
            raise InferenceError(f"literal on {self.feature.key} bounds nothing")
        if self.lo is not None and self.hi is not None and self.lo > self.hi:
            raise InferenceError(f"literal on {self.feature.key}: {self.lo} > {self.hi}")

    def holds(self, values: FloatArray, lo: float | None, hi: float | None) -> BoolArray:
        """Where ``values`` lie within ``[lo, hi]`` (NaN never does), compared as a plugin file
        compares them (``(v >= lo) & (v <= hi)``)."""
        if lo is None and hi is None:
            raise InferenceError(f"literal on {self.feature.key} bounds nothing")
        with np.errstate(invalid="ignore"):
            above = values >= lo if lo is not None else None
            below = values <= hi if hi is not None else None
        if above is None:
            return np.asarray(below, dtype=np.bool_)
        if below is None:
            return np.asarray(above, dtype=np.bool_)
        return np.asarray(above & below, dtype=np.bool_)

    @property
    def parameter_names(self) -> tuple[str, ...]:
        """The classifier parameters of its finite bounds: ``gap_min``, ``gap_max``."""
        key = self.feature.key
        return tuple(
            name
            for name, bound in ((f"{key}_min", self.lo), (f"{key}_max", self.hi))
            if bound is not None
        )

    def name(self) -> str:
        """``gap_m1p5_to_1p5cm``, ``temperature_ge_60``, ``tilt_le_5deg``."""
        key, unit = self.feature.key, self.feature.unit
        lo, hi = (_number(v, unit) for v in (self.lo, self.hi))
        suffix = {Unit.LENGTH: "cm", Unit.ANGLE: "deg", Unit.VALUE: ""}[unit]
        if self.lo is None:
            return f"{key}_le_{hi}{suffix}"
        if self.hi is None:
            return f"{key}_ge_{lo}{suffix}"
        return f"{key}_{lo}_to_{hi}{suffix}"

    def words(self) -> str:
        """``a's bottom above b's top from -1.5 to 1.5 cm``."""
        unit = self.feature.unit
        lo, hi = (_shown(v, unit) for v in (self.lo, self.hi))
        if self.feature.boundary and self.lo is None and self.hi is not None:
            inside = self.feature.inside
            if self.hi == 0.0:
                return inside
            if self.hi < 0.0:
                return f"{inside}, at least {_shown(-self.hi, unit)} from its edge"
            return f"{inside} or within {hi} of it"
        if self.lo is None:
            return f"{self.feature.phrase} at most {hi}"
        if self.hi is None:
            return f"{self.feature.phrase} at least {lo}"
        return f"{self.feature.phrase} from {lo} to {hi}"


def _number(value: float | None, unit: Unit) -> str:
    """A bound as it reads in a name: cm for lengths, ``p`` for the point, ``m`` for minus."""
    if value is None:
        return ""
    shown = value * 100.0 if unit is Unit.LENGTH else value
    text = f"{shown:.1f}" if abs(shown) < 100 else f"{shown:.0f}"
    text = text.rstrip("0").rstrip(".") if "." in text else text
    text = "0" if text in ("-0", "") else text
    return text.replace("-", "m").replace(".", "p")


def _shown(value: float | None, unit: Unit) -> str:
    if value is None:
        return ""
    if unit is Unit.LENGTH:
        return f"{value * 100:.1f} cm"
    if unit is Unit.ANGLE:
        return f"{value:.1f}°"
    return f"{value:.3g}"


@dataclass(frozen=True)
class InventedPredicate:
    """A predicate the vocabulary lacked, made of the grammar: one or two literals over its
    arguments (``parameters``: (name, type) pairs), or, with ``over`` a fixture type, a unary
    predicate whose literals hold between its argument and some fixture of that type.

    ``explains`` names the actions whose unexplained steps it explains, ``separation`` how
    cleanly it separates their before and after states in the demonstrations (balanced
    accuracy, 1 when it never errs), ``margin`` how far the nearest wrong value lies from its
    thresholds, in units of the length tolerance (or of a property's range).
    """

    parameters: tuple[tuple[str, str], ...]
    literals: tuple[Literal, ...]
    over: str | None = None
    explains: tuple[str, ...] = ()
    separation: float = 1.0
    margin: float = 0.0
    name: str = ""  # empty: read off the literals (see the module docstring)
    # It says where its first argument rests (it explains steps that left an object resting
    # nowhere the vocabulary could say): a plugin registers it ``rests_on``.
    rests: bool = False

    def __post_init__(self) -> None:
        if not self.literals:
            raise InferenceError("an invented predicate needs a literal")
        arity = len(self.parameters) + (self.over is not None)
        for literal in self.literals:
            if literal.feature.arity != arity:
                raise InferenceError(
                    f"feature {literal.feature.key} takes {literal.feature.arity} objects, the "
                    f"predicate gives it {arity}"
                )
        keys = [lit.feature.key for lit in self.literals]
        if len(set(keys)) != len(keys):
            raise InferenceError(f"an invented predicate bounds a feature twice: {keys}")
        if not self.name:
            prefix = f"{self.over}_" if self.over else ""
            name = prefix + "_and_".join(lit.name() for lit in self.literals)
            object.__setattr__(self, "name", name)
        self.predicate()  # a valid PDDL name and typed parameters

    def predicate(self) -> Predicate:
        """The predicate symbol."""
        return Predicate(self.name, tuple(Parameter(n, t) for n, t in self.parameters))

    @property
    def params(self) -> dict[str, float]:
        """The classifier's parameters: every finite bound, by name."""
        out: dict[str, float] = {}
        for literal in self.literals:
            key = literal.feature.key
            if literal.lo is not None:
                out[f"{key}_min"] = literal.lo
            if literal.hi is not None:
                out[f"{key}_max"] = literal.hi
        return out

    def description(self) -> str:
        """What it says, in one line."""
        names = [n for n, _ in self.parameters]
        a = names[0]
        b = f"some {self.over}" if self.over is not None else (names[1] if len(names) > 1 else "")
        words = " and ".join(lit.words().format(a=a, b=b) for lit in self.literals)
        explained = f" (invented: explains {', '.join(self.explains)})" if self.explains else ""
        return words + explained

    def classify(self, scene: SceneArrays, args: IndexArray, **params: float) -> BoolArray:
        """The classifier: (T, G) truth of the groundings ``args`` with the given thresholds."""
        columns = [np.asarray(args[:, i], dtype=np.intp) for i in range(args.shape[1])]
        if self.over is None:
            return self._holds(scene, columns, params)
        out = np.zeros((scene.num_steps, len(args)), dtype=np.bool_)
        for fixture in scene.indices_of_type(self.over):
            out |= self._holds(scene, [*columns, np.full_like(columns[0], fixture)], params)
        return out

    def _holds(
        self, scene: SceneArrays, columns: Sequence[IndexArray], params: Mapping[str, float]
    ) -> BoolArray:
        out = np.ones((scene.num_steps, len(columns[0])), dtype=np.bool_)
        for literal in self.literals:
            key = literal.feature.key
            with np.errstate(invalid="ignore", over="ignore"):
                values = literal.feature.values(scene, columns)
            out &= literal.holds(
                values,
                params.get(f"{key}_min") if literal.lo is not None else None,
                params.get(f"{key}_max") if literal.hi is not None else None,
            )
        return out

    def spec(self) -> PredicateSpec:
        """The vocabulary entry: predicate, classifier, thresholds and description."""
        return PredicateSpec(self.predicate(), _Classifier(self), self.params, self.description())

    def to_value(self) -> dict[str, Any]:
        """The predicate as a JSON value (for reports)."""
        return {
            "name": self.name,
            "parameters": [list(p) for p in self.parameters],
            "over": self.over,
            "literals": [
                {"feature": lit.feature.key, "min": lit.lo, "max": lit.hi} for lit in self.literals
            ],
            "description": self.description(),
            "explains": list(self.explains),
            "separation": round(self.separation, 6),
            "margin": round(self.margin, 6),
            "rests": self.rests,
        }


class _Classifier:
    """An invented predicate's classifier as a plain callable with the qualified name the
    vocabulary's fingerprint reads (``dominfer.inference.grammar.invented.NAME``)."""

    __module__ = __name__

    def __init__(self, predicate: InventedPredicate) -> None:
        self.predicate = predicate
        self.__qualname__ = f"invented.{predicate.name}"
        self.__name__ = predicate.name

    def __call__(self, scene: SceneArrays, args: IndexArray, **params: float) -> BoolArray:
        return self.predicate.classify(scene, args, **params)


def features_for(arity: int, properties: Sequence[str] = ()) -> tuple[Feature, ...]:
    """The grammar's features of ``arity`` objects; unary ones include the given properties."""
    if arity == 1:
        return (*(property_feature(p) for p in properties), *UNARY_FEATURES)
    if arity == 2:
        return BINARY_FEATURES
    raise InferenceError(f"the grammar has no features of {arity} objects")


__all__ = [
    "BINARY_FEATURES",
    "UNARY_FEATURES",
    "Feature",
    "InventedPredicate",
    "Literal",
    "Unit",
    "features_for",
    "property_feature",
]
