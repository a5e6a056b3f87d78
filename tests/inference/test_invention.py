"""Predicates invented for the gaps: the candidate that explains a left-out predicate's steps
is the one the demonstration shows, and a demonstration carries its atoms once invented."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from dominfer.errors import InferenceError
from dominfer.inference.gaps import find_gaps
from dominfer.inference.invention import (
    InventConfig,
    _DemoStates,
    invent,
    with_predicates,
)
from dominfer.inference.scoring import predicate
from dominfer.ingest import ingest
from dominfer.logic.atoms import Atom
from dominfer.logic.vocabulary import Vocabulary

from .conftest import without


def test_the_best_candidate_for_stacking_without_on_is_on(demo_logs: dict[str, Path]) -> None:
    vocab = without("on")
    demo = ingest(demo_logs["stacking"], vocabulary=vocab)
    invention = invent([demo], find_gaps([demo], vocab), vocab)
    best = invention.candidates[0]
    assert best.parameters == (("o", "movable"), ("u", "support"))
    assert best.explains == ("stack",) and best.separation == 1.0 and best.rests
    assert [lit.feature.key for lit in best.literals] == ["gap", "outside_fp"]
    # in ω_top; the alternatives wait in the priority list
    assert invention.scores[predicate(best.name)] == pytest.approx(0.9)
    assert all(invention.scores[predicate(c.name)] < 0.5 for c in invention.candidates[1:])
    assert 1 < len(invention.candidates) <= InventConfig().alternatives
    # on every state of the demonstration it holds exactly where on holds
    scene = _DemoStates.of(demo).scene
    full = Vocabulary.default()
    index = full.grounding_indices("on", scene)
    assert np.array_equal(
        best.spec().evaluate(scene, index), full.spec("on").evaluate(scene, index)
    )


def test_a_property_threshold_lies_between_the_values_seen(demo_logs: dict[str, Path]) -> None:
    vocab = without("cooked")
    demo = ingest(demo_logs["grilling"], vocabulary=vocab)
    (best, *_) = invent([demo], find_gaps([demo], vocab), vocab).candidates
    (literal,) = best.literals
    assert literal.feature.key == "temperature" and literal.hi is None
    assert literal.lo is not None and 20.0 < literal.lo < 100.0  # raw 20 °C, cooked 100 °C
    assert best.name == f"temperature_ge_{literal.lo:g}"


def test_the_demonstration_carries_the_invented_atoms(demo_logs: dict[str, Path]) -> None:
    vocab = without("on")
    demo = ingest(demo_logs["stacking"], vocabulary=vocab)
    best = invent([demo], find_gaps([demo], vocab), vocab).candidates[0]
    carried = with_predicates(demo, [best.spec()], vocab)
    for before, after in zip(demo.trajectory.steps, carried.trajectory.steps, strict=True):
        assert (after.action, after.start_ns) == (before.action, before.start_ns)
        assert after.pre >= before.pre and after.post >= before.post
        if after.action.name == "stack":
            assert Atom(best.name, after.action.objects) in after.post - after.pre
    assert {a.predicate for a in carried.series.atoms} == (
        {a.predicate for a in demo.series.atoms} | {best.name}
    )
    assert list(carried.series.atoms) == sorted(carried.series.atoms)
    assert with_predicates(demo, [], vocab) is demo


def test_no_gap_no_candidate() -> None:
    invention = invent([], (), Vocabulary.default())
    assert invention.candidates == () and invention.scores == {}


def test_the_config_is_checked() -> None:
    with pytest.raises(InferenceError, match="min_separation"):
        InventConfig(min_separation=0.2)
    with pytest.raises(InferenceError, match="tolerances"):
        InventConfig(length_tolerance=0.001)
