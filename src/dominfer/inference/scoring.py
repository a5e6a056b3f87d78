"""Eq. 1 of the paper: the most likely domain set ω_top and the priority list L.

Given a score u_e ∈ [0, 1] for every predicate and action e (the estimator's belief that the task
needs e), the domain set that maximises Π_{e ∈ ω} u_e · Π_{e ∉ ω} (1 − u_e) takes exactly the
elements with u_e > 1/2: the product factorises over elements. The elements left out, by
descending score, form the priority list L that the domain search expands from.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from enum import StrEnum

from dominfer.errors import InferenceError


class Kind(StrEnum):
    """What an element of a domain set is."""

    PREDICATE = "predicate"
    ACTION = "action"


@dataclass(frozen=True, order=True)
class Element:
    """A predicate or an action of the vocabulary, as a member of a domain set ω."""

    kind: Kind
    name: str

    def __str__(self) -> str:
        return f"{self.kind.value}:{self.name}"

    @classmethod
    def parse(cls, text: str) -> Element:
        """``predicate:on`` or ``action:pick``."""
        kind, sep, name = text.partition(":")
        if sep and name and kind in ("predicate", "action"):
            return cls(Kind(kind), name)
        raise InferenceError(f"{text!r} is not 'predicate:NAME' or 'action:NAME'")


def predicate(name: str) -> Element:
    """The element of predicate ``name``."""
    return Element(Kind.PREDICATE, name)


def action(name: str) -> Element:
    """The element of action ``name``."""
    return Element(Kind.ACTION, name)


@dataclass(frozen=True)
class DomainSet:
    """A domain set ω: the predicates and actions a candidate domain keeps."""

    elements: frozenset[Element]

    def __init__(self, elements: Iterable[Element] = ()) -> None:
        object.__setattr__(self, "elements", frozenset(elements))

    @property
    def predicates(self) -> frozenset[str]:
        """Names of the predicates in ω."""
        return frozenset(e.name for e in self.elements if e.kind is Kind.PREDICATE)

    @property
    def actions(self) -> frozenset[str]:
        """Names of the actions in ω."""
        return frozenset(e.name for e in self.elements if e.kind is Kind.ACTION)

    def __len__(self) -> int:
        return len(self.elements)

    def __contains__(self, element: object) -> bool:
        return element in self.elements

    def with_(self, element: Element) -> DomainSet:
        """ω ∪ {element}."""
        return DomainSet(self.elements | {element})

    def with_all(self, predicates: Iterable[str]) -> DomainSet:
        """ω with every predicate of ``predicates`` added."""
        return DomainSet(self.elements | {Element(Kind.PREDICATE, p) for p in predicates})

    def without(self, element: Element) -> DomainSet:
        """ω ∖ {element}."""
        return DomainSet(self.elements - {element})

    def sorted(self) -> tuple[Element, ...]:
        """The elements, actions first (by kind, then name)."""
        return tuple(sorted(self.elements))

    def __str__(self) -> str:
        return "{" + ", ".join(map(str, self.sorted())) + "}"


def _checked(scores: Mapping[Element, float]) -> dict[Element, float]:
    out = {}
    for element, u in scores.items():
        if not (isinstance(u, int | float) and math.isfinite(u) and 0.0 <= u <= 1.0):
            raise InferenceError(f"score of {element} must lie in [0, 1], got {u!r}")
        out[element] = float(u)
    return out


def log_likelihood(omega: DomainSet, scores: Mapping[Element, float]) -> float:
    """log Π_{e ∈ ω} u_e · Π_{e ∉ ω} (1 − u_e) over the scored elements (−inf if a factor is 0)."""
    total = 0.0
    for element, u in _checked(scores).items():
        factor = u if element in omega else 1.0 - u
        if factor <= 0.0:
            return -math.inf
        total += math.log(factor)
    return total


def top_domain_set(scores: Mapping[Element, float]) -> DomainSet:
    """ω_top = argmax of eq. 1: every element scored above 1/2 (a tie at 1/2 stays out).

    Leaving ties out keeps ω_top the smallest of the equally likely sets, as the search prefers.
    """
    return DomainSet(e for e, u in _checked(scores).items() if u > 0.5)


def priority_list(
    scores: Mapping[Element, float],
    omega: DomainSet,
    ranks: Mapping[Element, tuple[int, float]] | None = None,
) -> tuple[Element, ...]:
    """L: the scored elements outside ω by descending score; ties by ``ranks`` (lower first, see
    :mod:`dominfer.inference.evidence`), then by kind, then name."""
    checked = _checked(scores)
    rank = ranks or {}
    rest = [e for e in checked if e not in omega]
    return tuple(sorted(rest, key=lambda e: (-checked[e], rank.get(e, (0, 0.0)), e)))
