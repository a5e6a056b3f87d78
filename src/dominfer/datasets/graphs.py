"""Scene graphs of logical states for PyTorch Geometric: the contract of the training view.

A logical state over a problem's objects becomes one graph, as in the paper: one node per object,
the object's type and its unary predicates as Boolean node features, binary predicates as
directed edges with one-hot edge features, predicates of more arguments as pairwise edges that
share one feature. A problem becomes the pair (initial state, goal) over the same nodes, with its
label vectors ``y_p`` (predicates) and ``y_a`` (actions) in vocabulary order.

API
---
``layout = FeatureLayout.of(vocabulary)``
    What every column means; ``layout.node_dim``, ``layout.edge_dim``, ``layout.num_predicates``
    and ``layout.num_actions`` size a model. Node features ``x`` are, in this order:

    - ``layout.types`` (T columns): one-hot of the object's own type, type names sorted;
    - ``layout.unary`` (U columns): the unary predicates of the vocabulary, sorted by name,
      1.0 where ``p(object)`` holds;
    - ``layout.nullary`` (Z columns): the zero-argument predicates (``hand_empty``), the same
      value broadcast to every node (also kept per graph as ``u``, shape [1, Z]).

    Edge features ``edge_attr`` have ``layout.relations`` (R columns): the predicates of two or
    more arguments, sorted by name. A true atom ``p(a, b)`` is one edge a → b whose feature is
    one-hot on ``p``; an atom ``p(o1, …, ok)`` with k ≥ 3 gives the edges oi → oj for every
    i < j, all one-hot on ``p``. Two predicates holding between the same pair are two edges.

``scene_graph(objects, state, vocabulary) -> torch_geometric.data.Data``
    ``objects`` is a sequence of ``(name, type)``; node i is ``objects[i]``. Returns ``x``
    [N, node_dim] float32, ``edge_index`` [2, E] int64, ``edge_attr`` [E, edge_dim] float32,
    ``u`` [1, Z] float32, ``num_nodes`` N and ``objects`` (the names, in node order). Atoms of
    predicates outside the vocabulary, or about objects not listed, raise :class:`DatasetError`.

``problem_graphs(objects, initial, goal, vocabulary, y_p=None, y_a=None, **meta) -> ProblemGraphs``
    One :class:`ProblemGraphs` (a ``Data`` subclass) holding both graphs with suffixes:
    ``x_init``, ``edge_index_init``, ``edge_attr_init``, ``u_init`` and the same with
    ``_goal`` (the goal graph holds the goal atoms only); ``y_p`` [1, num_predicates] and
    ``y_a`` [1, num_actions] float32 (all-zero rows with ``labelled`` False when not given);
    ``num_nodes`` N (both graphs share their nodes, so a batch's ``batch`` vector indexes the
    nodes of both) and any ``meta`` (``task``, ``problem``, ``n_objects``...) as attributes.
    ``init_graph()`` and ``goal_graph()`` give the two as plain ``Data``.

``label_vectors(predicates, actions, vocabulary) -> (y_p, y_a)``
    0/1 float32 rows [1, P] and [1, A] in ``vocabulary.predicate_names`` and
    ``vocabulary.action_names`` order, 1 for the named elements.

Batches: ``torch_geometric.loader.DataLoader(graphs, batch_size=32)`` stacks ``y_p`` to
[B, P], ``y_a`` to [B, A], offsets ``edge_index_init``/``edge_index_goal`` by the nodes before
them, and gives ``batch`` [ΣN] (graph of each node) for pooling both graphs. The datasets'
training view is :func:`dominfer.datasets.training.load_training_view`.
"""

from __future__ import annotations

import itertools
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import torch
from torch_geometric.data import Data

from dominfer.errors import DatasetError
from dominfer.logic.action import State
from dominfer.logic.atoms import Atom
from dominfer.logic.vocabulary import Vocabulary

__all__ = [
    "FeatureLayout",
    "ProblemGraphs",
    "label_vectors",
    "problem_graphs",
    "scene_graph",
]


@dataclass(frozen=True)
class FeatureLayout:
    """Which column of the node and edge features means what, for one vocabulary."""

    types: tuple[str, ...]  # one-hot of the object's own type, sorted
    unary: tuple[str, ...]  # unary predicates, sorted
    nullary: tuple[str, ...]  # zero-argument predicates, sorted, broadcast to every node
    relations: tuple[str, ...]  # predicates of two or more arguments, sorted: edge features
    predicates: tuple[str, ...]  # the columns of y_p: every predicate, sorted
    actions: tuple[str, ...]  # the columns of y_a: every action, sorted

    @classmethod
    def of(cls, vocabulary: Vocabulary) -> FeatureLayout:
        """The layout of ``vocabulary``'s types, predicates and actions."""
        by_arity = {p.name: p.arity for p in vocabulary.predicates}
        names = vocabulary.predicate_names
        return cls(
            types=tuple(sorted(vocabulary.types.names)),
            unary=tuple(n for n in names if by_arity[n] == 1),
            nullary=tuple(n for n in names if by_arity[n] == 0),
            relations=tuple(n for n in names if by_arity[n] >= 2),
            predicates=names,
            actions=vocabulary.action_names,
        )

    @property
    def node_dim(self) -> int:
        """Width of ``x``: T + U + Z."""
        return len(self.types) + len(self.unary) + len(self.nullary)

    @property
    def edge_dim(self) -> int:
        """Width of ``edge_attr``: R."""
        return len(self.relations)

    @property
    def num_predicates(self) -> int:
        """Width of ``y_p``."""
        return len(self.predicates)

    @property
    def num_actions(self) -> int:
        """Width of ``y_a``."""
        return len(self.actions)

    def node_columns(self) -> tuple[str, ...]:
        """A name for every column of ``x``: ``type:block``, ``clear``, ``hand_empty``..."""
        return (*(f"type:{t}" for t in self.types), *self.unary, *self.nullary)


class ProblemGraphs(Data):  # type: ignore[misc]  # torch_geometric has no type hints
    """The initial-state and goal scene graphs of one problem, with its label vectors.

    Attributes are those of :func:`scene_graph` with suffixes ``_init`` and ``_goal``, plus
    ``y_p``, ``y_a``, ``labelled`` and ``num_nodes``; see the module docstring.
    """

    def __inc__(self, key: str, value: Any, *args: Any, **kwargs: Any) -> Any:
        if key in ("edge_index_init", "edge_index_goal"):
            return self.num_nodes
        return super().__inc__(key, value, *args, **kwargs)

    def init_graph(self) -> Data:
        """The initial state as a plain scene graph."""
        return self._graph("init")

    def goal_graph(self) -> Data:
        """The goal as a plain scene graph."""
        return self._graph("goal")

    def _graph(self, which: str) -> Data:
        return Data(
            x=self[f"x_{which}"],
            edge_index=self[f"edge_index_{which}"],
            edge_attr=self[f"edge_attr_{which}"],
            u=self[f"u_{which}"],
            num_nodes=self.num_nodes,
        )


def _tensors(
    objects: Sequence[tuple[str, str]], state: Iterable[Atom], layout: FeatureLayout
) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor, torch.Tensor]:
    """x, edge_index, edge_attr, u of ``state`` over ``objects``."""
    node = {}
    for i, (name, _) in enumerate(objects):
        if name in node:
            raise DatasetError(f"object {name!r} is listed twice", field="objects")
        node[name] = i
    type_col = {t: i for i, t in enumerate(layout.types)}
    unary_col = {p: len(layout.types) + i for i, p in enumerate(layout.unary)}
    nullary_col = {p: i for i, p in enumerate(layout.nullary)}
    relation_col = {p: i for i, p in enumerate(layout.relations)}
    x = torch.zeros((len(objects), layout.node_dim), dtype=torch.float32)
    u = torch.zeros((1, len(layout.nullary)), dtype=torch.float32)
    for i, (_, type_name) in enumerate(objects):
        if type_name not in type_col:
            raise DatasetError(
                f"object type {type_name!r} is not in the vocabulary",
                field="objects",
                hint=f"known types: {', '.join(layout.types)}",
            )
        x[i, type_col[type_name]] = 1.0
    sources: list[int] = []
    targets: list[int] = []
    features: list[int] = []
    for atom in sorted(state, key=str):
        missing = [o for o in atom.objects if o not in node]
        if missing:
            raise DatasetError(f"atom {atom} names objects {missing} that are not in the scene")
        if atom.predicate in unary_col:
            x[node[atom.objects[0]], unary_col[atom.predicate]] = 1.0
        elif atom.predicate in nullary_col:
            u[0, nullary_col[atom.predicate]] = 1.0
        elif atom.predicate in relation_col:
            for a, b in itertools.combinations(atom.objects, 2):
                sources.append(node[a])
                targets.append(node[b])
                features.append(relation_col[atom.predicate])
        else:
            raise DatasetError(
                f"atom {atom} uses a predicate outside the vocabulary",
                hint=f"known predicates: {', '.join(layout.predicates)}",
            )
    x[:, len(layout.types) + len(layout.unary) :] = u
    edge_index = torch.tensor([sources, targets], dtype=torch.long).reshape(2, len(sources))
    edge_attr = torch.zeros((len(features), layout.edge_dim), dtype=torch.float32)
    if features:
        edge_attr[torch.arange(len(features)), torch.tensor(features)] = 1.0
    return x, edge_index, edge_attr, u


def scene_graph(
    objects: Sequence[tuple[str, str]], state: State | Iterable[Atom], vocabulary: Vocabulary
) -> Data:
    """The scene graph of ``state`` over ``objects`` (``(name, type)``, node order)."""
    layout = FeatureLayout.of(vocabulary)
    x, edge_index, edge_attr, u = _tensors(objects, state, layout)
    return Data(
        x=x,
        edge_index=edge_index,
        edge_attr=edge_attr,
        u=u,
        num_nodes=len(objects),
        objects=tuple(name for name, _ in objects),
    )


def label_vectors(
    predicates: Iterable[str], actions: Iterable[str], vocabulary: Vocabulary
) -> tuple[torch.Tensor, torch.Tensor]:
    """0/1 rows y_p [1, P] and y_a [1, A] in vocabulary order, 1 for the named elements."""
    layout = FeatureLayout.of(vocabulary)
    rows = []
    for kind, names, columns in (
        ("predicate", set(predicates), layout.predicates),
        ("action", set(actions), layout.actions),
    ):
        unknown = sorted(names - set(columns))
        if unknown:
            raise DatasetError(
                f"{kind}s {unknown} are not in the vocabulary",
                hint=f"known {kind}s: {', '.join(columns)}",
            )
        rows.append(torch.tensor([[float(c in names) for c in columns]], dtype=torch.float32))
    return rows[0], rows[1]


def problem_graphs(
    objects: Sequence[tuple[str, str]],
    initial: State | Iterable[Atom],
    goal: State | Iterable[Atom],
    vocabulary: Vocabulary,
    y_p: torch.Tensor | None = None,
    y_a: torch.Tensor | None = None,
    **meta: object,
) -> ProblemGraphs:
    """The (initial state, goal) pair of a problem with its labels; see the module docstring.

    ``y_p`` and ``y_a`` are rows from :func:`label_vectors` (or of the same shapes); both or
    neither. ``meta`` is stored as attributes (``task="stacking"``, ``problem="stacking-3-0"``).
    """
    layout = FeatureLayout.of(vocabulary)
    if (y_p is None) != (y_a is None):
        raise DatasetError("give both label vectors y_p and y_a, or neither")
    labelled = y_p is not None
    if y_p is None or y_a is None:
        y_p = torch.zeros((1, layout.num_predicates), dtype=torch.float32)
        y_a = torch.zeros((1, layout.num_actions), dtype=torch.float32)
    y_p = y_p.reshape(1, -1).to(torch.float32)
    y_a = y_a.reshape(1, -1).to(torch.float32)
    if y_p.shape[1] != layout.num_predicates or y_a.shape[1] != layout.num_actions:
        raise DatasetError(
            f"label vectors have {y_p.shape[1]} and {y_a.shape[1]} columns, the vocabulary "
            f"{layout.num_predicates} predicates and {layout.num_actions} actions"
        )
    graphs: dict[str, Any] = {}
    for which, atoms in (("init", initial), ("goal", goal)):
        x, edge_index, edge_attr, u = _tensors(objects, atoms, layout)
        graphs.update(
            {
                f"x_{which}": x,
                f"edge_index_{which}": edge_index,
                f"edge_attr_{which}": edge_attr,
                f"u_{which}": u,
            }
        )
    return ProblemGraphs(
        **graphs,
        y_p=y_p,
        y_a=y_a,
        labelled=labelled,
        num_nodes=len(objects),
        objects=tuple(name for name, _ in objects),
        **_plain(meta),
    )


def _plain(meta: Mapping[str, object]) -> dict[str, object]:
    reserved = {"x", "edge_index", "edge_attr", "u", "y_p", "y_a", "num_nodes", "labelled"}
    clash = sorted(k for k in meta if k in reserved or k.endswith(("_init", "_goal")))
    if clash:
        raise DatasetError(f"meta keys {clash} would overwrite graph attributes")
    return dict(meta)
