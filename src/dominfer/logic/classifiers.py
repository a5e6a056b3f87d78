"""The predicate classifiers of the vocabulary and their explicit registry.

A classifier decides a predicate from continuous state, never from a label. It is vectorized: it
takes a :class:`SceneArrays` with T steps and N objects, an index array ``args`` of shape
(G, arity) into the N objects (one row per grounding), and its keyword parameters, and returns a
(T, G) bool array, with no Python loop over time.

Predicates are registered with their classifiers through a plugin
(:meth:`dominfer.logic.registry.Plugin.predicate`); the built-in ones live in
:mod:`dominfer.logic.classifiers_geometric` and :mod:`dominfer.logic.classifiers_physical`.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from math import isfinite
from types import MappingProxyType
from typing import TypeVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dominfer.errors import LogicError, UnknownNameError
from dominfer.logic.atoms import Predicate
from dominfer.logic.scene import SceneArrays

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
