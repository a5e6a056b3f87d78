"""The registry and Plugin: what a plugin registers, and what it may not."""

from __future__ import annotations

import numpy as np
import pytest

from dominfer.errors import PluginError
from dominfer.logic.atoms import Atom
from dominfer.logic.registry import DOMINFER, Plugin, registry
from dominfer.logic.scene import IndexArray, SceneArrays
from dominfer.logic.vocabulary import Vocabulary


def _never(scene: SceneArrays, args: IndexArray, *, tol: float) -> np.ndarray:
    """Never holds."""
    return np.zeros((scene.num_steps, len(args)), dtype=np.bool_)


def test_dominfer_s_own_tasks_are_the_built_in_plugin_s() -> None:
    reg = registry()
    assert reg.plugins["dominfer"].builtin and len(reg.tasks) == 12
    for kind, names in (("type", reg.object_types), ("predicate", reg.predicates),
                        ("action", reg.actions), ("task", reg.tasks)):  # fmt: skip
        assert {reg.plugin_of(kind, n) for n in names} == {"dominfer"}, kind
    assert reg.object_type("peg").fixture and reg.types.is_subtype("peg", "support")
    assert set(reg.rests_on) == {"on", "on_table", "in_region", "in_sink", "on_stove", "in_bin"}
    assert Vocabulary.default().plugins() == ()


@pytest.mark.usefixtures("isolated_registry")
def test_a_plugin_adds_a_type_a_predicate_an_action_and_a_task() -> None:
    p = Plugin("zz_kitchen", version="0.2.0")
    p.object_type("cup", "movable", size=(0.06, 0.06, 0.08), shape="cylinder", color="cyan")
    p.object_type("shelf", "fixture", size=(0.3, 0.1, 0.02))
    p.property("fill", "fraction of the cup that is full, 0..1")
    p.predicate("on_shelf", parameters=[("o", "movable"), ("s", "shelf")], rests_on=True,
                tol=0.01)(_never)  # fmt: skip
    action = p.action("shelve", [("o", "movable"), ("s", "shelf")],
                      effect=["-holding(o)!", "+on_shelf(o,s)!"])  # fmt: skip
    p.task("zz_shelving", description="Cups on the shelf.", max_objects=3)(
        lambda layout, n: {Atom("on_shelf", ("cup0", "shelf"))}
    )
    reg = registry()
    assert reg.object_type("cup").model.mass == 0.1 and not reg.object_type("cup").fixture
    assert reg.object_type("shelf").fixture and reg.object_type("shelf").model.mass == 0.0
    assert "on_shelf" in reg.rests_on and reg.effects["shelve"].releases
    vocab = Vocabulary.default()
    assert vocab.action("shelve") == action and "cup" in vocab.types
    assert vocab.plugins() == (("zz_kitchen", "0.2.0"),)
    assert reg.plugin_of("task", "zz_shelving") == "zz_kitchen"
    with pytest.raises(PluginError, match="no reference domain"):
        reg.task("zz_shelving").reference_domain()


@pytest.mark.usefixtures("isolated_registry")
def test_the_vocabulary_fingerprint_covers_the_plugins() -> None:
    before = Vocabulary.default().fingerprint()
    Plugin("zz_a", version="1").object_type("gadget", "movable", size=(0.03, 0.03, 0.03))
    after = Vocabulary.default().fingerprint()
    assert after != before
    # the same vocabulary but another plugin version: another fingerprint
    registry().plugins["zz_a"] = registry().plugins["zz_a"].__class__("zz_a", "2", "test")
    assert Vocabulary.default().fingerprint() != after


@pytest.mark.usefixtures("isolated_registry")
def test_a_name_registered_twice_names_both_plugins() -> None:
    p = Plugin("zz_twice", version="1")
    with pytest.raises(PluginError, match="type 'block' is registered twice: by plugin 'dominfer' "
                       "and by 'zz_twice'; rename the type in one of them"):  # fmt: skip
        p.object_type("block", "movable", size=(0.04, 0.04, 0.04))
    p.action("zz_wave", [])
    with pytest.raises(PluginError, match="action 'zz_wave' is registered twice: by plugin "
                       "'zz_twice' and by 'zz_twice'"):  # fmt: skip
        p.action("zz_wave", [])
    with pytest.raises(PluginError, match="plugin 'zz_twice' is loaded twice, as version 1"):
        Plugin("zz_twice", version="2")


@pytest.mark.usefixtures("isolated_registry")
def test_a_type_that_does_not_exist_lists_the_known_ones() -> None:
    p = Plugin("zz_types", version="1")
    with pytest.raises(PluginError, match=r"predicate 'zz_p' names type 'teapot', which does not "
                       r"exist \(known: bin, block, .*\); register the type first"):  # fmt: skip
        p.predicate("zz_p", parameters=[("a", "teapot")], tol=0.1)(_never)
    with pytest.raises(PluginError, match="type 'kettle' names type 'appliance'"):
        p.object_type("kettle", "appliance", size=(0.1, 0.1, 0.1))
    with pytest.raises(PluginError, match="action 'zz_a' names type 'teapot'"):
        p.action("zz_a", [("o", "teapot")])
    assert "zz_p" not in registry().predicates and "zz_a" not in registry().actions


@pytest.mark.usefixtures("isolated_registry")
def test_malformed_registrations_say_what_is_wrong() -> None:
    p = Plugin("zz_bad", version="1")
    with pytest.raises(PluginError, match="unknown shape 'sphere'"):
        p.object_type("ball", "movable", size=(0.04, 0.04, 0.04), shape="sphere")
    with pytest.raises(PluginError, match=r"size .* must be positive metres"):
        p.object_type("ball", "movable", size=(40, 40, 40))
    with pytest.raises(PluginError, match="unknown colour 'mauve'"):
        p.object_type("ball", "movable", size=(0.04, 0.04, 0.04), color="mauve")
    with pytest.raises(PluginError, match="keyword parameters"):
        p.predicate("zz_q", parameters=[("a", "movable")], margin=0.1)(_never)
    with pytest.raises(PluginError, match="has no key change"):
        p.action("zz_b", [("o", "movable")], effect=["+holding(o)"])
    with pytest.raises(PluginError, match="a skill for action 'zz_c', which is not registered"):
        p.skill("zz_c")(lambda m: None)
    p.action("zz_d", [("o", "movable")])
    with pytest.raises(PluginError, match="cannot take the motion and 1 object"):
        p.skill("zz_d")(lambda m: None)
    with pytest.raises(PluginError, match="version 'one two' is not a version"):
        Plugin("zz_v", version="one two")


def test_the_built_in_plugin_cannot_register_a_name_again() -> None:
    with pytest.raises(PluginError, match="task 'stacking' is registered twice"):
        DOMINFER.task("stacking", description="x")(lambda layout, n: set())
