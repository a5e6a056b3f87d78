"""Invented predicates written as a plugin file load back through the plugin API and classify
exactly as they did in the search."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from dominfer.errors import InferenceError
from dominfer.inference.grammar import InventedPredicate, Literal, property_feature
from dominfer.inference.invented_plugin import plugin_name, plugin_source
from dominfer.logic.plugin_loading import load_plugins
from dominfer.logic.registry import registry
from dominfer.logic.scene import SceneArrays
from dominfer.logic.vocabulary import Vocabulary

from .test_grammar import FEATURE, ON_LIKE, tower

PREDICATES = (
    replace(ON_LIKE, rests=True),
    InventedPredicate(
        (("o", "movable"),), (Literal(FEATURE["outside_fp"], None, 0.0),), over="stove"
    ),
    InventedPredicate((("o", "movable"),), (Literal(property_feature("temperature"), 60.0, None),)),
    InventedPredicate(
        (("u", "support"), ("o", "movable")),
        (Literal(FEATURE["local_z"], -0.05, -0.03), Literal(FEATURE["xy_dist"], None, 0.01)),
    ),
)


@pytest.mark.usefixtures("isolated_registry")
def test_the_plugin_file_loads_and_classifies_as_the_search_did(tmp_path: Path) -> None:
    path = tmp_path / "invented.py"
    path.write_text(plugin_source(PREDICATES, task="stacking", demos=["demo.mcap"]))
    (info,) = load_plugins([path])
    assert info.name == plugin_name("stacking") == "invented_stacking"
    reg = registry()
    scene = SceneArrays.concat([tower(), tower(lifted=True)])
    mine = Vocabulary(reg.types, tuple(p.spec() for p in PREDICATES), ())
    for p in PREDICATES:
        loaded = reg.predicates[p.name]
        assert loaded.predicate == p.predicate()
        assert dict(loaded.params) == p.params
        index = mine.grounding_indices(p.name, scene)
        assert len(index)
        expected = p.spec().evaluate(scene, index)
        assert np.array_equal(loaded.evaluate(scene, index), expected)
        assert expected.any()
    assert PREDICATES[0].name in reg.rests_on  # it says where a stacked block rests
    assert PREDICATES[1].name not in reg.rests_on
    assert reg.plugin_of("predicate", PREDICATES[0].name) == "invented_stacking"


def test_the_file_says_where_it_came_from_and_copies_the_features() -> None:
    text = plugin_source(PREDICATES[:1], task="stacking", demos=["a.mcap", "b.mcap"])
    assert "invented for stacking from a.mcap, b.mcap" in text
    assert "def gap(scene: SceneArrays" in text and "def outside_footprint(" in text
    assert "def property_value(" not in text  # only the features it uses
    assert "gap_min=-0.015," in text and "rests_on=True," in text
    compile(text, "invented.py", "exec")


def test_nothing_to_write_is_an_error() -> None:
    with pytest.raises(InferenceError, match="no invented predicates"):
        plugin_source(())
