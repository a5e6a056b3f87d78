"""The predicate classifiers of the vocabulary and their explicit registry.

A classifier decides a predicate from continuous state, never from a label. It is vectorized: it
takes a :class:`SceneArrays` with T steps and N objects, an index array ``args`` of shape
(G, arity) into the N objects (one row per grounding), and its keyword parameters, and returns a
(T, G) bool array, with no Python loop over time.

The built-in classifiers live in :mod:`dominfer.logic.classifiers_geometric` and
:mod:`dominfer.logic.classifiers_physical`; :mod:`dominfer.logic.vocabulary` imports both, which
fills :data:`PREDICATE_REGISTRY`.
"""

from __future__ import annotations

import inspect
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from math import isfinite
from types import MappingProxyType
from typing import TypeVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dominfer.errors import LogicError, UnknownNameError
from dominfer.logic.atoms import Predicate
from dominfer.logic.scene import OBJECT_TYPES, SceneArrays
from dominfer.logic.terms import Parameter

BoolArray = NDArray[np.bool_]
Classifier = Callable[..., BoolArray]
"""``classifier(scene, args, **params) -> (T, G) bool``."""

_F = TypeVar("_F", bound=Classifier)


@dataclass(frozen=True)
class PredicateSpec:
    """A predicate of the vocabulary: its symbol, classifier, parameter values and description."""

    predicate: Predicate
    classifier: Classifier
    params: Mapping[str, float] = field(default_factory=dict, hash=False)
    description: str = ""

    def __post_init__(self) -> None:
        clean: dict[str, float] = {}
        for key in sorted(self.params):
            value = self.params[key]
            if isinstance(value, bool) or not isinstance(value, int | float) or not isfinite(value):
                raise LogicError(
                    f"parameter {key}={value!r} is not a finite number",
                    where=f"predicate {self.predicate.name}",
                )
            clean[key] = float(value)
        object.__setattr__(self, "params", MappingProxyType(clean))

    @property
    def name(self) -> str:
        """The predicate's name."""
        return self.predicate.name

    @property
    def classifier_id(self) -> str:
        """The classifier's qualified name, ``module.function``."""
        return f"{self.classifier.__module__}.{self.classifier.__qualname__}"

    def with_params(self, **overrides: float) -> PredicateSpec:
        """The same spec with some parameter values replaced; unknown names are an error."""
        for key in overrides:
            if key not in self.params:
                raise UnknownNameError(f"{self.name} parameter", key, self.params)
        return PredicateSpec(
            self.predicate, self.classifier, {**self.params, **overrides}, self.description
        )

    def evaluate(self, scene: SceneArrays, args: ArrayLike) -> BoolArray:
        """The (T, G) truth values of the groundings ``args`` (G, arity) of object indices."""
        where = f"predicate {self.name}"
        index = np.asarray(args, dtype=np.intp)
        if index.ndim != 2 or index.shape[1] != self.predicate.arity:
            raise LogicError(
                f"groundings have shape {index.shape}, expected (G, {self.predicate.arity})",
                where=where,
            )
        if index.size and (index.min() < 0 or index.max() >= scene.num_objects):
            raise LogicError(f"grounding indices must lie in [0, {scene.num_objects})", where=where)
        values = np.asarray(self.classifier(scene, index, **self.params))
        if values.shape != (scene.num_steps, len(index)) or values.dtype != np.bool_:
            raise LogicError(
                f"classifier {self.classifier_id} returned {values.dtype} {values.shape}, "
                f"expected bool {(scene.num_steps, len(index))}",
                where=where,
            )
        return values


PREDICATE_REGISTRY: dict[str, PredicateSpec] = {}
"""Every registered predicate by name; the classifier modules fill it when they are imported."""


def register_predicate(
    name: str, *, parameters: Sequence[tuple[str, str]], **params: float
) -> Callable[[_F], _F]:
    """Register the decorated function as the classifier of predicate ``name``.

    ``parameters`` are the predicate's typed parameters ``(name, type)``; ``params`` are the
    classifier's keyword-only parameters with their default values. The first line of the
    function's docstring becomes the predicate's description.
    """

    def decorate(fn: _F) -> _F:
        if name in PREDICATE_REGISTRY:
            raise LogicError(f"predicate {name!r} is registered twice")
        predicate = Predicate(name, tuple(Parameter(p, t) for p, t in parameters))
        for t in predicate.types:
            if t not in OBJECT_TYPES:
                raise UnknownNameError("type", t, OBJECT_TYPES.names)
        keywords = sorted(
            p.name
            for p in inspect.signature(fn).parameters.values()
            if p.kind is inspect.Parameter.KEYWORD_ONLY
        )
        if keywords != sorted(params):
            raise LogicError(
                f"classifier {fn.__qualname__} takes keyword parameters {keywords}, "
                f"but is registered with {sorted(params)}",
                where=f"predicate {name}",
            )
        doc = inspect.getdoc(fn)
        if not doc:
            raise LogicError(f"classifier {fn.__qualname__} has no docstring")
        PREDICATE_REGISTRY[name] = PredicateSpec(predicate, fn, params, doc.splitlines()[0])
        return fn

    return decorate
