from __future__ import annotations

import itertools
import math

import pytest

from dominfer.errors import InferenceError
from dominfer.inference.scoring import (
    DomainSet,
    Element,
    action,
    log_likelihood,
    predicate,
    priority_list,
    top_domain_set,
)

SCORES = {
    predicate("on"): 0.9,
    predicate("clear"): 0.7,
    predicate("near"): 0.2,
    predicate("upright"): 0.5,
    action("stack"): 0.8,
    action("push"): 0.4,
    action("rotate"): 0.4,
}


def test_top_domain_set_maximises_eq_1() -> None:
    omega = top_domain_set(SCORES)
    assert omega.predicates == {"on", "clear"}
    assert omega.actions == {"stack"}
    best = max(
        (
            DomainSet(subset)
            for r in range(len(SCORES) + 1)
            for subset in itertools.combinations(SCORES, r)
        ),
        key=lambda w: (log_likelihood(w, SCORES), -len(w)),
    )
    assert best == omega  # brute force over all 2^7 sets agrees, smallest among ties


def test_priority_list_is_descending_with_deterministic_ties() -> None:
    omega = top_domain_set(SCORES)
    order = priority_list(SCORES, omega)
    assert order == (predicate("upright"), action("push"), action("rotate"), predicate("near"))
    assert not set(order) & omega.elements


def test_uniform_scores_give_an_empty_top_set_and_a_name_ordered_list() -> None:
    uniform = dict.fromkeys(SCORES, 0.5)
    assert len(top_domain_set(uniform)) == 0
    assert priority_list(uniform, DomainSet()) == tuple(sorted(SCORES))


def test_likelihood_of_impossible_sets_is_minus_infinity() -> None:
    certain = {predicate("on"): 1.0}
    assert log_likelihood(DomainSet(), certain) == -math.inf
    assert log_likelihood(DomainSet([predicate("on")]), certain) == 0.0


def test_scores_are_checked() -> None:
    with pytest.raises(InferenceError, match=r"must lie in \[0, 1\]"):
        top_domain_set({predicate("on"): 1.5})
    with pytest.raises(InferenceError):
        top_domain_set({predicate("on"): float("nan")})


def test_elements_parse_and_domain_sets_edit() -> None:
    assert Element.parse("action:pick") == action("pick")
    with pytest.raises(InferenceError):
        Element.parse("pick")
    omega = DomainSet([predicate("on")]).with_(action("stack"))
    assert omega.without(predicate("on")) == DomainSet([action("stack")])
    assert str(omega) == "{action:stack, predicate:on}"
