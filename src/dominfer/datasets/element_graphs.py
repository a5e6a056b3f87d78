"""Vocabulary-agnostic graphs of a problem: what an estimator with shared weights reads.

The paper's scene graphs (:mod:`dominfer.datasets.graphs`) spend one feature column per object
type and per predicate, and its estimators one output per predicate and action: a model of them
can only score the vocabulary it was trained on. Here nothing is indexed by a name. A type is
described by where it sits under the **generic roots** ``support``, ``movable`` and ``fixture``
(:data:`GENERIC_TYPES`; a plugin declares its types under them), a predicate or action by its
arity and argument types, and both by what the problem and the demonstrations say of them. A new
type, predicate or action gets features the moment it is declared, and the same weights score it.

Descriptors
-----------
``type_descriptor(types, t)`` — :data:`TYPE_FEATURES` (5): ``t`` is the root ``object``; it is or
descends from ``support``, ``movable``, ``fixture``; it is a specific type (below a generic
root, as ``block`` or a plugin's ``mug``). It reads ``t``'s own ancestors only, so adding a type
to a vocabulary changes no other type's descriptor.

``signature_descriptor(types, arg_types)`` — :data:`SIGNATURE_FEATURES` (16): arity one-hot (0, 1,
2, 3 or more), the type descriptors of the first two arguments (zeros where absent), whether
those two have the same type and whether one descends from the other.

Per element, for one (initial state, goal) pair and the demonstrations of its task, a row of
``f_p`` [P, :data:`PREDICATE_FEATURES`] or ``f_a`` [A, :data:`ACTION_FEATURES`]: the signature,
then what the pair says (its goal states it, its initial state does, the goal asks a change, of
how many objects, how dense initially, whether the scene can ground it, whether the objects the
goal names fit its argument types), then what the demonstrations show (a predicate: how often it
changes, whether some step adds or deletes it, whether every instance of a demonstrated action
changes it or needs it over the action's arguments, whether it differs between a demo's first
and last state, its density; an action: whether and how often it was demonstrated, whether it
adds a predicate the goal states, how many atoms over its arguments an instance changes,
whether some instance changed none, whether another demonstrated action has its parameter
types, what share of the changed atoms its parameter types fit). The demonstration columns are
zero, with the ``demo`` column 0, when there is none.

The graph
---------
One bipartite object–atom graph per pair (shapes below), the initial state and the goal in one:
object nodes carry their type descriptor, atom nodes (one per atom of the initial state or the
goal) their predicate's signature and two flags, holds initially, holds in the goal. Edges join
an atom to each of its arguments, both ways, with the direction and the argument's position as
edge features. An atom as a node is what lets a predicate never seen be read: the paper's
one-hot edge and node columns become a descriptor any predicate has, a unary goal atom
(``cleaned(a)``) is a node with edges like any other, and a predicate of any arity is one node
(the paper's k ≥ 3 atoms were split into pairs); nullary atoms (``hand_empty``) are nodes
without edges. Init and goal share their object nodes, so attention compares an object's
initial and goal atoms directly (the paper's estimators encode the two graphs apart and
concatenate them).

``element_graphs(objects, initial, goal, vocabulary, demos=(), y_p=None, y_a=None, **meta)``
    → :class:`ElementGraphs` (a ``Data``), with N = objects + atoms nodes, E edges:

    - ``x`` [N, :data:`NODE_FEATURES`]: is an atom ‖ type descriptor (objects) ‖ signature
      (atoms) ‖ holds initially ‖ holds in the goal;
    - ``edge_index`` [2, E], ``edge_attr`` [E, :data:`EDGE_FEATURES`]: to the atom, to the
      object, argument 1, 2, 3 or later;
    - ``atom_of`` [N] int64: an atom node's predicate (index into the vocabulary's sorted
      predicate names), -1 for an object node;
    - ``fits`` [N, A, 2]: 1 where the object node's type fits the first or second parameter of
      action a (sorted action names);
    - ``f_p`` [P, PREDICATE_FEATURES], ``f_a`` [A, ACTION_FEATURES] (above);
    - ``y_p`` [1, P], ``y_a`` [1, A], ``labelled``, ``num_nodes``, ``objects`` and ``meta``.

    A batch of B graphs (``torch_geometric.loader.DataLoader``) stacks ``f_p`` to [B·P, ·] and
    ``y_p`` to [B, P] (the same for actions), concatenates ``atom_of`` and ``fits`` per node
    and gives ``batch`` [ΣN]. Atoms of predicates outside the vocabulary, or about objects not
    listed, raise :class:`DatasetError`.

``check_generic_types(types, roots)`` raises unless every type descends from one of the roots,
each as the model knew it (:func:`generic_roots` records them).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import torch
from torch_geometric.data import Data

from dominfer.datasets.graphs import label_vectors
from dominfer.errors import DatasetError
from dominfer.logic.action import DemonstratedStep, State
from dominfer.logic.atoms import Atom
from dominfer.logic.terms import ROOT_TYPE, TypeHierarchy
from dominfer.logic.vocabulary import Vocabulary

__all__ = [
    "ACTION_FEATURES",
    "EDGE_FEATURES",
    "FEATURES_FORMAT",
    "GENERIC_TYPES",
    "NODE_FEATURES",
    "PREDICATE_FEATURES",
    "DemoTrace",
    "ElementGraphs",
    "check_generic_types",
    "element_graphs",
    "generic_roots",
    "signature_descriptor",
    "type_descriptor",
]

FEATURES_FORMAT = "dominfer.element-features/1"
"""The version of the columns below; a model records the one it was trained on."""

GENERIC_TYPES = ("support", "movable", "fixture")
"""The roots every type of a vocabulary descends from (``object`` above them all)."""

TYPE_FEATURES = ("object", *GENERIC_TYPES, "specific")
SIGNATURE_FEATURES = (
    *(f"arity_{k}" for k in ("0", "1", "2", "3+")),
    *(f"arg1_{f}" for f in TYPE_FEATURES),
    *(f"arg2_{f}" for f in TYPE_FEATURES),
    "args_same_type",
    "args_nested_types",
)
PREDICATE_PROBLEM = (
    "goal",  # an atom of it in the goal
    "initial",  # in the initial state
    "goal_and_initial",
    "goal_changes",  # a goal atom of it does not hold initially
    "goal_objects",  # share of the scene's objects its goal atoms name
    "initial_density",  # share of its groundings that hold initially
    "groundable",  # the scene has objects for its arguments
    "goal_fits_arg1",  # an object the goal names fits its first argument
    "goal_fits_arg2",
)
PREDICATE_DEMO = (
    "demo",  # there is a demonstration
    "changes",  # share of the demonstrated steps that change an atom of it
    "added",  # some step adds an atom of it
    "deleted",
    "effect",  # every instance of some demonstrated action adds or deletes it on its arguments
    "precondition",  # … holds it on its arguments before
    "start_to_end",  # its atoms differ between a demo's first and last state
    "density",  # share of its groundings that hold, over the demonstrated states
)
ACTION_PROBLEM = (
    "groundable",
    "goal_fits_arg1",  # an object the goal names fits its first parameter
    "goal_fits_arg2",
    "goal_predicates_fit",  # share of the goal's predicates with an argument its types overlap
)
ACTION_DEMO = (
    "demo",
    "demonstrated",  # a demonstrated step is an instance of it
    "share",  # share of the steps that are
    "adds_goal",  # an instance adds an atom of a predicate the goal states
    "changes_on_args",  # atoms over its arguments an instance changes (mean, / 4, at most 1)
    "no_effect",  # some instance changed no atom over its arguments
    "signature_demonstrated",  # another demonstrated action has its parameter types
    "fits_changes",  # share of the changed atoms (of objects) whose objects its types fit
)
PREDICATE_FEATURES = len(SIGNATURE_FEATURES) + len(PREDICATE_PROBLEM) + len(PREDICATE_DEMO)
ACTION_FEATURES = len(SIGNATURE_FEATURES) + len(ACTION_PROBLEM) + len(ACTION_DEMO)
NODE_FEATURES = 1 + len(TYPE_FEATURES) + len(SIGNATURE_FEATURES) + 2
EDGE_FEATURES = 5  # to the atom, to the object, argument 1, 2, 3+


@dataclass(frozen=True)
class DemoTrace:
    """One demonstration as the element features read it: its objects and steps."""

    objects: tuple[tuple[str, str], ...]  # (name, type)
    steps: tuple[DemonstratedStep, ...]


# --- descriptors -----------------------------------------------------------------------------


def type_descriptor(types: TypeHierarchy, name: str) -> list[float]:
    """:data:`TYPE_FEATURES` of type ``name`` (module docstring)."""
    chain = types.ancestors(name)
    return [
        float(name == ROOT_TYPE),
        *(float(root in chain) for root in GENERIC_TYPES),
        float(name != ROOT_TYPE and name not in GENERIC_TYPES),
    ]


def signature_descriptor(types: TypeHierarchy, arg_types: Sequence[str]) -> list[float]:
    """:data:`SIGNATURE_FEATURES` of a predicate's or action's argument types."""
    arity = [0.0] * 4
    arity[min(len(arg_types), 3)] = 1.0
    empty = [0.0] * len(TYPE_FEATURES)
    first = type_descriptor(types, arg_types[0]) if arg_types else empty
    second = type_descriptor(types, arg_types[1]) if len(arg_types) > 1 else empty
    pair = len(arg_types) > 1
    same = pair and arg_types[0] == arg_types[1]
    nested = pair and _overlap(types, arg_types[0], arg_types[1])
    return [*arity, *first, *second, float(same), float(nested)]


def _overlap(types: TypeHierarchy, a: str, b: str) -> bool:
    return types.is_subtype(a, b) or types.is_subtype(b, a)


def generic_roots(types: TypeHierarchy) -> dict[str, tuple[str, ...]]:
    """Each generic root with its ancestors, as ``types`` states them (what a model records)."""
    return {root: types.ancestors(root) for root in GENERIC_TYPES if root in types}


def check_generic_types(types: TypeHierarchy, roots: Mapping[str, Sequence[str]]) -> None:
    """Raise :class:`DatasetError` unless ``roots`` (a model's :func:`generic_roots`) are
    ``types``' roots too and every type of ``types`` but ``object`` descends from one."""
    for root, chain in sorted(roots.items()):
        if root not in types or list(types.ancestors(root)) != list(chain):
            found = list(types.ancestors(root)) if root in types else None
            raise DatasetError(
                f"the generic type {root!r} is {found or 'missing'} in this vocabulary, the "
                f"model knows it as {list(chain)}",
                field="types",
                hint="declare the generic roots as dominfer does (support, movable under "
                "support, fixture)",
            )
    for name in sorted(types.names):
        if name != ROOT_TYPE and not any(r in types.ancestors(name) for r in roots):
            raise DatasetError(
                f"type {name!r} descends from none of the generic types {', '.join(roots)} "
                f"(its ancestors: {', '.join(types.ancestors(name)[1:])})",
                field="types",
                hint="declare it under movable (what the robot can pick up), support or "
                "fixture, so that a model can describe it",
            )


# --- per-element features ----------------------------------------------------------------


def _groundings(types: TypeHierarchy, kinds: Sequence[str], arg_types: Sequence[str]) -> int:
    """How many tuples of distinct objects (of types ``kinds``) fit ``arg_types``."""
    fitting = [{i for i, k in enumerate(kinds) if types.is_subtype(k, t)} for t in arg_types]
    if len(fitting) <= 2:
        if not fitting:
            return 1
        if len(fitting) == 1:
            return len(fitting[0])
        a, b = fitting
        return len(a) * len(b) - len(a & b)
    count = 1
    for f in fitting:
        count *= len(f)
    return count


def _demo_predicate_rows(
    vocabulary: Vocabulary, demos: Sequence[DemoTrace]
) -> dict[str, list[float]]:
    """:data:`PREDICATE_DEMO` of every predicate."""
    names = vocabulary.predicate_names
    steps = [s for d in demos for s in d.steps]
    if not steps:
        return {n: [0.0] * len(PREDICATE_DEMO) for n in names}
    changes = dict.fromkeys(names, 0)
    added: set[str] = set()
    deleted: set[str] = set()
    for s in steps:
        plus, minus = s.post - s.pre, s.pre - s.post
        added |= {a.predicate for a in plus}
        deleted |= {a.predicate for a in minus}
        for p in {a.predicate for a in plus | minus}:
            if p in changes:
                changes[p] += 1
    by_action: dict[str, list[DemonstratedStep]] = {}
    for s in steps:
        by_action.setdefault(s.action.name, []).append(s)
    effect: set[str] = set()
    precondition: set[str] = set()
    for instances in by_action.values():
        effect |= _every(instances, lambda s: (s.post - s.pre) | (s.pre - s.post))
        precondition |= _every(instances, lambda s: s.pre)
    start_to_end: set[str] = set()
    true: dict[str, float] = dict.fromkeys(names, 0.0)
    states = 0
    for d in demos:
        if not d.steps:
            continue
        first, last = d.steps[0].pre, d.steps[-1].post
        start_to_end |= {a.predicate for a in first ^ last}
        kinds = [k for _, k in d.objects]
        ground = {
            n: max(1, _groundings(vocabulary.types, kinds, vocabulary.predicate(n).types))
            for n in names
        }
        for s in d.steps:
            for state in (s.pre, s.post):
                states += 1
                for a in state:
                    if a.predicate in true:
                        true[a.predicate] += 1.0 / ground[a.predicate]
    return {
        n: [
            1.0,
            changes[n] / len(steps),
            float(n in added),
            float(n in deleted),
            float(n in effect),
            float(n in precondition),
            float(n in start_to_end),
            min(1.0, true[n] / max(1, states)),
        ]
        for n in names
    }


def _every(instances: Sequence[DemonstratedStep], atoms: Any) -> set[str]:
    """The predicates that, in every instance, have an atom of ``atoms(step)`` over the step's
    arguments only (a lifted literal; nullary atoms count)."""
    common: set[str] | None = None
    for s in instances:
        args = set(s.action.objects)
        found = {a.predicate for a in atoms(s) if set(a.objects) <= args}
        common = found if common is None else common & found
    return common or set()


def _demo_action_rows(
    vocabulary: Vocabulary, demos: Sequence[DemoTrace], goal_predicates: set[str]
) -> dict[str, list[float]]:
    """:data:`ACTION_DEMO` of every action."""
    names = vocabulary.action_names
    steps = [s for d in demos for s in d.steps]
    if not steps:
        return {n: [0.0] * len(ACTION_DEMO) for n in names}
    kinds = {o: k for d in demos for o, k in d.objects}
    types = vocabulary.types
    demonstrated = {s.action.name for s in steps}
    changed = [a for s in steps for a in (s.post - s.pre) | (s.pre - s.post) if a.objects]

    def _fits(kind: str | None, params: Sequence[str]) -> bool:
        return kind is not None and any(types.is_subtype(kind, t) for t in params)

    rows = {}
    for n in names:
        params = tuple(p.type for p in vocabulary.action(n).parameters)
        mine = [s for s in steps if s.action.name == n]
        on_args = [
            sum(
                set(a.objects) <= set(s.action.objects) for a in (s.post - s.pre) | (s.pre - s.post)
            )
            for s in mine
        ]
        adds_goal = any(a.predicate in goal_predicates for s in mine for a in s.post - s.pre)
        twins = any(
            tuple(p.type for p in vocabulary.action(m).parameters) == params
            for m in demonstrated
            if m != n and m in vocabulary.action_names
        )
        fit = [
            a for a in changed if a.objects and all(_fits(kinds.get(o), params) for o in a.objects)
        ]
        rows[n] = [
            1.0,
            float(bool(mine)),
            len(mine) / len(steps),
            float(adds_goal),
            min(1.0, sum(on_args) / max(1, len(on_args)) / 4.0),
            float(any(c == 0 for c in on_args)),
            float(twins),
            len(fit) / max(1, len(changed)),
        ]
    return rows


def element_features(
    objects: Sequence[tuple[str, str]],
    initial: Iterable[Atom],
    goal: Iterable[Atom],
    vocabulary: Vocabulary,
    demos: Sequence[DemoTrace] = (),
) -> tuple[torch.Tensor, torch.Tensor]:
    """``f_p`` [P, PREDICATE_FEATURES] and ``f_a`` [A, ACTION_FEATURES] of one pair and the
    demonstrations of its task (module docstring), in sorted name order."""
    types = vocabulary.types
    kinds = [k for _, k in objects]
    kind_of = dict(objects)
    init = frozenset(initial)
    target = frozenset(goal)
    goal_objects = {o for a in target for o in a.objects}
    goal_kinds = [kind_of[o] for o in goal_objects if o in kind_of]
    goal_predicates = {a.predicate for a in target}
    n = max(1, len(objects))

    def fits_goal(t: str) -> float:
        return float(any(types.is_subtype(k, t) for k in goal_kinds))

    demo_p = _demo_predicate_rows(vocabulary, demos)
    rows_p = []
    for p in vocabulary.predicates:
        g = {a for a in target if a.predicate == p.name}
        i = {a for a in init if a.predicate == p.name}
        ground = _groundings(types, kinds, p.types)
        problem = [
            float(bool(g)),
            float(bool(i)),
            float(bool(g) and bool(i)),
            float(bool(g - i)),
            len({o for a in g for o in a.objects}) / n,
            len(i) / max(1, ground),
            float(ground > 0),
            fits_goal(p.types[0]) if p.arity > 0 else 0.0,
            fits_goal(p.types[1]) if p.arity > 1 else 0.0,
        ]
        rows_p.append([*signature_descriptor(types, p.types), *problem, *demo_p[p.name]])
    demo_a = _demo_action_rows(vocabulary, demos, goal_predicates)
    stated = [vocabulary.predicate(q).types for q in sorted(goal_predicates)]
    stated = [ts for ts in stated if ts]
    rows_a = []
    for act in vocabulary.actions:
        params = tuple(q.type for q in act.parameters)
        overlapping = sum(any(_overlap(types, t, u) for t in params for u in ts) for ts in stated)
        problem = [
            float(_groundings(types, kinds, params) > 0),
            fits_goal(params[0]) if params else 0.0,
            fits_goal(params[1]) if len(params) > 1 else 0.0,
            overlapping / max(1, len(stated)),
        ]
        rows_a.append([*signature_descriptor(types, params), *problem, *demo_a[act.name]])
    return (
        torch.tensor(rows_p, dtype=torch.float32).reshape(-1, PREDICATE_FEATURES),
        torch.tensor(rows_a, dtype=torch.float32).reshape(-1, ACTION_FEATURES),
    )


# --- the graph ----------------------------------------------------------------------------


class ElementGraphs(Data):  # type: ignore[misc]  # torch_geometric has no type hints
    """The object–atom graph of one problem with its element features and labels; see the
    module docstring."""


def _checked_atoms(
    atoms: Iterable[Atom], node: Mapping[str, int], vocabulary: Vocabulary
) -> frozenset[Atom]:
    out = frozenset(atoms)
    known = set(vocabulary.predicate_names)
    for atom in sorted(out, key=str):
        if atom.predicate not in known:
            raise DatasetError(
                f"atom {atom} uses a predicate outside the vocabulary",
                hint=f"known predicates: {', '.join(vocabulary.predicate_names)}",
            )
        missing = [o for o in atom.objects if o not in node]
        if missing:
            raise DatasetError(f"atom {atom} names objects {missing} that are not in the scene")
    return out


def element_graphs(
    objects: Sequence[tuple[str, str]],
    initial: State | Iterable[Atom],
    goal: State | Iterable[Atom],
    vocabulary: Vocabulary,
    demos: Sequence[DemoTrace] = (),
    y_p: torch.Tensor | None = None,
    y_a: torch.Tensor | None = None,
    **meta: object,
) -> ElementGraphs:
    """The object–atom graph of a problem's (initial state, goal) and the element features read
    from it and ``demos`` (its task's demonstrations), with its labels; see the module docstring.

    ``y_p`` and ``y_a`` are rows from :func:`~dominfer.datasets.graphs.label_vectors` (or of the
    same shapes); both or neither. ``meta`` is stored as attributes (``task="stacking"``).
    """
    types = vocabulary.types
    node: dict[str, int] = {}
    for i, (name, kind) in enumerate(objects):
        if name in node:
            raise DatasetError(f"object {name!r} is listed twice", field="objects")
        if kind not in types:
            raise DatasetError(
                f"object type {kind!r} is not in the vocabulary",
                field="objects",
                hint=f"known types: {', '.join(sorted(types.names))}",
            )
        node[name] = i
    init = _checked_atoms(initial, node, vocabulary)
    target = _checked_atoms(goal, node, vocabulary)
    if (y_p is None) != (y_a is None):
        raise DatasetError("give both label vectors y_p and y_a, or neither")
    labelled = y_p is not None
    if y_p is None or y_a is None:
        y_p, y_a = label_vectors((), (), vocabulary)
    y_p = y_p.reshape(1, -1).to(torch.float32)
    y_a = y_a.reshape(1, -1).to(torch.float32)
    p_count, a_count = len(vocabulary.predicate_names), len(vocabulary.action_names)
    if y_p.shape[1] != p_count or y_a.shape[1] != a_count:
        raise DatasetError(
            f"label vectors have {y_p.shape[1]} and {y_a.shape[1]} columns, the vocabulary "
            f"{p_count} predicates and {a_count} actions"
        )
    f_p, f_a = element_features(objects, init, target, vocabulary, demos)

    predicate_index = {n: i for i, n in enumerate(vocabulary.predicate_names)}
    signatures = {p.name: signature_descriptor(types, p.types) for p in vocabulary.predicates}
    atoms = sorted(init | target, key=str)
    width = len(TYPE_FEATURES)
    x = torch.zeros((len(objects) + len(atoms), NODE_FEATURES), dtype=torch.float32)
    for i, (_, kind) in enumerate(objects):
        x[i, 1 : 1 + width] = torch.tensor(type_descriptor(types, kind))
    atom_of = torch.full((len(objects) + len(atoms),), -1, dtype=torch.long)
    sources: list[int] = []
    targets: list[int] = []
    attrs: list[list[float]] = []
    for j, atom in enumerate(atoms):
        k = len(objects) + j
        x[k, 0] = 1.0
        x[k, 1 + width : 1 + width + len(SIGNATURE_FEATURES)] = torch.tensor(
            signatures[atom.predicate]
        )
        x[k, -2] = float(atom in init)
        x[k, -1] = float(atom in target)
        atom_of[k] = predicate_index[atom.predicate]
        for position, name in enumerate(atom.objects):
            place = [0.0, 0.0, 0.0]
            place[min(position, 2)] = 1.0
            sources += [node[name], k]
            targets += [k, node[name]]
            attrs += [[1.0, 0.0, *place], [0.0, 1.0, *place]]
    fits = torch.zeros((len(objects) + len(atoms), a_count, 2), dtype=torch.float32)
    for a, act in enumerate(vocabulary.actions):
        for slot, param in enumerate(act.parameters[:2]):
            for i, (_, kind) in enumerate(objects):
                fits[i, a, slot] = float(types.is_subtype(kind, param.type))
    edge_index = torch.tensor([sources, targets], dtype=torch.long).reshape(2, len(sources))
    edge_attr = torch.tensor(attrs, dtype=torch.float32).reshape(len(attrs), EDGE_FEATURES)
    reserved = {"x", "edge_index", "edge_attr", "atom_of", "fits", "f_p", "f_a", "y_p", "y_a"}
    clash = sorted(k for k in meta if k in reserved | {"num_nodes", "labelled", "objects"})
    if clash:
        raise DatasetError(f"meta keys {clash} would overwrite graph attributes")
    return ElementGraphs(
        x=x,
        edge_index=edge_index,
        edge_attr=edge_attr,
        atom_of=atom_of,
        fits=fits,
        f_p=f_p,
        f_a=f_a,
        y_p=y_p,
        y_a=y_a,
        labelled=labelled,
        num_nodes=x.shape[0],
        objects=tuple(name for name, _ in objects),
        **meta,
    )
