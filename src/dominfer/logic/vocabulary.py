"""The vocabulary shared by all tasks: the full predicate set P with classifiers, the action set A.

Types, predicates (with their classifiers) and actions (signatures only: their preconditions and
effects are learned) are registered through plugins (:mod:`dominfer.logic.registry`), dominfer's
own and the user's; :meth:`Vocabulary.default` is all of them. :class:`Vocabulary` is the
immutable value the stages pass around.
"""

from __future__ import annotations

import hashlib
import itertools
import json
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field

import numpy as np

from dominfer.errors import LogicError, UnknownNameError
from dominfer.logic.action import Action, State
from dominfer.logic.atoms import Atom, Predicate
from dominfer.logic.classifiers import BoolArray, PredicateSpec
from dominfer.logic.domain import Domain
from dominfer.logic.registry import registry
from dominfer.logic.scene import IndexArray, SceneArrays
from dominfer.logic.terms import TypeHierarchy, check_unique

_FINGERPRINT_SCHEMA = "dominfer.vocabulary/1"


@dataclass(frozen=True, eq=False)
class PredicateSeries:
    """The truth of every grounding of one predicate at every time step of a scene.

    ``values`` is (T, G): ``values[t, g]`` is the truth of ``predicate(*groundings[g])`` at step t.
    """

    predicate: Predicate
    groundings: tuple[tuple[str, ...], ...]
    values: BoolArray

    def __post_init__(self) -> None:
        if self.values.ndim != 2 or self.values.shape[1] != len(self.groundings):
            raise LogicError(
                f"values have shape {self.values.shape} for {len(self.groundings)} groundings",
                where=f"predicate {self.predicate.name}",
            )
        self.values.flags.writeable = False

    @property
    def atoms(self) -> tuple[Atom, ...]:
        """The ground atom of each grounding, in column order."""
        return tuple(Atom(self.predicate.name, g) for g in self.groundings)

    def true_at(self, t: int) -> frozenset[Atom]:
        """The atoms of this predicate that hold at time index ``t``."""
        name = self.predicate.name
        return frozenset(Atom(name, self.groundings[g]) for g in np.flatnonzero(self.values[t]))


def true_atoms(evaluation: Mapping[str, PredicateSeries], t: int) -> State:
    """The logical state at time index ``t``: every atom of ``evaluation`` that holds then."""
    return frozenset().union(*(series.true_at(t) for series in evaluation.values()))


@dataclass(frozen=True)
class Vocabulary:
    """The type hierarchy, the predicate specs (P) and the action signatures (A) of dominfer.

    Immutable and hashable; :meth:`fingerprint` identifies it across processes, so datasets can
    record which vocabulary labelled them.
    """

    types: TypeHierarchy
    specs: tuple[PredicateSpec, ...]
    actions: tuple[Action, ...]
    _specs: Mapping[str, PredicateSpec] = field(init=False, repr=False, compare=False, hash=False)
    _actions: Mapping[str, Action] = field(init=False, repr=False, compare=False, hash=False)

    def __post_init__(self) -> None:
        specs = tuple(sorted(self.specs, key=lambda s: s.name))
        actions = tuple(sorted(self.actions, key=lambda a: a.name))
        check_unique((s.name for s in specs), "predicate", "vocabulary")
        check_unique((a.name for a in actions), "action", "vocabulary")
        for param in (
            *(p for s in specs for p in s.predicate.parameters),
            *(p for a in actions for p in a.parameters),
        ):
            if param.type not in self.types:
                raise UnknownNameError("type", param.type, self.types.names)
        for a in actions:
            if a != a.signature():
                raise LogicError(
                    f"action {a.name} has preconditions or effects",
                    where="vocabulary",
                    hint="the vocabulary holds action signatures only",
                )
        object.__setattr__(self, "specs", specs)
        object.__setattr__(self, "actions", actions)
        object.__setattr__(self, "_specs", {s.name: s for s in specs})
        object.__setattr__(self, "_actions", {a.name: a for a in actions})

    @classmethod
    def default(cls) -> Vocabulary:
        """Every registered type, predicate and action (dominfer's and the loaded plugins'),
        with the classifiers' default parameters."""
        reg = registry()
        return cls(reg.types, tuple(reg.predicates.values()), tuple(reg.actions.values()))

    def plugins(self) -> tuple[tuple[str, str], ...]:
        """(name, version) of the plugins other than dominfer's own that registered a type,
        predicate or action of this vocabulary, sorted."""
        reg = registry()
        owners = {reg.plugin_of("type", t.name) for t in self.types.types}
        owners |= {reg.plugin_of("predicate", s.name) for s in self.specs}
        owners |= {reg.plugin_of("action", a.name) for a in self.actions}
        return reg.plugin_versions(owners)

    # --- lookups --------------------------------------------------------------------------------

    @property
    def predicate_names(self) -> tuple[str, ...]:
        """Names of the predicates, sorted."""
        return tuple(self._specs)

    @property
    def action_names(self) -> tuple[str, ...]:
        """Names of the actions, sorted."""
        return tuple(self._actions)

    @property
    def predicates(self) -> tuple[Predicate, ...]:
        """The predicates, sorted by name."""
        return tuple(s.predicate for s in self.specs)

    def spec(self, name: str) -> PredicateSpec:
        """The spec (predicate, classifier, parameters, description) of predicate ``name``."""
        try:
            return self._specs[name]
        except KeyError:
            raise UnknownNameError("predicate", name, self._specs) from None

    def predicate(self, name: str) -> Predicate:
        """The predicate called ``name``."""
        return self.spec(name).predicate

    def action(self, name: str) -> Action:
        """The action signature called ``name``."""
        try:
            return self._actions[name]
        except KeyError:
            raise UnknownNameError("action", name, self._actions) from None

    def domain(self, name: str = "full") -> Domain:
        """The domain of every type, predicate and action signature of the vocabulary."""
        return Domain(name, self.types, self.predicates, self.actions)

    def with_params(self, pred_name: str, **overrides: float) -> Vocabulary:
        """A vocabulary whose predicate ``pred_name`` uses the given parameter values."""
        spec = self.spec(pred_name).with_params(**overrides)
        others = (s for s in self.specs if s.name != pred_name)
        return Vocabulary(self.types, (*others, spec), self.actions)

    def fingerprint(self) -> str:
        """A sha256 hex digest of the vocabulary, equal across processes and machines.

        Covers the types, every predicate's parameters, classifier (by qualified name) and
        parameter values, every action signature, and the name and version of each plugin
        (other than dominfer's own) that registered any of them; not the descriptions.
        """
        canonical: dict[str, object] = {
            "schema": _FINGERPRINT_SCHEMA,
            "types": [[t.name, t.parent] for t in sorted(self.types.types)],
            "predicates": [
                {
                    "name": s.name,
                    "parameters": [[p.name, p.type] for p in s.predicate.parameters],
                    "classifier": s.classifier_id,
                    "params": dict(s.params),
                }
                for s in self.specs
            ],
            "actions": [
                {"name": a.name, "parameters": [[p.name, p.type] for p in a.parameters]}
                for a in self.actions
            ],
        }
        plugins = self.plugins()
        if plugins:  # dominfer's own vocabulary keeps the fingerprint it had before plugins
            canonical["plugins"] = [list(p) for p in plugins]
        text = json.dumps(canonical, sort_keys=True, separators=(",", ":"), allow_nan=False)
        return hashlib.sha256(text.encode("utf-8")).hexdigest()

    # --- evaluation -----------------------------------------------------------------------------

    def grounding_indices(self, pred_name: str, scene: SceneArrays) -> IndexArray:
        """(G, arity) object indices of :meth:`groundings`, row for row."""
        predicate = self.predicate(pred_name)
        order = sorted(range(scene.num_objects), key=lambda i: scene.names[i])
        candidates = [
            [i for i in order if self.types.is_subtype(scene.types[i], t)] for t in predicate.types
        ]
        rows = [c for c in itertools.product(*candidates) if len(set(c)) == len(c)]
        return np.array(rows, dtype=np.intp).reshape(len(rows), predicate.arity)

    def groundings(self, pred_name: str, scene: SceneArrays) -> tuple[tuple[str, ...], ...]:
        """Every tuple of distinct objects of fitting types, in lexicographic order of names.

        A zero-arity predicate has the one empty grounding.
        """
        index = self.grounding_indices(pred_name, scene)
        return tuple(tuple(scene.names[i] for i in row) for row in index)

    def evaluate(
        self, scene: SceneArrays, predicates: Iterable[str] | None = None
    ) -> dict[str, PredicateSeries]:
        """The truth of every grounding at every step, per predicate (all when ``None``)."""
        names = self.predicate_names if predicates is None else tuple(predicates)
        out: dict[str, PredicateSeries] = {}
        for name in names:
            spec = self.spec(name)
            index = self.grounding_indices(name, scene)
            groundings = tuple(tuple(scene.names[i] for i in row) for row in index)
            if len(index):
                values = spec.evaluate(scene, index)
            else:
                values = np.zeros((scene.num_steps, 0), dtype=np.bool_)
            out[name] = PredicateSeries(spec.predicate, groundings, values)
        return out
