"""Logical states as scene graphs in Rerun: what the estimators read, and a demonstration's steps.

A state over a scene's objects is drawn as the estimators see it (:mod:`dominfer.datasets.graphs`):
one node per object, labelled with its name, its type and its unary atoms; one directed edge
a → b per binary atom ``p(a, b)`` (an atom of k ≥ 3 objects gives the edges oi → oj, i < j).
Rerun's graph edges carry no labels, so the document beside the graphs names each edge's atom;
atoms without arguments (``hand_empty``) are listed there too. The graphs are built from the
logical states themselves (atoms), not from the estimators' tensors.

Entities of an overlay (:func:`log_demo_graphs`):

- ``/inference/scene_graphs/initial`` and ``…/goal``: the estimator's input pair for the log's
  demonstration (static): its initial state, and its goal as the learned prior reads it (the
  final state's atoms of the predicates the validation goals state;
  :func:`~dominfer.inference.priors.demo_goal`);
- ``/inference/scene_graphs/state``: the state before each action of the demonstration (the
  step's pre-image), on the log's clock ``message_log_time`` at the step's start;
- ``/inference/scene_graphs/atoms``: the document of the graphs' atoms.
"""

from __future__ import annotations

import itertools
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from dominfer.ingest.atoms.trajectory import LogicalTrajectory
from dominfer.log_format import SceneInfo
from dominfer.logic.action import State
from dominfer.logic.atoms import Atom
from dominfer.viz.blueprint import ATOMS_DOCUMENT, GOAL_GRAPH, INITIAL_GRAPH, STATE_GRAPH
from dominfer.viz.log_recording import log_time, rgba8


@dataclass(frozen=True)
class SceneGraph:
    """A logical state as a graph: the nodes (objects, in scene order) with their labels and
    colours, the edges with the atom each stands for, and the atoms of no object."""

    nodes: tuple[str, ...]
    labels: tuple[str, ...]
    colors: tuple[tuple[int, int, int, int], ...]
    edges: tuple[tuple[str, str], ...]
    edge_atoms: tuple[Atom, ...]
    nullary: tuple[Atom, ...]


def scene_graph(scene: SceneInfo, state: State) -> SceneGraph:
    """``state`` over the objects of ``scene`` as a graph (module docstring)."""
    atoms = sorted(state)
    unary: dict[str, list[str]] = {o.name: [] for o in scene.objects}
    edges: list[tuple[str, str]] = []
    edge_atoms: list[Atom] = []
    for atom in atoms:
        if len(atom.objects) == 1 and atom.objects[0] in unary:
            unary[atom.objects[0]].append(atom.predicate)
        elif len(atom.objects) >= 2:
            for a, b in itertools.combinations(atom.objects, 2):
                edges.append((a, b))
                edge_atoms.append(atom)
    labels = tuple("\n".join([f"{o.name} ({o.type})", *unary[o.name]]) for o in scene.objects)
    return SceneGraph(
        scene.names,
        labels,
        tuple(rgba8(o.color) for o in scene.objects),
        tuple(edges),
        tuple(edge_atoms),
        tuple(a for a in atoms if not a.objects),
    )


def log_scene_graph(rec: Any, entity: str, graph: SceneGraph) -> None:
    """``graph`` as static nodes and directed edges on ``entity``."""
    import rerun as rr

    rec.log(
        entity,
        rr.GraphNodes(node_ids=graph.nodes, labels=graph.labels, colors=graph.colors),
        rr.GraphEdges(graph.edges, graph_type="directed"),
        static=True,
    )


def log_state_graphs(
    rec: Any, entity: str, scene: SceneInfo, trajectory: LogicalTrajectory
) -> tuple[SceneGraph, ...]:
    """The pre-image of every step of ``trajectory`` as a graph on ``entity``, at the step's
    start on the log's clock (columns); the graphs, in step order."""
    import rerun as rr

    steps = trajectory.steps
    graphs = tuple(scene_graph(scene, step.pre) for step in steps)
    rec.log(entity, rr.GraphEdges.from_fields(graph_type="directed"), static=True)
    if not steps:
        return graphs
    times = np.array([step.start_ns for step in steps], dtype=np.int64)
    nodes = rr.GraphNodes.columns(
        node_ids=[n for g in graphs for n in g.nodes],
        labels=[label for g in graphs for label in g.labels],
        colors=[c for g in graphs for c in g.colors],
    ).partition([len(g.nodes) for g in graphs])
    edges = rr.GraphEdges.columns(edges=[e for g in graphs for e in g.edges]).partition(
        [len(g.edges) for g in graphs]
    )
    rec.send_columns(entity, indexes=[log_time(times)], columns=[*nodes, *edges])
    return graphs


def atoms_markdown(named: Sequence[tuple[str, SceneGraph]]) -> str:
    """Each graph's edges with their atoms, and its atoms of no object, as markdown."""
    lines = ["# Scene graphs", ""]
    for name, graph in named:
        lines.append(f"## {name}")
        lines.append("")
        lines.append(f"- edges: {_joined(_edge_texts(graph))}")
        lines.append(f"- atoms of no object: {_joined(map(str, graph.nullary))}")
        lines.append("")
    return "\n".join(lines)


def _edge_texts(graph: SceneGraph) -> list[str]:
    return [
        f"{a} → {b}: {atom}" for (a, b), atom in zip(graph.edges, graph.edge_atoms, strict=True)
    ]


def _joined(texts: Iterable[str]) -> str:
    return ", ".join(texts) or "(none)"


def log_demo_graphs(
    rec: Any,
    scene: SceneInfo,
    trajectory: LogicalTrajectory,
    goal_predicates: Iterable[str],
) -> tuple[SceneGraph, SceneGraph]:
    """The estimator's input pair for a demonstration (``scene``, ``trajectory``) and its
    states step by step (module docstring); the initial and goal graphs."""
    import rerun as rr

    from dominfer.inference.priors import DemoStates, demo_goal

    objects = tuple((o.name, o.type) for o in scene.objects)
    demo = DemoStates(objects, trajectory.initial_state, trajectory.final_state)
    initial = scene_graph(scene, demo.initial)
    goal = scene_graph(scene, demo_goal(demo, set(goal_predicates)))
    log_scene_graph(rec, INITIAL_GRAPH, initial)
    log_scene_graph(rec, GOAL_GRAPH, goal)
    log_state_graphs(rec, STATE_GRAPH, scene, trajectory)
    text = atoms_markdown([("initial state", initial), ("goal", goal)])
    rec.log(ATOMS_DOCUMENT, rr.TextDocument(text, media_type="text/markdown"), static=True)
    return initial, goal
