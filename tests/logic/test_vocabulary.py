"""The Vocabulary value: contents, lookups, groundings, evaluation, parameters and fingerprint."""

from __future__ import annotations

import os
import subprocess
import sys
from collections.abc import Callable

import numpy as np
import pytest

from dominfer.errors import LogicError, PluginError, UnknownNameError
from dominfer.logic.action import Action
from dominfer.logic.atoms import Atom, LiftedAtom
from dominfer.logic.domain import Domain
from dominfer.logic.registry import DOMINFER, registry
from dominfer.logic.scene import ObjectState, SceneArrays
from dominfer.logic.terms import Parameter
from dominfer.logic.vocabulary import (
    PredicateSeries,
    Vocabulary,
    true_atoms,
)

# The factories of conftest.py.
BoxFactory = Callable[..., ObjectState]
SceneFactory = Callable[..., SceneArrays]

TASK_PREDICATES = {
    "on": (("a", "movable"), ("b", "support")),
    "on_table": (("a", "movable"),),
    "clear": (("a", "support"),),
    "holding": (("a", "movable"),),
    "hand_empty": (),
    "in_region": (("a", "movable"), ("r", "region")),
    "in_sink": (("a", "movable"),),
    "on_stove": (("a", "movable"),),
    "in_bin": (("a", "movable"),),
    "cleaned": (("a", "movable"),),
    "cooked": (("a", "movable"),),
    "labeled": (("a", "movable"),),
    "drawn": (("p", "paper"),),
    "smaller": (("a", "movable"), ("b", "support")),
    "on_peg": (("a", "movable"), ("p", "peg")),
}
DISTRACTOR_PREDICATES = {
    "near": (("a", "movable"), ("b", "movable")),
    "left_of": (("a", "movable"), ("b", "movable")),
    "in_front_of": (("a", "movable"), ("b", "movable")),
    "above": (("a", "movable"), ("b", "movable")),
    "upright": (("a", "movable"),),
    "touching": (("a", "movable"), ("b", "movable")),
}
ACTIONS = {
    "pick": (("o", "movable"),),
    "put_down": (("o", "movable"),),
    "place": (("o", "movable"), ("r", "region")),
    "stack": (("o", "movable"), ("u", "support")),
    "unstack": (("o", "movable"), ("u", "support")),
    "put_in_sink": (("o", "movable"),),
    "put_on_stove": (("o", "movable"),),
    "put_in_bin": (("o", "movable"),),
    "place_on_peg": (("o", "movable"), ("p", "peg")),
    "wash": (("o", "movable"),),
    "cook": (("o", "movable"),),
    "draw": (("pen", "pen"), ("paper", "paper")),
    "label": (("pen", "pen"), ("o", "movable")),
    "push": (("o", "movable"),),
    "rotate": (("o", "movable"),),
    "inspect": (("o", "movable"),),
}


def _signature(params: tuple[tuple[str, str], ...]) -> tuple[Parameter, ...]:
    return tuple(Parameter(n, t) for n, t in params)


# --- contents and lookups ----------------------------------------------------------------------


def test_default_holds_every_predicate_and_action_with_its_signature(vocab: Vocabulary) -> None:
    predicates = {**TASK_PREDICATES, **DISTRACTOR_PREDICATES}
    assert vocab.predicate_names == tuple(sorted(predicates))
    for name, params in predicates.items():
        assert vocab.predicate(name).parameters == _signature(params), name
        assert vocab.spec(name).description, name
        assert vocab.spec(name).params, name  # every classifier has named tolerances
    assert vocab.action_names == tuple(sorted(ACTIONS))
    for name, params in ACTIONS.items():
        assert vocab.action(name) == Action(name, _signature(params)), name
    assert set(registry().predicates) == set(predicates)
    assert set(registry().actions) == set(ACTIONS)


def test_default_parameter_values(vocab: Vocabulary) -> None:
    params = {name: dict(vocab.spec(name).params) for name in vocab.predicate_names}
    assert params["on"] == {"z_tol": 0.015, "xy_margin": 0.005}
    assert params["holding"] == {"grasp_tol": 0.03, "width_margin": 0.005}
    assert params["cooked"] == {"min_temperature": 70.0}
    assert params["upright"] == {"max_angle_deg": 10.0}
    assert vocab.spec("on").classifier_id == "dominfer.logic.classifiers_geometric.on"


def test_unknown_names_list_the_known_ones(vocab: Vocabulary) -> None:
    with pytest.raises(UnknownNameError, match="unknown predicate 'onn'") as exc:
        vocab.predicate("onn")
    assert exc.value.known == vocab.predicate_names
    assert "on_table" in str(exc.value)
    with pytest.raises(UnknownNameError) as exc:
        vocab.spec("onn")
    assert exc.value.known == vocab.predicate_names
    with pytest.raises(UnknownNameError, match="unknown action 'grab'") as exc:
        vocab.action("grab")
    assert exc.value.known == vocab.action_names
    assert "pick" in str(exc.value)


def test_domain_declares_everything(vocab: Vocabulary) -> None:
    domain = vocab.domain()
    assert isinstance(domain, Domain)
    assert domain.name == "full"
    assert domain.predicate_names == frozenset(vocab.predicate_names)
    assert domain.action_names == frozenset(vocab.action_names)
    assert domain.types == vocab.types
    assert domain.predicate("in_region") == vocab.predicate("in_region")
    assert vocab.domain("kitchen").name == "kitchen"


def test_vocabulary_is_an_immutable_hashable_value(vocab: Vocabulary) -> None:
    again = Vocabulary.default()
    assert again == vocab and hash(again) == hash(vocab)
    assert vocab.with_params("on", z_tol=0.015) == vocab
    assert vocab.with_params("on", z_tol=0.02) != vocab
    with pytest.raises(AttributeError):
        vocab.types = vocab.types  # type: ignore[misc]
    with pytest.raises(TypeError):
        vocab.spec("on").params["z_tol"] = 1.0  # type: ignore[index]


def test_vocabulary_refuses_bad_contents(vocab: Vocabulary) -> None:
    spec = vocab.spec("on")
    with pytest.raises(LogicError, match="declared twice"):
        Vocabulary(vocab.types, (spec, spec), ())
    body = Action(
        "pick", _signature((("o", "movable"),)), add_effects={LiftedAtom("on", ("o", "o"))}
    )
    with pytest.raises(LogicError, match="signatures only"):
        Vocabulary(vocab.types, vocab.specs, (body,))
    with pytest.raises(UnknownNameError, match="teapot"):
        Vocabulary(vocab.types, vocab.specs, (Action("pick", (Parameter("o", "teapot"),)),))


# --- parameters ------------------------------------------------------------------------------


def test_with_params_returns_a_new_vocabulary(vocab: Vocabulary) -> None:
    tuned = vocab.with_params("on", z_tol=0.03)
    assert tuned.spec("on").params == {"z_tol": 0.03, "xy_margin": 0.005}
    assert vocab.spec("on").params["z_tol"] == 0.015
    assert tuned.spec("clear") == vocab.spec("clear")
    assert tuned.predicate_names == vocab.predicate_names


def test_with_params_refuses_unknown_and_bad_values(vocab: Vocabulary) -> None:
    with pytest.raises(UnknownNameError, match="ztol") as exc:
        vocab.with_params("on", ztol=0.03)
    assert exc.value.known == ("xy_margin", "z_tol")
    with pytest.raises(UnknownNameError, match="unknown predicate"):
        vocab.with_params("onn", z_tol=0.03)
    with pytest.raises(LogicError, match="not a finite number"):
        vocab.with_params("on", z_tol=float("nan"))


# --- fingerprint -----------------------------------------------------------------------------


def test_fingerprint_is_stable_across_processes(vocab: Vocabulary) -> None:
    code = (
        "from dominfer.logic.vocabulary import Vocabulary\n"
        "print(Vocabulary.default().fingerprint())"
    )
    env = {**os.environ, "PYTHONHASHSEED": "12345"}
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, env=env, check=True
    )
    assert out.stdout.strip() == vocab.fingerprint()
    assert len(vocab.fingerprint()) == 64
    int(vocab.fingerprint(), 16)


def test_fingerprint_changes_with_every_parameter(vocab: Vocabulary) -> None:
    seen = {vocab.fingerprint()}
    for name in vocab.predicate_names:
        for key, value in vocab.spec(name).params.items():
            seen.add(vocab.with_params(name, **{key: value + 0.001}).fingerprint())
    n_params = sum(len(vocab.spec(n).params) for n in vocab.predicate_names)
    assert len(seen) == 1 + n_params
    assert vocab.with_params("on", z_tol=0.015).fingerprint() == vocab.fingerprint()


def test_fingerprint_changes_with_predicates_actions_and_classifiers(vocab: Vocabulary) -> None:
    base = vocab.fingerprint()
    fewer_actions = Vocabulary(vocab.types, vocab.specs, vocab.actions[1:])
    fewer_predicates = Vocabulary(vocab.types, vocab.specs[1:], vocab.actions)
    on = vocab.spec("on")
    swapped = type(on)(on.predicate, vocab.spec("above").classifier, on.params, on.description)
    other_classifier = Vocabulary(
        vocab.types, (*(s for s in vocab.specs if s.name != "on"), swapped), vocab.actions
    )
    prints = {base, *(v.fingerprint() for v in (fewer_actions, fewer_predicates))}
    prints.add(other_classifier.fingerprint())
    assert len(prints) == 4


# --- registration ------------------------------------------------------------------------------


def test_registering_twice_or_mismatched_is_refused() -> None:
    with pytest.raises(PluginError, match="predicate 'on' is registered twice: by plugin 'domin"):
        DOMINFER.predicate("on", parameters=())(lambda scene, args: np.zeros((1, 0), bool))
    with pytest.raises(PluginError, match="action 'pick' is registered twice"):
        DOMINFER.action("pick", (("o", "movable"),))

    def classify(scene: SceneArrays, args: np.ndarray, *, tol: float) -> np.ndarray:
        """A classifier whose keyword parameters do not match its registration."""
        return np.zeros((scene.num_steps, len(args)), dtype=bool)

    with pytest.raises(PluginError, match="keyword parameters"):
        DOMINFER.predicate("zz_test", parameters=(("a", "movable"),), margin=0.1)(classify)
    with pytest.raises(PluginError, match="type 'teapot', which does not exist"):
        DOMINFER.predicate("zz_test", parameters=(("a", "teapot"),), tol=0.1)(classify)
    with pytest.raises(PluginError, match="teapot"):
        DOMINFER.action("zz_test", (("o", "teapot"),))
    assert "zz_test" not in registry().predicates and "zz_test" not in registry().actions


# --- groundings and evaluation -----------------------------------------------------------------


@pytest.fixture
def kitchen(tabletop: SceneFactory, box: BoxFactory) -> SceneArrays:
    """Objects given out of name order: a block, a paper, a pen, a region and a peg."""
    return tabletop(
        {
            "zeta": box("block", 0.5, 0.0),
            "sheet": box("paper", 0.3, 0.3, size=(0.2, 0.3, 0.001), ink=0.9),
            "mat": box("region", 0.3, -0.3, size=(0.2, 0.2, 0.002)),
            "biro": box("pen", 0.5, 0.3, size=(0.01, 0.14, 0.01)),
            "peg": box("peg", 0.8, 0.0, 0.05, size=(0.01, 0.01, 0.1)),
        }
    )


def test_groundings_respect_types_distinctness_and_name_order(
    vocab: Vocabulary, kitchen: SceneArrays
) -> None:
    movables = ["biro", "sheet", "zeta"]
    supports = ["biro", "peg", "sheet", "zeta"]
    assert vocab.groundings("on", kitchen) == tuple(
        (a, b) for a in movables for b in supports if a != b
    )
    assert vocab.groundings("clear", kitchen) == tuple((s,) for s in supports)
    assert vocab.groundings("holding", kitchen) == (("biro",), ("sheet",), ("zeta",))
    assert vocab.groundings("drawn", kitchen) == (("sheet",),)
    assert vocab.groundings("in_region", kitchen) == tuple((m, "mat") for m in movables)
    assert vocab.groundings("on_peg", kitchen) == tuple((m, "peg") for m in movables)
    assert vocab.groundings("hand_empty", kitchen) == ((),)
    index = vocab.grounding_indices("on", kitchen)
    assert index.shape == (9, 2)
    names = [tuple(kitchen.names[i] for i in row) for row in index]
    assert tuple(names) == vocab.groundings("on", kitchen)


def test_groundings_of_a_type_absent_from_the_scene_are_empty(
    vocab: Vocabulary, tabletop: SceneFactory, box: BoxFactory
) -> None:
    scene = tabletop({"a": box("block", 0.5, 0.0)})
    assert vocab.groundings("drawn", scene) == ()
    assert vocab.groundings("on", scene) == ()  # one movable: no pair of distinct ones
    evaluation = vocab.evaluate(scene, ["drawn", "on"])
    assert evaluation["drawn"].values.shape == (1, 0)
    assert evaluation["on"].groundings == ()


def test_evaluate_returns_series_and_true_atoms(vocab: Vocabulary, kitchen: SceneArrays) -> None:
    evaluation = vocab.evaluate(kitchen)
    assert tuple(evaluation) == vocab.predicate_names
    on_table = evaluation["on_table"]
    assert isinstance(on_table, PredicateSeries)
    assert on_table.groundings == vocab.groundings("on_table", kitchen)
    assert on_table.values.shape == (1, 3)
    assert on_table.atoms == (
        Atom("on_table", ("biro",)),
        Atom("on_table", ("sheet",)),
        Atom("on_table", ("zeta",)),
    )
    state = true_atoms(evaluation, 0)
    expected = {
        Atom("on_table", ("biro",)),
        Atom("on_table", ("sheet",)),
        Atom("on_table", ("zeta",)),
        Atom("clear", ("biro",)),
        Atom("clear", ("sheet",)),
        Atom("clear", ("zeta",)),
        Atom("clear", ("peg",)),
        Atom("hand_empty"),
        Atom("drawn", ("sheet",)),
        Atom("upright", ("biro",)),
        Atom("upright", ("sheet",)),
        Atom("upright", ("zeta",)),
        Atom("smaller", ("biro", "sheet")),
        Atom("smaller", ("zeta", "biro")),
        Atom("smaller", ("zeta", "sheet")),
    }
    task = set(TASK_PREDICATES) | {"upright"}
    assert {a for a in state if a.predicate in task} == expected
    assert Atom("left_of", ("sheet", "zeta")) in state  # y 0.3 > 0.0 + margin
    assert vocab.evaluate(kitchen, ["drawn"]).keys() == {"drawn"}
    with pytest.raises(UnknownNameError):
        vocab.evaluate(kitchen, ["drwan"])


def test_series_values_are_read_only_and_checked(vocab: Vocabulary, kitchen: SceneArrays) -> None:
    series = vocab.evaluate(kitchen, ["drawn"])["drawn"]
    with pytest.raises(ValueError):
        series.values[0, 0] = False
    with pytest.raises(LogicError, match="groundings"):
        PredicateSeries(series.predicate, (("a",), ("b",)), np.zeros((1, 1), dtype=bool))
