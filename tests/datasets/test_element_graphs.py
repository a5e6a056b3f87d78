"""Element graphs: descriptors by generic types, the object–atom graph, element features."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from torch_geometric.loader import DataLoader

from dominfer.datasets.element_graphs import (
    ACTION_DEMO,
    ACTION_FEATURES,
    ACTION_PROBLEM,
    EDGE_FEATURES,
    NODE_FEATURES,
    PREDICATE_DEMO,
    PREDICATE_FEATURES,
    PREDICATE_PROBLEM,
    SIGNATURE_FEATURES,
    DemoTrace,
    check_generic_types,
    element_graphs,
    generic_roots,
    signature_descriptor,
    type_descriptor,
)
from dominfer.datasets.graphs import label_vectors
from dominfer.errors import DatasetError
from dominfer.ingest.atoms.trajectory import TrajectoryStep
from dominfer.logic.action import Action, GroundAction
from dominfer.logic.atoms import Atom, Predicate
from dominfer.logic.classifiers import PredicateSpec
from dominfer.logic.terms import Parameter, Type, TypeHierarchy
from dominfer.logic.vocabulary import Vocabulary

VOCAB = Vocabulary.default()
OBJECTS = [("table", "table"), ("a", "block"), ("b", "block")]


def atoms(*texts: str) -> frozenset[Atom]:
    return frozenset(Atom.parse(t) for t in texts)


def _never(scene: object, args: np.ndarray) -> np.ndarray:
    """Never holds (a plugin's predicate, for the tests)."""
    return np.zeros((1, len(args)), dtype=np.bool_)


def extended() -> Vocabulary:
    """The default vocabulary plus a plugin's type ``mug`` (a movable), predicate
    ``filled(mug)`` and action ``pour(mug, sink)``."""
    types = TypeHierarchy((*VOCAB.types.types, Type("mug", "movable")))
    filled = PredicateSpec(Predicate("filled", (Parameter("m", "mug"),)), _never)
    pour = Action("pour", (Parameter("m", "mug"), Parameter("s", "sink")))
    return Vocabulary(types, (*VOCAB.specs, filled), (*VOCAB.actions, pour))


def _column(names: tuple[str, ...], part: str, offset: int = len(SIGNATURE_FEATURES)) -> int:
    return offset + names.index(part)


def test_types_are_described_by_their_generic_ancestors_never_their_names() -> None:
    types = extended().types
    assert type_descriptor(types, "block") == type_descriptor(types, "mug") == [0, 1, 1, 0, 1]
    assert type_descriptor(types, "movable") == [0, 1, 1, 0, 0]
    assert type_descriptor(types, "peg") == [0, 1, 0, 0, 1]  # a support, not a movable
    assert type_descriptor(types, "sink") == [0, 0, 0, 1, 1]
    assert type_descriptor(types, "object") == [1, 0, 0, 0, 0]
    on = signature_descriptor(types, ("movable", "support"))
    assert len(on) == len(SIGNATURE_FEATURES) and on[2] == 1  # arity 2
    assert on[-2:] == [0.0, 1.0]  # different types, one below the other
    assert signature_descriptor(types, ())[:4] == [1, 0, 0, 0]


def test_only_types_under_the_generic_roots_can_be_described() -> None:
    roots = generic_roots(VOCAB.types)
    assert roots["movable"] == ("movable", "support", "object")
    check_generic_types(extended().types, roots)
    robot = TypeHierarchy((*VOCAB.types.types, Type("robot", "object")))
    with pytest.raises(DatasetError, match="type 'robot' descends from none of the generic"):
        check_generic_types(robot, roots)
    moved = TypeHierarchy(
        (*(t for t in VOCAB.types.types if t.name != "movable"), Type("movable", "fixture"))
    )
    with pytest.raises(DatasetError, match="generic type 'movable'"):
        check_generic_types(moved, roots)


def test_the_graph_has_a_node_per_object_and_atom_and_edges_by_argument() -> None:
    initial = atoms("on(a,b)", "on_table(b)", "hand_empty()")
    goal = atoms("on(a,b)", "clear(a)")
    g = element_graphs(OBJECTS, initial, goal, VOCAB)
    assert g.x.shape == (3 + 4, NODE_FEATURES)  # clear(a), hand_empty(), on(a,b), on_table(b)
    assert g.atom_of[:3].tolist() == [-1, -1, -1]
    names = [VOCAB.predicate_names[i] for i in g.atom_of[3:]]
    assert names == ["clear", "hand_empty", "on", "on_table"]
    on = 3 + names.index("on")
    assert g.x[on, -2:].tolist() == [1.0, 1.0]  # holds initially and in the goal
    assert g.x[3 + names.index("clear"), -2:].tolist() == [0.0, 1.0]
    edges = {
        (int(s), int(t)): tuple(a.tolist())
        for s, t, a in zip(g.edge_index[0], g.edge_index[1], g.edge_attr, strict=True)
    }
    assert edges[(1, on)] == (1.0, 0.0, 1.0, 0.0, 0.0)  # a is on's first argument
    assert edges[(on, 2)] == (0.0, 1.0, 0.0, 1.0, 0.0)  # b its second
    assert g.edge_attr.shape == (2 * 4, EDGE_FEATURES)  # hand_empty has no arguments
    stack = VOCAB.action_names.index("stack")
    assert g.fits[:3, stack].tolist() == [[0.0, 0.0], [1.0, 1.0], [1.0, 1.0]]  # table: neither
    assert g.f_p.shape == (len(VOCAB.predicate_names), PREDICATE_FEATURES)
    assert g.f_a.shape == (len(VOCAB.action_names), ACTION_FEATURES)
    assert not g.labelled


def test_the_problem_features_say_what_the_goal_and_the_initial_state_state() -> None:
    g = element_graphs(OBJECTS, atoms("on_table(a)", "on_table(b)"), atoms("on(a,b)"), VOCAB)
    row = {n: g.f_p[i] for i, n in enumerate(VOCAB.predicate_names)}

    def feature(name: str, part: str) -> float:
        return float(row[name][_column(PREDICATE_PROBLEM, part)])

    assert feature("on", "goal") == 1 and feature("on", "initial") == 0
    assert feature("on", "goal_changes") == 1 and feature("on", "goal_objects") == pytest.approx(
        2 / 3
    )
    assert feature("on_table", "initial") == 1 and feature("on_table", "initial_density") == 1
    assert feature("drawn", "groundable") == 0  # no paper in the scene
    assert feature("on_peg", "goal_fits_arg1") == 1 and feature("on_peg", "goal_fits_arg2") == 0
    assert g.f_p[:, len(SIGNATURE_FEATURES) + len(PREDICATE_PROBLEM)].sum() == 0  # no demo
    draw = g.f_a[VOCAB.action_names.index("draw")]
    assert draw[_column(ACTION_PROBLEM, "groundable")] == 0


def test_the_demo_features_say_what_the_demonstration_did() -> None:
    start = atoms("on_table(a)", "on_table(b)", "hand_empty()", "near(a,b)")
    held = atoms("holding(a)", "on_table(b)")
    end = atoms("on(a,b)", "on_table(b)", "hand_empty()")
    steps = (
        TrajectoryStep(GroundAction("pick", ("a",)), 0, 1, start, held),
        TrajectoryStep(GroundAction("stack", ("a", "b")), 1, 2, held, end),
    )
    g = element_graphs(OBJECTS, start, atoms("on(a,b)"), VOCAB, (DemoTrace(tuple(OBJECTS), steps),))
    offset = len(SIGNATURE_FEATURES) + len(PREDICATE_PROBLEM)
    row = {n: g.f_p[i] for i, n in enumerate(VOCAB.predicate_names)}

    def feature(name: str, part: str) -> float:
        return float(row[name][_column(PREDICATE_DEMO, part, offset)])

    assert feature("holding", "added") == feature("holding", "deleted") == 1
    assert feature("holding", "effect") == 1 and feature("holding", "changes") == 1
    assert feature("hand_empty", "precondition") == 1  # before pick: nullary, over no object
    assert feature("near", "deleted") == 1 and feature("near", "effect") == 0  # b: no argument
    assert feature("near", "start_to_end") == 1 and feature("cleaned", "changes") == 0
    assert feature("cleaned", "demo") == 1
    offset = len(SIGNATURE_FEATURES) + len(ACTION_PROBLEM)
    rows = {n: g.f_a[i] for i, n in enumerate(VOCAB.action_names)}

    def act(name: str, part: str) -> float:
        return float(rows[name][_column(ACTION_DEMO, part, offset)])

    assert act("pick", "demonstrated") == 1 and act("pick", "share") == 0.5
    assert act("stack", "adds_goal") == 1 and act("pick", "adds_goal") == 0
    assert act("push", "demonstrated") == 0 and act("push", "signature_demonstrated") == 1
    assert act("draw", "fits_changes") == 0 and act("stack", "fits_changes") == 1


def test_a_new_element_adds_a_row_and_changes_no_other() -> None:
    big = extended()
    initial, goal = atoms("on_table(a)", "on_table(b)"), atoms("on(a,b)")
    g = element_graphs(OBJECTS, initial, goal, VOCAB)
    h = element_graphs(OBJECTS, initial, goal, big)
    keep_p = [big.predicate_names.index(n) for n in VOCAB.predicate_names]
    keep_a = [big.action_names.index(n) for n in VOCAB.action_names]
    assert torch.equal(h.f_p[keep_p], g.f_p) and torch.equal(h.f_a[keep_a], g.f_a)
    assert torch.equal(h.x, g.x) and torch.equal(h.edge_index, g.edge_index)
    assert h.f_p.shape[0] == g.f_p.shape[0] + 1 and h.f_a.shape[0] == g.f_a.shape[0] + 1
    # a mug in the scene is a movable like a block: its node reads the same
    mug = element_graphs([*OBJECTS, ("m", "mug")], initial, atoms("filled(m)"), big)
    assert torch.equal(mug.x[3, :6], g.x[1, :6])
    filled = big.predicate_names.index("filled")
    assert mug.f_p[filled, _column(PREDICATE_PROBLEM, "goal")] == 1


def test_graphs_batch_with_their_labels() -> None:
    y_p, y_a = label_vectors(["on"], ["stack"], VOCAB)
    pairs = [
        element_graphs(OBJECTS, atoms("on_table(a)"), atoms("on(a,b)"), VOCAB, (), y_p, y_a),
        element_graphs(OBJECTS[:2], atoms("hand_empty()"), atoms("clear(a)"), VOCAB, (), y_p, y_a),
    ]
    batch = next(iter(DataLoader(pairs, batch_size=2)))
    p, a = len(VOCAB.predicate_names), len(VOCAB.action_names)
    assert batch.f_p.shape == (2 * p, PREDICATE_FEATURES) and batch.y_p.shape == (2, p)
    assert batch.f_a.shape == (2 * a, ACTION_FEATURES) and batch.y_a.shape == (2, a)
    assert batch.fits.shape == (batch.num_nodes, a, 2) and batch.atom_of.shape == (batch.num_nodes,)
    first = pairs[0].num_nodes
    assert int(batch.edge_index[:, pairs[0].edge_index.shape[1] :].min()) >= first
    assert batch.labelled.tolist() == [True, True]


def test_bad_input_is_refused() -> None:
    with pytest.raises(DatasetError, match="outside the vocabulary"):
        element_graphs(OBJECTS, atoms("glued(a,b)"), frozenset(), VOCAB)
    with pytest.raises(DatasetError, match="not in the scene"):
        element_graphs(OBJECTS, atoms("on(a,zz)"), frozenset(), VOCAB)
    with pytest.raises(DatasetError, match="not in the vocabulary"):
        element_graphs([("a", "spaceship")], frozenset(), frozenset(), VOCAB)
    y_p, _ = label_vectors([], [], VOCAB)
    with pytest.raises(DatasetError, match="both label vectors"):
        element_graphs(OBJECTS, frozenset(), frozenset(), VOCAB, (), y_p)
    with pytest.raises(DatasetError, match="would overwrite"):
        element_graphs(OBJECTS, frozenset(), frozenset(), VOCAB, (), x=1)
