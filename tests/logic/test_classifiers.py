"""Every classifier: both outcomes, the edges of its tolerances, orientation, and time steps."""

from __future__ import annotations

from collections.abc import Callable
from math import sqrt

import numpy as np
import pytest

from dominfer.errors import LogicError
from dominfer.logic.scene import ObjectState, SceneArrays
from dominfer.logic.vocabulary import Vocabulary

# The factories of conftest.py.
BoxFactory = Callable[..., ObjectState]
SceneFactory = Callable[..., SceneArrays]
Truth = Callable[..., bool]
Timeline = Callable[..., list[bool]]
Quat = Callable[[str, float], tuple[float, float, float, float]]

EPS = 1e-4  # m (or °C, or fraction): far above float error, far below every tolerance
H = 0.02  # half the side of the default 4 cm cube


def param(vocab: Vocabulary, predicate: str, name: str) -> float:
    """A default parameter value, so that edge tests follow the defaults."""
    return vocab.spec(predicate).params[name]


# --- on, on_table, clear --------------------------------------------------------------------------


def test_on_is_true_for_a_stack_and_not_the_other_way(
    tabletop: SceneFactory, box: BoxFactory, holds: Truth
) -> None:
    scene = tabletop({"a": box("block", 0.5, 0.0, 3 * H), "b": box("block", 0.5, 0.0)})
    assert holds(scene, "on", "a", "b")
    assert not holds(scene, "on", "b", "a")


@pytest.mark.parametrize("sign", [1, -1])  # a's bottom above / sunk below b's top
@pytest.mark.parametrize(("slack", "expect"), [(-EPS, True), (EPS, False)])
def test_on_height_edges(
    tabletop: SceneFactory,
    box: BoxFactory,
    holds: Truth,
    vocab: Vocabulary,
    sign: int,
    slack: float,
    expect: bool,
) -> None:
    offset = sign * (param(vocab, "on", "z_tol") + slack)
    scene = tabletop({"a": box("block", 0.5, 0.0, 3 * H + offset), "b": box("block", 0.5, 0.0)})
    assert holds(scene, "on", "a", "b") is expect


@pytest.mark.parametrize("axis", [0, 1])
@pytest.mark.parametrize(("slack", "expect"), [(-EPS, True), (EPS, False)])
def test_on_footprint_edges(
    tabletop: SceneFactory,
    box: BoxFactory,
    holds: Truth,
    vocab: Vocabulary,
    axis: int,
    slack: float,
    expect: bool,
) -> None:
    shift = [0.0, 0.0]
    shift[axis] = H + param(vocab, "on", "xy_margin") + slack
    a = box("block", 0.5 + shift[0], shift[1], 3 * H)
    scene = tabletop({"a": a, "b": box("block", 0.5, 0.0)})
    assert holds(scene, "on", "a", "b") is expect


def test_on_measures_the_support_as_it_is_rotated(
    tabletop: SceneFactory, box: BoxFactory, holds: Truth, quat: Quat
) -> None:
    # A 10 x 2 cm bar: yawed by 90° it spans y, not x.
    bar = {"size": (0.1, 0.02, 0.04), "quaternion": quat("z", 90.0)}
    along_y = tabletop({"a": box("block", 0.5, 0.04, 3 * H), "b": box("block", 0.5, 0.0, **bar)})
    along_x = tabletop({"a": box("block", 0.53, 0.0, 3 * H), "b": box("block", 0.5, 0.0, **bar)})
    assert holds(along_y, "on", "a", "b")
    assert not holds(along_x, "on", "a", "b")
    # A 10 cm tall box lying on its side is 4 cm high: its top is at 4 cm, not 10.
    lying = {"size": (0.04, 0.04, 0.1), "quaternion": quat("x", 90.0)}
    scene = tabletop({"a": box("block", 0.5, 0.0, 3 * H), "b": box("block", 0.5, 0.0, H, **lying)})
    assert holds(scene, "on", "a", "b")


def test_on_tolerance_parameter_changes_the_answer(
    tabletop: SceneFactory, box: BoxFactory, holds: Truth, vocab: Vocabulary
) -> None:
    scene = tabletop({"a": box("block", 0.5, 0.0, 3 * H + 0.025), "b": box("block", 0.5, 0.0)})
    assert not holds(scene, "on", "a", "b")
    assert holds(scene, "on", "a", "b", vocabulary=vocab.with_params("on", z_tol=0.03))


@pytest.mark.parametrize(("slack", "expect"), [(-EPS, True), (EPS, False)])
def test_on_table_height_edges(
    tabletop: SceneFactory,
    box: BoxFactory,
    holds: Truth,
    vocab: Vocabulary,
    slack: float,
    expect: bool,
) -> None:
    lift = param(vocab, "on_table", "z_tol") + slack
    assert holds(tabletop({"a": box("block", 0.5, 0.0, H + lift)}), "on_table", "a") is expect


@pytest.mark.parametrize(("slack", "expect"), [(-EPS, True), (EPS, False)])
def test_on_table_footprint_edges(
    tabletop: SceneFactory,
    box: BoxFactory,
    holds: Truth,
    vocab: Vocabulary,
    slack: float,
    expect: bool,
) -> None:
    x = 1.1 + param(vocab, "on_table", "xy_margin") + slack  # the table ends at x = 1.1
    assert holds(tabletop({"a": box("block", x, 0.0)}), "on_table", "a") is expect


def test_on_table_needs_a_table_and_contact_with_it(
    tabletop: SceneFactory, box: BoxFactory, holds: Truth
) -> None:
    stack = tabletop({"a": box("block", 0.5, 0.0, 3 * H), "b": box("block", 0.5, 0.0)})
    assert holds(stack, "on_table", "b")
    assert not holds(stack, "on_table", "a")
    assert not holds(tabletop({"a": box("block", 0.5, 0.0)}, table=False), "on_table", "a")


@pytest.mark.parametrize(("slack", "expect_clear"), [(-EPS, False), (EPS, True)])
def test_clear_edges(
    tabletop: SceneFactory,
    box: BoxFactory,
    holds: Truth,
    vocab: Vocabulary,
    slack: float,
    expect_clear: bool,
) -> None:
    lift = param(vocab, "clear", "z_tol") + slack
    scene = tabletop({"a": box("block", 0.5, 0.0, 3 * H + lift), "b": box("block", 0.5, 0.0)})
    assert holds(scene, "clear", "b") is expect_clear
    assert holds(scene, "clear", "a")


def test_clear_ignores_the_object_itself_and_fixtures(
    tabletop: SceneFactory, box: BoxFactory, holds: Truth
) -> None:
    # A sheet thinner than the height tolerance would "rest on itself" if not excluded.
    sheet = box("paper", 0.5, 0.0, size=(0.2, 0.3, 0.001))
    assert holds(tabletop({"p": sheet}), "clear", "p")
    # A region lying on a block does not make the block unclear: only movables count.
    region = box("region", 0.5, 0.0, 2 * H + 0.001, size=(0.2, 0.2, 0.002))
    assert holds(tabletop({"b": box("block", 0.5, 0.0), "r": region}), "clear", "b")


# --- holding, hand_empty --------------------------------------------------------------------------


def _grasp(tabletop: SceneFactory, box: BoxFactory, offset: float, width: float) -> SceneArrays:
    """Block ``a`` lifted to 0.2 m, the gripper ``offset`` metres beside its centre."""
    return tabletop(
        {"a": box("block", 0.5, 0.0, 0.2), "b": box("block", 0.3, 0.0)},
        gripper_position=(0.5 + offset, 0.0, 0.2),
        gripper_width=width,
    )


def test_holding_needs_the_gripper_at_the_object_and_closed(
    tabletop: SceneFactory, box: BoxFactory, holds: Truth
) -> None:
    held = _grasp(tabletop, box, 0.0, 0.039)
    assert holds(held, "holding", "a")
    assert not holds(held, "holding", "b")
    assert not holds(held, "hand_empty")
    opened = _grasp(tabletop, box, 0.0, 0.08)
    assert not holds(opened, "holding", "a")
    assert holds(opened, "hand_empty")
    elsewhere = _grasp(tabletop, box, 0.3, 0.0)  # closed, but on nothing
    assert not holds(elsewhere, "holding", "a")
    assert holds(elsewhere, "hand_empty")


@pytest.mark.parametrize("predicate", ["holding", "hand_empty"])
@pytest.mark.parametrize(("slack", "expect_held"), [(-EPS, True), (EPS, False)])
def test_holding_distance_edges(
    tabletop: SceneFactory,
    box: BoxFactory,
    holds: Truth,
    vocab: Vocabulary,
    predicate: str,
    slack: float,
    expect_held: bool,
) -> None:
    scene = _grasp(tabletop, box, param(vocab, predicate, "grasp_tol") + slack, 0.03)
    if predicate == "holding":
        assert holds(scene, "holding", "a") is expect_held
    else:
        assert holds(scene, "hand_empty") is not expect_held


@pytest.mark.parametrize("predicate", ["holding", "hand_empty"])
@pytest.mark.parametrize(("slack", "expect_held"), [(-EPS, True), (EPS, False)])
def test_holding_width_edges(
    tabletop: SceneFactory,
    box: BoxFactory,
    holds: Truth,
    vocab: Vocabulary,
    predicate: str,
    slack: float,
    expect_held: bool,
) -> None:
    scene = _grasp(tabletop, box, 0.0, 2 * H + param(vocab, predicate, "width_margin") + slack)
    if predicate == "holding":
        assert holds(scene, "holding", "a") is expect_held
    else:
        assert holds(scene, "hand_empty") is not expect_held


def test_holding_measures_the_horizontal_extent_as_the_object_stands(
    tabletop: SceneFactory, box: BoxFactory, holds: Truth, quat: Quat
) -> None:
    size = (0.02, 0.06, 0.04)  # standing: 2 x 6 cm across; tipped about y: 6 x 4 cm across

    def grasp(quaternion: tuple[float, float, float, float]) -> SceneArrays:
        a = box("block", 0.5, 0.0, 0.2, size=size, quaternion=quaternion)
        return tabletop({"a": a}, gripper_position=(0.5, 0.0, 0.2), gripper_width=0.03)

    assert not holds(grasp((0.0, 0.0, 0.0, 1.0)), "holding", "a")
    assert holds(grasp(quat("y", 90.0)), "holding", "a")


def test_hand_empty_without_movables(tabletop: SceneFactory, holds: Truth) -> None:
    assert holds(tabletop({}, gripper_width=0.0), "hand_empty")


# --- in_region, in_sink, on_stove, in_bin ---------------------------------------------------------

REGION = {"size": (0.2, 0.2, 0.002)}  # a 20 x 20 cm mat, 2 mm thick, top at z = 0.002


def test_in_region_both_ways(tabletop: SceneFactory, box: BoxFactory, holds: Truth) -> None:
    scene = tabletop(
        {
            "a": box("block", 0.4, 0.3, 0.002 + H),
            "b": box("block", 0.4, -0.3),
            "r": box("region", 0.4, 0.3, **REGION),
        }
    )
    assert holds(scene, "in_region", "a", "r")
    assert not holds(scene, "in_region", "b", "r")


@pytest.mark.parametrize(("slack", "expect"), [(-EPS, True), (EPS, False)])
def test_in_region_edges(
    tabletop: SceneFactory,
    box: BoxFactory,
    holds: Truth,
    vocab: Vocabulary,
    slack: float,
    expect: bool,
) -> None:
    z_tol, margin = param(vocab, "in_region", "z_tol"), param(vocab, "in_region", "xy_margin")
    region = box("region", 0.4, 0.3, **REGION)
    lifted = box("block", 0.4, 0.3, 0.002 + H + z_tol + slack)
    beside = box("block", 0.4 + 0.1 + margin + slack, 0.3, 0.002 + H)
    assert holds(tabletop({"a": lifted, "r": region}), "in_region", "a", "r") is expect
    assert holds(tabletop({"a": beside, "r": region}), "in_region", "a", "r") is expect


CONTAINERS = [("in_sink", "sink"), ("in_bin", "bin")]
BASIN = {"size": (0.3, 0.3, 0.15)}  # centred at (0.6, -0.3, 0.075): z from 0 to 0.15


@pytest.mark.parametrize(("predicate", "fixture"), CONTAINERS)
def test_containers_both_ways_and_only_their_own_type(
    tabletop: SceneFactory, box: BoxFactory, holds: Truth, predicate: str, fixture: str
) -> None:
    other = "bin" if fixture == "sink" else "sink"
    scene = tabletop(
        {
            "a": box("food", 0.6, -0.3, 0.05),
            "b": box("food", 0.2, 0.3),
            "c": box("food", 0.2, -0.3, 0.05),
            "f": box(fixture, 0.6, -0.3, 0.075, **BASIN),
            "g": box(other, 0.2, -0.3, 0.075, **BASIN),
        }
    )
    assert holds(scene, predicate, "a")
    assert not holds(scene, predicate, "b")
    assert not holds(scene, predicate, "c")  # inside the other kind of container


@pytest.mark.parametrize(("predicate", "fixture"), CONTAINERS)
@pytest.mark.parametrize(("slack", "expect"), [(-EPS, True), (EPS, False)])
def test_container_edges(
    tabletop: SceneFactory,
    box: BoxFactory,
    holds: Truth,
    vocab: Vocabulary,
    predicate: str,
    fixture: str,
    slack: float,
    expect: bool,
) -> None:
    z_tol, margin = param(vocab, predicate, "z_tol"), param(vocab, predicate, "xy_margin")
    basin = box(fixture, 0.6, -0.3, 0.075, **BASIN)
    cases = [
        box("food", 0.6, -0.3, 0.15 + z_tol + slack),  # centre just over the rim
        box("food", 0.6, -0.3, 0.0 - slack),  # centre just at the bottom
        box("food", 0.6 + 0.15 + margin + slack, -0.3, 0.05),  # centre just at the wall
    ]
    for a in cases:
        assert holds(tabletop({"a": a, "f": basin}), predicate, "a") is expect


STOVE = {"size": (0.3, 0.3, 0.05)}  # centred at (0.3, 0.4, 0.025): top at z = 0.05


def test_on_stove_both_ways(tabletop: SceneFactory, box: BoxFactory, holds: Truth) -> None:
    scene = tabletop(
        {
            "a": box("food", 0.3, 0.4, 0.05 + H),
            "b": box("food", 0.7, 0.4),
            "c": box("food", 0.3, 0.4, 0.025),  # inside the stove's box is not on it
            "s": box("stove", 0.3, 0.4, 0.025, **STOVE),
        }
    )
    assert holds(scene, "on_stove", "a")
    assert not holds(scene, "on_stove", "b")
    assert not holds(scene, "on_stove", "c")


@pytest.mark.parametrize(("slack", "expect"), [(-EPS, True), (EPS, False)])
def test_on_stove_edges(
    tabletop: SceneFactory,
    box: BoxFactory,
    holds: Truth,
    vocab: Vocabulary,
    slack: float,
    expect: bool,
) -> None:
    z_tol, margin = param(vocab, "on_stove", "z_tol"), param(vocab, "on_stove", "xy_margin")
    stove = box("stove", 0.3, 0.4, 0.025, **STOVE)
    lifted = box("food", 0.3, 0.4, 0.05 + H + z_tol + slack)
    beside = box("food", 0.3, 0.4 + 0.15 + margin + slack, 0.05 + H)
    assert holds(tabletop({"a": lifted, "s": stove}), "on_stove", "a") is expect
    assert holds(tabletop({"a": beside, "s": stove}), "on_stove", "a") is expect


# --- properties -----------------------------------------------------------------------------------

# (predicate, property, parameter, object type, true at the threshold itself)
PROPERTY_PREDICATES = [
    ("cleaned", "dirt", "max_dirt", "plate", False),
    ("cooked", "temperature", "min_temperature", "food", True),
    ("labeled", "label", "min_label", "block", True),
    ("drawn", "ink", "min_ink", "paper", True),
]


@pytest.mark.parametrize(("predicate", "prop", "name", "type_", "at"), PROPERTY_PREDICATES)
def test_property_thresholds(
    tabletop: SceneFactory,
    box: BoxFactory,
    holds: Truth,
    vocab: Vocabulary,
    predicate: str,
    prop: str,
    name: str,
    type_: str,
    at: bool,
) -> None:
    threshold = param(vocab, predicate, name)

    def truth(value: float) -> bool:
        return holds(tabletop({"a": box(type_, 0.5, 0.0, **{prop: value})}), predicate, "a")

    assert truth(threshold) is at
    assert truth(threshold - EPS) is not at
    assert truth(threshold + EPS) is at
    moved = vocab.with_params(predicate, **{name: threshold + 10 * EPS})
    scene = tabletop({"a": box(type_, 0.5, 0.0, **{prop: threshold + 5 * EPS})})
    assert holds(scene, predicate, "a", vocabulary=moved) is not at


@pytest.mark.parametrize(("predicate", "prop", "name", "type_", "at"), PROPERTY_PREDICATES)
def test_missing_property_is_false(
    tabletop: SceneFactory,
    box: BoxFactory,
    holds: Truth,
    predicate: str,
    prop: str,
    name: str,
    type_: str,
    at: bool,
) -> None:
    # "b" carries the property, "a" does not: its value is NaN.
    scene = tabletop({"a": box(type_, 0.5, 0.0), "b": box(type_, 0.3, 0.0, **{prop: 0.0})})
    assert np.isnan(scene.property(prop)[0, scene.index("a")])
    assert not holds(scene, predicate, "a")
    assert not holds(tabletop({"a": box(type_, 0.5, 0.0)}), predicate, "a")


# --- smaller, on_peg ------------------------------------------------------------------------------


@pytest.mark.parametrize(("slack", "expect"), [(EPS, True), (-EPS, False)])
def test_smaller_edges(
    tabletop: SceneFactory,
    box: BoxFactory,
    holds: Truth,
    vocab: Vocabulary,
    slack: float,
    expect: bool,
) -> None:
    side = 0.04 + param(vocab, "smaller", "margin") + slack
    scene = tabletop({"a": box("disk", 0.3, 0.0), "b": box("disk", 0.6, 0.0, size=(side,) * 3)})
    assert holds(scene, "smaller", "a", "b") is expect
    assert not holds(scene, "smaller", "b", "a")


def test_smaller_compares_horizontal_extents_only(
    tabletop: SceneFactory, box: BoxFactory, holds: Truth
) -> None:
    tall_thin = box("disk", 0.3, 0.0, size=(0.04, 0.03, 0.3))
    flat_wide = box("disk", 0.6, 0.0, size=(0.02, 0.06, 0.01))
    scene = tabletop({"a": tall_thin, "b": flat_wide})
    assert holds(scene, "smaller", "a", "b")


PEG = {"size": (0.1, 0.1, 0.01)}  # the base, centred at (0.5, 0.2, 0.005): top at z = 0.01
DISK = {"size": (0.06, 0.06, 0.01)}


def test_on_peg_both_ways(tabletop: SceneFactory, box: BoxFactory, holds: Truth) -> None:
    scene = tabletop(
        {
            "d": box("disk", 0.5, 0.2, 0.025, size=(0.06, 0.06, 0.03)),  # bottom 0.01, top 0.04
            "e": box("disk", 0.8, 0.2, 0.005, **DISK),
            "f": box("disk", 0.5, 0.2, 0.045, **DISK),  # bottom 0.04: on d
            "p": box("peg", 0.5, 0.2, 0.005, **PEG),
        }
    )
    assert holds(scene, "on_peg", "d", "p")
    assert holds(scene, "on_peg", "f", "p")  # higher up the stick, on d
    assert holds(scene, "on", "d", "p")  # a peg is a support: its base carries d
    assert not holds(scene, "on", "f", "p")
    assert not holds(scene, "on_peg", "e", "p")


@pytest.mark.parametrize(("slack", "expect"), [(-EPS, True), (EPS, False)])
def test_on_peg_edges(
    tabletop: SceneFactory,
    box: BoxFactory,
    holds: Truth,
    vocab: Vocabulary,
    slack: float,
    expect: bool,
) -> None:
    peg = box("peg", 0.5, 0.2, 0.005, **PEG)
    d = (param(vocab, "on_peg", "radius_tol") + slack) / sqrt(2.0)  # diagonal: a radius, not a box
    off_axis = box("disk", 0.5 + d, 0.2 + d, 0.015, **DISK)
    height = param(vocab, "on_peg", "height")
    at_top = box("disk", 0.5, 0.2, 0.01 + height + slack + 0.005, **DISK)  # bottom by the tip
    z_tol = param(vocab, "on_peg", "z_tol")
    sunk = box("disk", 0.5, 0.2, 0.01 - z_tol - slack + 0.005, **DISK)  # bottom into the base
    assert holds(tabletop({"d": off_axis, "p": peg}), "on_peg", "d", "p") is expect
    assert holds(tabletop({"d": at_top, "p": peg}), "on_peg", "d", "p") is expect
    assert holds(tabletop({"d": sunk, "p": peg}), "on_peg", "d", "p") is expect


# --- distractors ----------------------------------------------------------------------------------


@pytest.mark.parametrize(("slack", "expect"), [(-EPS, True), (EPS, False)])
def test_near_edges(
    tabletop: SceneFactory,
    box: BoxFactory,
    holds: Truth,
    vocab: Vocabulary,
    slack: float,
    expect: bool,
) -> None:
    d = (param(vocab, "near", "max_distance") + slack) / sqrt(3.0)
    scene = tabletop({"a": box("block", 0.3, 0.0, 0.1), "b": box("block", 0.3 + d, d, 0.1 + d)})
    assert holds(scene, "near", "a", "b") is expect
    assert holds(scene, "near", "b", "a") is expect


@pytest.mark.parametrize(("slack", "expect"), [(EPS, True), (-EPS, False)])
def test_left_of_and_in_front_of_edges(
    tabletop: SceneFactory,
    box: BoxFactory,
    holds: Truth,
    vocab: Vocabulary,
    slack: float,
    expect: bool,
) -> None:
    dy = param(vocab, "left_of", "margin") + slack
    dx = param(vocab, "in_front_of", "margin") + slack
    left = tabletop({"a": box("block", 0.5, dy), "b": box("block", 0.5, 0.0)})
    front = tabletop({"a": box("block", 0.5 - dx, 0.0), "b": box("block", 0.5, 0.0)})
    assert holds(left, "left_of", "a", "b") is expect
    assert not holds(left, "left_of", "b", "a")
    assert not holds(left, "in_front_of", "a", "b")
    assert holds(front, "in_front_of", "a", "b") is expect
    assert not holds(front, "in_front_of", "b", "a")
    assert not holds(front, "left_of", "a", "b")


def test_above_needs_no_contact(tabletop: SceneFactory, box: BoxFactory, holds: Truth) -> None:
    scene = tabletop({"a": box("block", 0.51, 0.0, 0.5), "b": box("block", 0.5, 0.0)})
    assert holds(scene, "above", "a", "b")
    assert not holds(scene, "above", "b", "a")
    assert not holds(scene, "on", "a", "b")


@pytest.mark.parametrize(("slack", "expect"), [(-EPS, True), (EPS, False)])
def test_above_edges(
    tabletop: SceneFactory,
    box: BoxFactory,
    holds: Truth,
    vocab: Vocabulary,
    slack: float,
    expect: bool,
) -> None:
    sunk = 3 * H - param(vocab, "above", "z_tol") - slack  # a's bottom just over / under the limit
    beside = 2 * H + slack  # footprints just overlap / just apart
    low = tabletop({"a": box("block", 0.5, 0.0, sunk), "b": box("block", 0.5, 0.0)})
    aside = tabletop({"a": box("block", 0.5 + beside, 0.0, 0.5), "b": box("block", 0.5, 0.0)})
    assert holds(low, "above", "a", "b") is expect
    assert holds(aside, "above", "a", "b") is expect


@pytest.mark.parametrize("axis", ["x", "y"])
@pytest.mark.parametrize(("slack", "expect"), [(-EPS, True), (EPS, False)])
def test_upright_edges(
    tabletop: SceneFactory,
    box: BoxFactory,
    holds: Truth,
    vocab: Vocabulary,
    quat: Quat,
    axis: str,
    slack: float,
    expect: bool,
) -> None:
    angle = param(vocab, "upright", "max_angle_deg") + slack * 100  # 0.01°
    scene = tabletop({"a": box("pen", 0.5, 0.0, 0.1, quaternion=quat(axis, angle))})
    assert holds(scene, "upright", "a") is expect


def test_upright_is_false_upside_down(
    tabletop: SceneFactory, box: BoxFactory, holds: Truth, quat: Quat
) -> None:
    assert holds(tabletop({"a": box("pen", 0.5, 0.0, quaternion=quat("z", 170.0))}), "upright", "a")
    assert not holds(
        tabletop({"a": box("pen", 0.5, 0.0, quaternion=quat("x", 180.0))}), "upright", "a"
    )


@pytest.mark.parametrize("axis", [0, 1, 2])
@pytest.mark.parametrize(("slack", "expect"), [(-EPS, True), (EPS, False)])
def test_touching_edges(
    tabletop: SceneFactory,
    box: BoxFactory,
    holds: Truth,
    vocab: Vocabulary,
    axis: int,
    slack: float,
    expect: bool,
) -> None:
    shift = [0.5, 0.0, 0.3]
    shift[axis] += 2 * H + param(vocab, "touching", "max_gap") + slack
    scene = tabletop({"a": box("block", 0.5, 0.0, 0.3), "b": box("block", *shift)})
    assert holds(scene, "touching", "a", "b") is expect
    assert holds(scene, "touching", "b", "a") is expect


def test_touching_uses_rotated_extents_and_counts_overlap(
    tabletop: SceneFactory, box: BoxFactory, holds: Truth, quat: Quat
) -> None:
    bar = {"size": (0.1, 0.02, 0.04)}
    yawed = {**bar, "quaternion": quat("z", 90.0)}
    # 7 cm apart in y: a flat bar (1 cm half-width) leaves a 4 cm gap, a yawed one (5 cm) none.
    b = box("block", 0.5, 0.07)
    assert not holds(tabletop({"a": box("block", 0.5, 0.0, **bar), "b": b}), "touching", "a", "b")
    assert holds(tabletop({"a": box("block", 0.5, 0.0, **yawed), "b": b}), "touching", "a", "b")
    overlap = tabletop({"a": box("block", 0.5, 0.0), "b": box("block", 0.51, 0.0)})
    assert holds(overlap, "touching", "a", "b")


# --- the classifier contract ----------------------------------------------------------------------


def test_truth_changes_over_time_step_by_step(
    box: BoxFactory, tabletop: SceneFactory, timeline: Timeline
) -> None:
    stove = box("stove", 0.3, 0.4, 0.025, **STOVE)
    sink = box("sink", 0.7, -0.3, 0.075, **BASIN)
    b = box("block", 0.5, 0.0)

    def step(a: ObjectState, gripper: tuple[float, float, float], width: float) -> SceneArrays:
        objects = {"a": a, "b": b, "s": stove, "w": sink}
        return tabletop(objects, gripper_position=gripper, gripper_width=width)

    scene = SceneArrays.concat(
        [
            step(box("food", 0.2, 0.0, temperature=20.0), (0.5, 0.0, 0.5), 0.08),  # on the table
            step(box("food", 0.2, 0.0, 0.3, temperature=20.0), (0.2, 0.0, 0.3), 0.035),  # held
            step(box("food", 0.5, 0.0, 3 * H, temperature=20.0), (0.5, 0.0, 0.5), 0.08),  # on b
            step(box("food", 0.3, 0.4, 0.05 + H, temperature=90.0), (0.5, 0.0, 0.5), 0.08),  # stove
            step(box("food", 0.7, -0.3, 0.05, temperature=90.0), (0.5, 0.0, 0.5), 0.08),  # sink
        ]
    )
    assert timeline(scene, "on_table", "a") == [True, False, False, False, False]
    assert timeline(scene, "holding", "a") == [False, True, False, False, False]
    assert timeline(scene, "hand_empty") == [True, False, True, True, True]
    assert timeline(scene, "on", "a", "b") == [False, False, True, False, False]
    assert timeline(scene, "clear", "b") == [True, True, False, True, True]
    assert timeline(scene, "on_stove", "a") == [False, False, False, True, False]
    assert timeline(scene, "in_sink", "a") == [False, False, False, False, True]
    assert timeline(scene, "cooked", "a") == [False, False, False, True, True]
    assert timeline(scene, "on_table", "b") == [True] * 5


def _step(scene: SceneArrays, t: int) -> SceneArrays:
    return SceneArrays(
        names=scene.names,
        types=scene.types,
        sizes=scene.sizes,
        positions=scene.positions[t : t + 1],
        quaternions=scene.quaternions[t : t + 1],
        gripper_position=scene.gripper_position[t : t + 1],
        gripper_quaternion=scene.gripper_quaternion[t : t + 1],
        gripper_width=scene.gripper_width[t : t + 1],
        properties={k: v[t : t + 1] for k, v in scene.properties.items()},
    )


def test_vectorized_evaluation_equals_step_by_step(vocab: Vocabulary) -> None:
    rng = np.random.default_rng(7)
    steps = 40
    names = ("a", "b", "c", "d", "e", "f", "g", "h", "i")
    types = ("block", "food", "disk", "paper", "table", "sink", "stove", "region", "peg")
    n = len(names)
    # Poses clustered so that every relation is sometimes true and sometimes false.
    positions = rng.uniform(-0.05, 0.05, (steps, n, 3)) + np.array([0.5, 0.0, 0.04])
    quats = np.tile([0.0, 0.0, 0.0, 1.0], (steps, n, 1)) + rng.normal(0, 0.1, (steps, n, 4))
    scene = SceneArrays(
        names=names,
        types=types,
        sizes=rng.uniform(0.02, 0.08, (n, 3)),
        positions=positions,
        quaternions=quats,
        gripper_position=positions[:, 0] + rng.uniform(-0.03, 0.03, (steps, 3)),
        gripper_quaternion=np.tile([1.0, 0.0, 0.0, 0.0], (steps, 1)),
        gripper_width=rng.uniform(0.0, 0.08, steps),
        properties={
            "dirt": rng.uniform(0, 0.2, (steps, n)),
            "temperature": rng.uniform(50, 90, (steps, n)),
            "ink": rng.uniform(0, 1, (steps, n)),
            "label": np.where(rng.uniform(0, 1, (steps, n)) < 0.3, np.nan, 0.6),
        },
    )
    whole = vocab.evaluate(scene)
    assert set(whole) == set(vocab.predicate_names)
    for t in range(steps):
        single = vocab.evaluate(_step(scene, t))
        for name, series in whole.items():
            assert single[name].groundings == series.groundings
            np.testing.assert_array_equal(single[name].values[0], series.values[t], err_msg=name)
    # The comparison above saw answers that change over time, for most predicates.
    changing = [
        name
        for name, series in whole.items()
        if np.any(series.values.any(axis=0) & ~series.values.all(axis=0))
    ]
    assert len(changing) >= 12, changing


def test_classifier_output_is_checked(
    vocab: Vocabulary, tabletop: SceneFactory, box: BoxFactory
) -> None:
    scene = tabletop({"a": box("block", 0.5, 0.0), "b": box("block", 0.3, 0.0)})
    spec = vocab.spec("on")
    with pytest.raises(LogicError, match="expected"):
        spec.evaluate(scene, np.array([1, 2]))
    with pytest.raises(LogicError, match="indices must lie"):
        spec.evaluate(scene, np.array([[1, 3]]))
    assert spec.evaluate(scene, np.zeros((0, 2), dtype=np.intp)).shape == (1, 0)

    broken = type(spec)(spec.predicate, lambda scene, args: np.zeros(3), {}, "broken")
    with pytest.raises(LogicError, match="returned"):
        broken.evaluate(scene, np.array([[1, 2]]))
