"""The typical effects of the vocabulary's actions, and naming a change by them.

Segmentation (:mod:`dominfer.ingest.segment.segmentation`) finds when something happens; this module
says what: every action registered with a typical effect (:mod:`dominfer.logic.effects`, given to
:meth:`dominfer.logic.registry.Plugin.action`) says the changes it makes (``+holding(o)``,
``-on_table(o)``, …), which of them are key (must be seen for the action to be named), the
predicate whose switch marks the moment it happens, and the context atoms that hold before it.
:func:`name_change` matches the change between a pre-image and a post-image against it: for
each action whose key changes are all observed, with arguments of fitting types, the confidence
is the fraction of its expected changes (and required context atoms) observed. The best action
wins: highest confidence, then most changes explained, then the most arguments (the more
specific explanation), then registry order.
"""

from __future__ import annotations

import itertools
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Literal

from dominfer.logic.action import GroundAction, State
from dominfer.logic.atoms import Atom, LiftedAtom
from dominfer.logic.effects import ActionEffect
from dominfer.logic.registry import registry
from dominfer.logic.vocabulary import Vocabulary

GRIPPER_PREDICATES = frozenset({"holding", "hand_empty"})
"""Predicates that only a tracked gripper (or a hand seen carrying an object) makes observable."""

HOLDING = "holding"


def support_predicates() -> frozenset[str]:
    """Predicates saying that their first argument rests on or in something: those registered
    with ``rests_on`` (dominfer's ``on``, ``on_table``, ``in_region``, ``in_sink``, ``on_stove``,
    ``in_bin``, and the plugins'). (``on_peg`` is not one: a disk lifted up a peg's stick is still
    threaded on it.)"""
    return frozenset(registry().rests_on)


def effects() -> Mapping[str, ActionEffect]:
    """The typical effect of every action segmentation can name, in order of priority (the
    order the actions were registered in)."""
    return registry().effects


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
