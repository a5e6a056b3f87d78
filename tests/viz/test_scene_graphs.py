"""Scene graphs in the overlay: the estimator's input pair and the demonstration's states."""

from __future__ import annotations

from collections import Counter
from pathlib import Path

import pytest

from dominfer.inference.priors import DemoStates, demo_goal
from dominfer.ingest import IngestResult
from dominfer.log_format import SceneInfo, SceneObject
from dominfer.logic.atoms import Atom
from dominfer.viz.blueprint import ATOMS_DOCUMENT, GOAL_GRAPH, INITIAL_GRAPH, STATE_GRAPH
from dominfer.viz.inference_overlay import OverlaySummary, goal_predicates, read_report
from dominfer.viz.log_recording import LOG_TIMELINE
from dominfer.viz.recording import write_overlay
from dominfer.viz.scene_graphs import scene_graph

from .conftest import Rrd, read_rrd


def _edges(state: frozenset[Atom]) -> Counter[tuple[str, str]]:
    return Counter(a.objects for a in state if len(a.objects) == 2)


def _read_edges(rrd: Rrd, entity: str, *, static: bool) -> list[Counter[tuple[str, str]]]:
    rows = rrd.column(entity, "GraphEdges:edges", static=static)
    return [Counter((e["first"], e["second"]) for e in row) for row in rows]


@pytest.fixture(scope="module")
def overlay(
    stacking_log: Path, report_path: Path, tmp_path_factory: pytest.TempPathFactory
) -> tuple[OverlaySummary, Rrd]:
    out = tmp_path_factory.mktemp("graphs") / "overlay.rrd"
    return write_overlay(stacking_log, report_path, out), read_rrd(out)


def test_a_state_is_one_node_per_object_and_one_edge_per_binary_atom() -> None:
    scene = SceneInfo(
        (
            SceneObject("a", "block", (0.04, 0.04, 0.04), (1.0, 0.0, 0.0, 1.0)),
            SceneObject("b", "block", (0.04, 0.04, 0.04)),
            SceneObject("t", "table", (1.0, 1.0, 0.1), fixture=True),
        )
    )
    state = frozenset(
        {
            Atom("on", ("a", "b")),
            Atom("near", ("b", "a")),
            Atom("clear", ("a",)),
            Atom("on_table", ("b",)),
            Atom("between", ("a", "b", "t")),
            Atom("hand_empty", ()),
        }
    )
    graph = scene_graph(scene, state)
    assert graph.nodes == ("a", "b", "t")
    assert graph.labels == ("a (block)\nclear", "b (block)\non_table", "t (table)")
    assert graph.colors[0] == (255, 0, 0, 255)
    assert Counter(graph.edges) == Counter(
        [("a", "b"), ("b", "a"), ("a", "b"), ("a", "t"), ("b", "t")]  # on, near, between ×3
    )
    assert [str(a) for a in graph.edge_atoms].count("between(a,b,t)") == 3
    assert graph.nullary == (Atom("hand_empty", ()),)


def test_the_estimators_input_graphs_of_the_demonstration(
    overlay: tuple[OverlaySummary, Rrd], ingested: IngestResult, report_path: Path
) -> None:
    _, rrd = overlay
    scene, trajectory = ingested.log.scene, ingested.trajectory
    initial = trajectory.initial_state
    for entity in (INITIAL_GRAPH, GOAL_GRAPH):
        assert rrd.column(entity, "GraphNodes:node_ids", static=True) == [list(scene.names)]
    assert _read_edges(rrd, INITIAL_GRAPH, static=True) == [_edges(initial)]
    assert sum(_edges(initial).values()) > 0
    objects = tuple((o.name, o.type) for o in scene.objects)
    demo = DemoStates(objects, initial, trajectory.final_state)
    predicates = goal_predicates(read_report(report_path))
    assert predicates  # the goal is the final state's atoms of the validation goals' predicates
    goal = demo_goal(demo, predicates)
    assert _read_edges(rrd, GOAL_GRAPH, static=True) == [_edges(goal)]
    labels = rrd.column(INITIAL_GRAPH, "GraphNodes:labels", static=True)[0]
    for name, label in zip(scene.names, labels, strict=True):
        unary = {a.predicate for a in initial if a.objects == (name,)}
        assert set(label.splitlines()[1:]) == unary
    [[text]] = rrd.column(ATOMS_DOCUMENT, "TextDocument:text", static=True)
    assert all(str(a) in text for a in initial if len(a.objects) == 2)


def test_the_state_before_each_action_is_a_graph_on_the_logs_clock(
    overlay: tuple[OverlaySummary, Rrd], ingested: IngestResult
) -> None:
    summary, rrd = overlay
    steps = ingested.trajectory.steps
    assert summary.states == len(steps) >= 2
    assert rrd.times(STATE_GRAPH, LOG_TIMELINE) == [s.start_ns for s in steps]
    assert _read_edges(rrd, STATE_GRAPH, static=False) == [_edges(s.pre) for s in steps]
    labels = rrd.column(STATE_GRAPH, "GraphNodes:labels", static=False)
    scene = ingested.log.scene
    assert labels == [list(scene_graph(scene, s.pre).labels) for s in steps]
    assert labels[0] != labels[1]  # block0 left the table between the two actions


def test_a_log_that_does_not_ingest_leaves_the_graphs_out_and_says_so(
    report_path: Path, tmp_path: Path
) -> None:
    from mcap.writer import Writer

    log = tmp_path / "empty.mcap"  # an MCAP file without poses or a scene: it does not ingest
    with log.open("wb") as stream:
        writer = Writer(stream)
        writer.start()
        writer.finish()
    summary = write_overlay(log, report_path, tmp_path / "overlay.rrd")
    assert any("scene graphs are left out" in note for note in summary.notes)
    assert summary.states == 0
    rrd = read_rrd(tmp_path / "overlay.rrd")
    assert not any(e.startswith("/inference/scene_graphs") for e in rrd.entities)
    assert "/inference/domain" in rrd.entities
