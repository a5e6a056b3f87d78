"""What a behaviour-cloning policy sees: one graph of the current scene and the goal per decision
(a :class:`~dominfer.logic.decision.Decision`, plain data).

The three variants of the paper differ in how the *current* scene is encoded; the goal, which a
problem states only as atoms, is the logical scene graph of the goal atoms in all three:

- **logical**: the datasets' scene-graph encoding of the logical state
  (:func:`dominfer.datasets.graphs.scene_graph`: type one-hot, unary and nullary predicates as node
  features, relations as one-hot edges);
- **continuous**: node features are the object's type and its continuous state only — position,
  orientation, size, properties (temperature, dirt, ink, label, each with a has-it flag); edges join
  every ordered pair of objects with their relative pose (offset, distance, relative yaw);
- **hybrid**: both, the node features side by side and both edge sets.

Current and goal live on the same nodes, so :func:`policy_graph` merges them into one graph whose
node features are ``[current | goal]`` and whose edges are the current edges and the goal edges.
Logical edges also run reversed (a relation ``on(a, b)`` tells ``a`` about ``b`` and ``b`` about
``a``); the continuous edges join every ordered pair already. Edge features are
``[logical forward | logical reversed | relative pose | goal forward | goal reversed | next |
previous]``, the current scene's parts of the variant only. Message passing then mixes the two
(``b`` should go on ``c`` *and* ``c`` is already in place).

Graph attention reads edge features only in its attention weights; what a node passes on is its
own features. So each logical part (the current state's, the goal's) also marks at every node,
per relation, whether the node is the first or a later argument of one of its atoms (``b`` in
``on(a, b)`` of the goal is a later argument of ``on``): two blocks alike but for the direction
of a goal relation would otherwise send the same messages and get the same embedding.

Names are the demonstrator's tie-breaker (of three dirty foods the planner washes ``food0``
first), so the graph also holds their order, as a relation: in every variant, an *order* edge
joins each object to the next of its type by name (forward ``next``, reversed ``previous``), and
two node flags mark the first and the last of its type. Without it, nodes that only their names
tell apart look the same and no policy could imitate that choice; as a relation rather than a
rank number it means the same in a scene of nine foods as in one of three ("wash the first food
whose previous one is clean"), where a rank of 5 would be a value never seen in training.

Tensor shapes of one graph of N objects (a plain ``Data``; a batch stacks ``action_mask``,
``y_action`` and ``y_args`` by row and leaves ``y_args`` unshifted): ``x`` [N, node_dim],
``edge_index`` [2, E], ``edge_attr`` [E, edge_dim], ``arg_mask`` [N, A·K] bool (node i has a type
that fits argument k of action a; that arguments differ is applied while decoding),
``action_mask`` [1, A] bool (the scene has distinct objects of fitting types for every
parameter), and for training pairs ``y_action`` [1] and ``y_args`` [1, K] (node indices, -1 past
the action's arity).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from enum import StrEnum
from types import MappingProxyType

import numpy as np
import torch
from torch_geometric.data import Data

from dominfer.datasets.graphs import FeatureLayout, scene_graph
from dominfer.errors import ModelError
from dominfer.logic.decision import ContinuousState, Decision, property_names
from dominfer.logic.object_models import TABLE_CENTER
from dominfer.logic.vocabulary import Vocabulary

POSITION_SCALE = 0.25  # m: positions and offsets are divided by this (the table's half-depth)
SIZE_SCALE = 0.1  # m: sizes are divided by this
# Temperature in degrees Celsius maps to about 0..1 between room temperature and cooked.
PROPERTY_OFFSET = MappingProxyType({"temperature": 20.0})
PROPERTY_SCALE = MappingProxyType({"temperature": 80.0})


def continuous_node_dim() -> int:
    """Width of an object's continuous features: position, rotation, size, and per registered
    property its value and whether the object has it."""
    return 3 + 6 + 3 + 2 * len(property_names())


ORDER_NODE_DIM = 2  # first and last of its type by name
ORDER_EDGE_DIM = 2  # next and previous of its type by name
CONTINUOUS_EDGE_DIM = 6  # offset (3), distance, sin and cos of the relative yaw


class Variant(StrEnum):
    """Which encoding of the current scene a policy reads (module docstring)."""

    LOGICAL = "logical"
    CONTINUOUS = "continuous"
    HYBRID = "hybrid"

    @property
    def logical(self) -> bool:
        """True when the current graph holds the logical state."""
        return self is not Variant.CONTINUOUS

    @property
    def continuous(self) -> bool:
        """True when the current graph holds the continuous state."""
        return self is not Variant.LOGICAL


@dataclass(frozen=True)
class GraphLayout:
    """The widths of a variant's policy graphs for one vocabulary, and the action signatures."""

    variant: Variant
    logic: FeatureLayout
    arities: tuple[int, ...]  # per action of ``logic.actions``
    parameter_types: tuple[tuple[str, ...], ...]  # per action, the type of each parameter

    @classmethod
    def of(cls, variant: Variant, vocabulary: Vocabulary) -> GraphLayout:
        """The layout of ``variant`` over ``vocabulary``."""
        logic = FeatureLayout.of(vocabulary)
        actions = [vocabulary.action(a) for a in logic.actions]
        return cls(
            variant,
            logic,
            tuple(len(a.parameters) for a in actions),
            tuple(tuple(p.type for p in a.parameters) for a in actions),
        )

    @property
    def max_arity(self) -> int:
        """K, the number of pointer heads."""
        return max(self.arities, default=0)

    @property
    def num_actions(self) -> int:
        """A."""
        return len(self.arities)

    @property
    def current_node_dim(self) -> int:
        """Width of the current scene's node features."""
        width = len(self.logic.types) + ORDER_NODE_DIM  # in every variant
        if self.variant.logical:
            width += len(self.logic.unary) + len(self.logic.nullary) + 2 * self.logic.edge_dim
        if self.variant.continuous:
            width += continuous_node_dim()
        return width

    @property
    def current_edge_dim(self) -> int:
        """Width of the current scene's edge features: logical relations forward and reversed,
        relative pose."""
        logical = 2 * self.logic.edge_dim if self.variant.logical else 0
        return logical + (CONTINUOUS_EDGE_DIM if self.variant.continuous else 0)

    @property
    def node_dim(self) -> int:
        """Width of ``x``: current then goal node features (the goal's with its incidences)."""
        return self.current_node_dim + self.logic.node_dim + 2 * self.logic.edge_dim

    @property
    def edge_dim(self) -> int:
        """Width of ``edge_attr``: the current scene's, the goal's forward and reversed, then the
        name order's."""
        return self.current_edge_dim + 2 * self.logic.edge_dim + ORDER_EDGE_DIM


def name_ranks(objects: Sequence[tuple[str, str]]) -> list[int]:
    """Each object's position among the objects of its type, names sorted."""
    by_type: dict[str, list[str]] = {}
    for name, type_name in objects:
        by_type.setdefault(type_name, []).append(name)
    order = {t: {n: i for i, n in enumerate(sorted(ns))} for t, ns in by_type.items()}
    return [order[t][n] for n, t in objects]


def _name_order(objects: Sequence[tuple[str, str]]) -> tuple[torch.Tensor, torch.Tensor]:
    """Node flags [N, 2] (first, last of its type by name) and the edges [2, E] from each object
    to the next of its type."""
    ranks = name_ranks(objects)
    node = {(t, r): i for i, ((_, t), r) in enumerate(zip(objects, ranks, strict=True))}
    flags = torch.zeros((len(objects), ORDER_NODE_DIM), dtype=torch.float32)
    src, dst = [], []
    for i, ((_, t), r) in enumerate(zip(objects, ranks, strict=True)):
        flags[i, 0] = float(r == 0)
        following = node.get((t, r + 1))
        if following is None:
            flags[i, 1] = 1.0
        else:
            src.append(i)
            dst.append(following)
    return flags, torch.tensor([src, dst], dtype=torch.long).reshape(2, len(src))


def _continuous_nodes(objects: Sequence[tuple[str, str]], state: ContinuousState) -> torch.Tensor:
    center = np.array(TABLE_CENTER)
    rows = []
    known = property_names()
    for name, _ in objects:
        if name not in state:
            raise ModelError(f"no continuous state for object {name!r}")
        o = state[name]
        x, y, z, w = o.quaternion
        rotation = _rotation(x, y, z, w)
        props = []
        for key in known:
            value = o.properties.get(key)
            if value is None:
                props += [0.0, 0.0]
            else:
                offset, scale = PROPERTY_OFFSET.get(key, 0.0), PROPERTY_SCALE.get(key, 1.0)
                props += [(value - offset) / scale, 1.0]
        rows.append(
            [
                *((np.array(o.position) - center) / POSITION_SCALE),
                *rotation[:, 0],
                *rotation[:, 1],
                *(np.array(o.size) / SIZE_SCALE),
                *props,
            ]
        )
    return torch.tensor(np.array(rows, dtype=np.float32).reshape(len(objects), -1))


def _rotation(x: float, y: float, z: float, w: float) -> np.ndarray:
    norm = math.sqrt(x * x + y * y + z * z + w * w) or 1.0
    x, y, z, w = x / norm, y / norm, z / norm, w / norm
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def _continuous_edges(
    objects: Sequence[tuple[str, str]], state: ContinuousState
) -> tuple[torch.Tensor, torch.Tensor]:
    """Every ordered pair (i, j), i ≠ j, with the pose of j relative to i."""
    n = len(objects)
    pos = np.array([state[name].position for name, _ in objects]).reshape(n, 3)
    yaw = np.array([_rotation(*state[name].quaternion)[:2, 0] for name, _ in objects]).reshape(n, 2)
    angle = np.arctan2(yaw[:, 1], yaw[:, 0])
    src, dst = np.nonzero(~np.eye(n, dtype=bool))
    offset = (pos[dst] - pos[src]) / POSITION_SCALE
    relative = angle[dst] - angle[src]
    attr = np.concatenate(
        [
            offset,
            np.linalg.norm(offset, axis=1, keepdims=True),
            np.sin(relative)[:, None],
            np.cos(relative)[:, None],
        ],
        axis=1,
    )
    index = torch.tensor(np.stack([src, dst]), dtype=torch.long).reshape(2, -1)
    return index, torch.tensor(attr, dtype=torch.float32).reshape(-1, CONTINUOUS_EDGE_DIM)


def _masks(
    objects: Sequence[tuple[str, str]], layout: GraphLayout, vocabulary: Vocabulary
) -> tuple[torch.Tensor, torch.Tensor]:
    k = layout.max_arity
    arg_mask = torch.zeros((len(objects), layout.num_actions * k), dtype=torch.bool)
    action_mask = torch.zeros((1, layout.num_actions), dtype=torch.bool)
    for a, types in enumerate(layout.parameter_types):
        fits = [[vocabulary.types.is_subtype(t, want) for _, t in objects] for want in types]
        for pos, column in enumerate(fits):
            arg_mask[:, a * k + pos] = torch.tensor(column, dtype=torch.bool)
        action_mask[0, a] = _has_distinct_grounding(fits)
    return arg_mask, action_mask


def _has_distinct_grounding(fits: list[list[bool]]) -> bool:
    """True when each parameter can take a different fitting object (a small matching)."""
    chosen: set[int] = set()

    def assign(pos: int) -> bool:
        if pos == len(fits):
            return True
        for i, ok in enumerate(fits[pos]):
            if ok and i not in chosen:
                chosen.add(i)
                if assign(pos + 1):
                    return True
                chosen.discard(i)
        return False

    return assign(0)


def _incidences(graph: Data) -> torch.Tensor:
    """[N, 2R]: 1 where the node is the first (columns :R) or a later (R:) argument of a true
    relation of each kind."""
    n, r = graph.num_nodes, graph.edge_attr.shape[1]
    out = torch.zeros((n, 2 * r), dtype=torch.float32)
    src, dst = graph.edge_index
    out[:, :r].index_add_(0, src, graph.edge_attr)
    out[:, r:].index_add_(0, dst, graph.edge_attr)
    return out.clamp_(max=1.0)


def _bidirectional(
    index: torch.Tensor, attr: torch.Tensor, width: int, offset: int, total: int
) -> tuple[torch.Tensor, torch.Tensor]:
    """``index`` and its reverse, features placed at ``offset`` (forward) and ``offset + width``
    (reversed) of a row of ``total`` columns."""
    e = index.shape[1]
    out = torch.zeros((2 * e, total), dtype=torch.float32)
    out[:e, offset : offset + width] = attr
    out[e:, offset + width : offset + 2 * width] = attr
    return torch.cat([index, index.flip(0)], dim=1), out


def policy_graph(
    decision: Decision,
    layout: GraphLayout,
    vocabulary: Vocabulary,
    action: tuple[int, Sequence[int]] | None = None,
) -> Data:
    """The graph of ``decision`` for ``layout``'s variant; ``action`` (action index, argument
    node indices) adds the training targets ``y_action`` and ``y_args``."""
    objects = list(decision.objects)
    logic = layout.logic
    t = len(logic.types)
    current = scene_graph(objects, decision.state, vocabulary)
    goal = scene_graph(objects, decision.goal, vocabulary)
    order_flags, order_edges = _name_order(objects)
    parts = [current.x[:, :t], order_flags]
    if layout.variant.logical:
        parts += [current.x[:, t:], _incidences(current)]
    if layout.variant.continuous:
        parts.append(_continuous_nodes(objects, decision.continuous))
    x = torch.cat([*parts, goal.x, _incidences(goal)], dim=1)

    total = layout.edge_dim
    r = logic.edge_dim
    indices: list[torch.Tensor] = []
    attrs: list[torch.Tensor] = []
    offset = 0
    if layout.variant.logical:
        i, a = _bidirectional(current.edge_index, current.edge_attr, r, offset, total)
        indices.append(i)
        attrs.append(a)
        offset += 2 * r
    if layout.variant.continuous:
        index, attr = _continuous_edges(objects, decision.continuous)
        placed = torch.zeros((index.shape[1], total), dtype=torch.float32)
        placed[:, offset : offset + CONTINUOUS_EDGE_DIM] = attr
        indices.append(index)
        attrs.append(placed)
        offset += CONTINUOUS_EDGE_DIM
    i, a = _bidirectional(goal.edge_index, goal.edge_attr, r, offset, total)
    indices.append(i)
    attrs.append(a)
    offset += 2 * r
    ones = torch.ones((order_edges.shape[1], 1), dtype=torch.float32)
    i, a = _bidirectional(order_edges, ones, 1, offset, total)
    indices.append(i)
    attrs.append(a)
    arg_mask, action_mask = _masks(objects, layout, vocabulary)
    graph = Data(
        x=x,
        edge_index=torch.cat(indices, dim=1),
        edge_attr=torch.cat(attrs, dim=0),
        arg_mask=arg_mask,
        action_mask=action_mask,
        num_nodes=len(objects),
    )
    if action is not None:
        a_index, args = action
        padded = [*args, *([-1] * (layout.max_arity - len(args)))]
        graph.y_action = torch.tensor([a_index], dtype=torch.long)
        graph.y_args = torch.tensor([padded], dtype=torch.long)
    return graph
