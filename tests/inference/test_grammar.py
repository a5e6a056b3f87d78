"""The grammar's features and the classifiers of invented predicates, on scenes whose answers
are worked out by hand: vectorized over time and groundings, (T, G) bool, the thresholds as
parameters."""

from __future__ import annotations

import math

import numpy as np
import pytest

from dominfer.errors import InferenceError
from dominfer.inference.grammar import (
    BINARY_FEATURES,
    UNARY_FEATURES,
    InventedPredicate,
    Literal,
    gap,
    local_offset,
    outside_box,
    outside_footprint,
    property_feature,
    tilt,
)
from dominfer.logic.scene import ObjectState, SceneArrays
from dominfer.logic.vocabulary import Vocabulary

FEATURE = {f.key: f for f in (*UNARY_FEATURES, *BINARY_FEATURES)}
TABLE: ObjectState = {"type": "table", "size": (0.9, 1.2, 0.05), "position": (0.45, 0.0, -0.025)}
CUBE = (0.04, 0.04, 0.04)


def _yaw(degrees: float) -> tuple[float, float, float, float]:
    half = math.radians(degrees) / 2
    return (0.0, 0.0, math.sin(half), math.cos(half))


def tower(lifted: bool = False) -> SceneArrays:
    """a on b (1 mm above its top; lifted 10 cm when ``lifted``), c on the table 30 cm away, a
    hot food on the stove."""
    return SceneArrays.from_objects(
        {
            "table": TABLE,
            "a": {
                "type": "block",
                "size": CUBE,
                "position": (0.5, 0.1, 0.161 if lifted else 0.061),
            },
            "b": {"type": "block", "size": CUBE, "position": (0.5, 0.1, 0.02)},
            "c": {"type": "block", "size": CUBE, "position": (0.5, -0.2, 0.02)},
            "stove": {"type": "stove", "size": (0.3, 0.3, 0.03), "position": (0.3, 0.3, 0.015)},
            "food": {
                "type": "food",
                "size": (0.04, 0.04, 0.03),
                "position": (0.35, 0.3, 0.045),
                "properties": {"temperature": 100.0},
            },
        }
    )


def _ix(scene: SceneArrays, *names: str) -> np.ndarray:
    return np.array([scene.index(n) for n in names])


def test_the_box_features_measure_what_they_say() -> None:
    scene = tower()
    a, b, c = _ix(scene, "a", "b", "c")
    assert gap(scene, np.array([a]), np.array([b]))[0, 0] == pytest.approx(0.001)
    assert gap(scene, np.array([c]), np.array([b]))[0, 0] == pytest.approx(-0.04)
    # a's centre straight over b's: 2 cm inside its footprint on both axes; c 30 cm off in y
    assert outside_footprint(scene, np.array([a, c]), np.array([b, b]))[0] == pytest.approx(
        [-0.02, 0.28]
    )
    # a's centre is 4.1 cm over b's, which reaches 2 cm up: 2.1 cm outside b's box
    assert outside_box(scene, np.array([a]), np.array([b]))[0, 0] == pytest.approx(0.021)


def test_local_offsets_are_in_the_second_objects_frame_and_tilt_is_from_upright() -> None:
    scene = SceneArrays.from_objects(
        {
            "a": {"type": "block", "size": CUBE, "position": (0.5, 0.15, 0.02)},
            "b": {
                "type": "block",
                "size": CUBE,
                "position": (0.5, 0.1, 0.02),
                "quaternion": _yaw(90),
            },
            "c": {
                "type": "block",
                "size": CUBE,
                "position": (0.3, 0.0, 0.02),
                "quaternion": (math.sin(math.radians(15)), 0.0, 0.0, math.cos(math.radians(15))),
            },
        }
    )
    a, b = np.array([0]), np.array([1])
    # b is turned a quarter: its x axis is world y, its y axis world -x
    assert local_offset(scene, a, b, 0)[0, 0] == pytest.approx(0.05)
    assert local_offset(scene, a, b, 1)[0, 0] == pytest.approx(0.0, abs=1e-12)
    assert tilt(scene, np.array([0, 2]))[0] == pytest.approx([0.0, 30.0])


ON_LIKE = InventedPredicate(
    (("o", "movable"), ("u", "support")),
    (Literal(FEATURE["gap"], -0.015, 0.015), Literal(FEATURE["outside_fp"], None, 0.0)),
    explains=("stack",),
)


def test_an_invented_classifier_is_vectorized_over_time_and_groundings() -> None:
    scene = SceneArrays.concat([tower(), tower(lifted=True)])
    args = np.array([_ix(scene, *p) for p in (("a", "b"), ("b", "a"), ("c", "b"), ("a", "c"))])
    values = ON_LIKE.spec().evaluate(scene, args)
    assert values.dtype == np.bool_ and values.shape == (2, 4)
    assert values.tolist() == [[True, False, False, False], [False, False, False, False]]
    # step by step, the same
    for t, one in enumerate((tower(), tower(lifted=True))):
        assert (ON_LIKE.spec().evaluate(one, args)[0] == values[t]).all()


def test_the_thresholds_are_the_classifiers_parameters() -> None:
    spec = ON_LIKE.spec()
    assert dict(spec.params) == {"gap_min": -0.015, "gap_max": 0.015, "outside_fp_max": 0.0}
    scene = tower()
    args = np.array([_ix(scene, "a", "b")])
    assert spec.evaluate(scene, args).tolist() == [[True]]
    assert spec.with_params(gap_max=0.0005).evaluate(scene, args).tolist() == [[False]]


def test_a_unary_predicate_over_some_fixture_and_one_over_a_property() -> None:
    scene = tower()
    on_stove = InventedPredicate(
        (("o", "movable"),), (Literal(FEATURE["outside_fp"], None, 0.0),), over="stove"
    )
    hot = InventedPredicate(
        (("o", "movable"),), (Literal(property_feature("temperature"), 60.0, None),)
    )
    vocab = Vocabulary(Vocabulary.default().types, (on_stove.spec(), hot.spec()), ())
    truth = {name: series.true_at(0) for name, series in vocab.evaluate(scene).items()}
    assert {a.objects[0] for a in truth[on_stove.name]} == {"food"}
    assert {a.objects[0] for a in truth[hot.name]} == {"food"}  # the blocks have no temperature


def test_names_and_descriptions_are_read_off_the_literals() -> None:
    assert ON_LIKE.name == "gap_m1p5_to_1p5cm_and_outside_fp_le_0cm"
    assert ON_LIKE.description() == (
        "o's bottom above u's top from -1.5 cm to 1.5 cm and o's centre over u's footprint "
        "(invented: explains stack)"
    )
    over = InventedPredicate(
        (("o", "movable"),), (Literal(FEATURE["outside_box"], None, 0.04),), over="sink"
    )
    assert over.name == "sink_outside_box_le_4cm"
    assert "o's centre inside some sink's box or within 4.0 cm of it" in over.description()
    assert ON_LIKE.predicate().types == ("movable", "support")


def test_a_malformed_predicate_is_refused() -> None:
    with pytest.raises(InferenceError, match="bounds nothing"):
        Literal(FEATURE["gap"], None, None)
    with pytest.raises(InferenceError, match="takes 2 objects"):
        InventedPredicate((("o", "movable"),), (Literal(FEATURE["gap"], None, 0.0),))
    with pytest.raises(InferenceError, match="twice"):
        InventedPredicate(
            (("o", "movable"), ("u", "support")),
            (Literal(FEATURE["gap"], None, 0.0), Literal(FEATURE["gap"], -1.0, None)),
        )
