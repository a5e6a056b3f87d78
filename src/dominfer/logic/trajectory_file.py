"""Symbolic trajectories in the s-expression format of the action-model-learning community.

Planning researchers exchange observed executions as trajectory files and compare action-model
learners on them. Two variants are read and written:

- with objects: ``(:trajectory (:objects a b - block) (:init (on a b) …) (:action (unstack a b))
  (:state …) …)``, where ``(:init …)`` is the first state;
- without objects: ``(:trajectory (:state …) (:action …) (:state …) …)``, where the objects are
  those named in the states and actions and each object's type is inferred from the domain: the
  most specific of the parameter types of every predicate and action slot it fills. An object
  whose slots ask for unrelated types (a ``block`` here, a ``ball`` there) is an error.

States and actions alternate, first and last a state. A state lists the atoms that hold, and may
list atoms that do not as negative literals, ``(not (on a b))``; an atom listed both ways is an
error. How a literal listed neither way reads is the **observability** (:data:`OBSERVABILITY`):
``"full"`` (the default, the closed world) takes it as false; ``"partial"`` takes it as not
observed, so the state's unknown atoms are every grounding of the domain's predicates over the
trajectory's objects (of fitting types) that it lists neither way. Written with the domain, a
trajectory lists its false atoms as negative literals, so reading it partially gives the same
trajectory.

``(operator: (name …))`` is read as ``(:action (name …))``. Names are read in lower case and
``;`` starts a comment. Malformed input raises :class:`PDDLError` with the file, line and
column. The value read is a :class:`SymbolicTrajectory`: objects, states, actions, and the atoms
of each state that were not observed.
"""

from __future__ import annotations

import itertools
import re
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from functools import total_ordering
from pathlib import Path

from dominfer.atomic import atomic_write_text
from dominfer.errors import LogicError, PDDLError, UnknownNameError
from dominfer.logic.action import GroundAction, State
from dominfer.logic.atoms import Atom
from dominfer.logic.domain import Domain
from dominfer.logic.problem import Problem
from dominfer.logic.terms import ROOT_TYPE, Object, TypeHierarchy, check_unique

OBSERVABILITY = ("full", "partial")
"""How a literal that a state lists neither way reads: false, or not observed."""


@dataclass(frozen=True)
class SymbolicStep:
    """One action of a symbolic trajectory with the states just before and after it: the atoms
    that hold, and those whose truth was not observed (``pre_unknown``, ``post_unknown``)."""

    action: GroundAction
    pre: State
    post: State
    pre_unknown: State = frozenset()
    post_unknown: State = frozenset()


@total_ordering
@dataclass(frozen=True)
class SymbolicTrajectory:
    """Typed objects and an alternating sequence of states and actions, ``len(states) ==
    len(actions) + 1``: ``states[i]`` holds before ``actions[i]`` and ``states[i + 1]`` after.
    ``unknown[i]`` are the atoms of state i whose truth was not observed (none by default); an
    atom in neither ``states[i]`` nor ``unknown[i]`` is false there."""

    objects: frozenset[Object]
    states: tuple[State, ...]
    actions: tuple[GroundAction, ...]
    unknown: tuple[State, ...]
    _types: Mapping[str, str] = field(init=False, repr=False, compare=False, hash=False)

    def __init__(
        self,
        objects: Iterable[Object],
        states: Iterable[Iterable[Atom]],
        actions: Iterable[GroundAction] = (),
        unknown: Iterable[Iterable[Atom]] | None = None,
    ) -> None:
        objs = tuple(objects)
        check_unique((o.name for o in objs), "object", "trajectory")
        types = {o.name: o.type for o in objs}
        state_t = tuple(frozenset(s) for s in states)
        action_t = tuple(actions)
        if not state_t:
            raise LogicError("a trajectory needs at least one state")
        if len(state_t) != len(action_t) + 1:
            raise LogicError(
                f"a trajectory of {len(action_t)} action(s) needs {len(action_t) + 1} states, "
                f"got {len(state_t)}"
            )
        unknown_t = (
            tuple(frozenset() for _ in state_t)
            if unknown is None
            else tuple(frozenset(u) for u in unknown)
        )
        if len(unknown_t) != len(state_t):
            raise LogicError(
                f"a trajectory of {len(state_t)} states needs as many unknown sets, "
                f"got {len(unknown_t)}"
            )
        for i, (state, hidden) in enumerate(zip(state_t, unknown_t, strict=True)):
            for atom in state | hidden:
                if not isinstance(atom, Atom):
                    raise LogicError(f"state {i} holds {atom!r}, which is not an Atom")
                _check_declared(atom.objects, types, f"{atom} in state {i}")
            both = state & hidden
            if both:
                raise LogicError(f"state {i} has {min(both)} both true and unknown")
        for i, act in enumerate(action_t):
            if not isinstance(act, GroundAction):
                raise LogicError(f"action {i} is {act!r}, which is not a GroundAction")
            _check_declared(act.objects, types, f"action {i} {act}")
        object.__setattr__(self, "objects", frozenset(objs))
        object.__setattr__(self, "states", state_t)
        object.__setattr__(self, "actions", action_t)
        object.__setattr__(self, "unknown", unknown_t)
        object.__setattr__(self, "_types", types)

    def _key(self) -> tuple[object, ...]:
        return (
            tuple(sorted(self.objects)),
            tuple(tuple(sorted(s)) for s in self.states),
            self.actions,
            tuple(tuple(sorted(s)) for s in self.unknown),
        )

    def __lt__(self, other: object) -> bool:
        if not isinstance(other, SymbolicTrajectory):
            return NotImplemented
        return self._key() < other._key()

    def __len__(self) -> int:
        return len(self.actions)

    @property
    def initial_state(self) -> State:
        """The first state."""
        return self.states[0]

    @property
    def final_state(self) -> State:
        """The last state."""
        return self.states[-1]

    @property
    def steps(self) -> tuple[SymbolicStep, ...]:
        """Each action with its pre- and post-state (and their unknown atoms), in order."""
        s, u = self.states, self.unknown
        return tuple(
            SymbolicStep(a, s[i], s[i + 1], u[i], u[i + 1]) for i, a in enumerate(self.actions)
        )

    @property
    def partial(self) -> bool:
        """Whether some state has atoms that were not observed."""
        return any(self.unknown)

    def object_type(self, name: str) -> str:
        """The type of the object called ``name``."""
        try:
            return self._types[name]
        except KeyError:
            raise UnknownNameError("object", name, self._types) from None

    def sorted_objects(self) -> tuple[Object, ...]:
        """Objects sorted by name."""
        return tuple(sorted(self.objects))

    def check_against(self, domain: Domain) -> None:
        """Raise :class:`LogicError` unless every atom and action fits ``domain``: declared
        predicates and actions, the right arity, objects of fitting types."""
        for o in self.objects:
            if o.type not in domain.types:
                raise UnknownNameError("type", o.type, domain.types.names)
        for i, state in enumerate(self.states):
            for atom in sorted(state | self.unknown[i]):
                pred = domain.predicate(atom.predicate)
                self._check_slots(domain, atom.objects, pred.types, f"{atom} in state {i}")
        for i, act in enumerate(self.actions):
            action = domain.action(act.name)
            types = tuple(p.type for p in action.parameters)
            self._check_slots(domain, act.objects, types, f"action {i} {act}")

    def _check_slots(
        self, domain: Domain, objects: tuple[str, ...], types: tuple[str, ...], what: str
    ) -> None:
        if len(objects) != len(types):
            raise LogicError(f"{what} has {len(objects)} arguments, expected {len(types)}")
        for obj, wanted in zip(objects, types, strict=True):
            if not domain.types.is_subtype(self._types[obj], wanted):
                raise LogicError(f"{what}: {obj} is a {self._types[obj]}, expected a {wanted}")

    def problem(self, name: str, domain_name: str) -> Problem:
        """The problem of reaching the final state's atoms from the initial state."""
        return Problem(name, domain_name, self.objects, self.initial_state, self.final_state)


def _check_declared(objects: Iterable[str], types: Mapping[str, str], what: str) -> None:
    for o in objects:
        if o not in types:
            raise LogicError(f"{what} names undeclared object {o!r}", subject=o)


def groundings(domain: Domain, objects: Iterable[Object]) -> frozenset[Atom]:
    """Every atom of ``domain``'s predicates over ``objects`` whose types fit the slots."""
    objs = sorted(objects)
    atoms: set[Atom] = set()
    for pred in domain.predicates:
        choices = [[o.name for o in objs if domain.types.is_subtype(o.type, t)] for t in pred.types]
        atoms.update(Atom(pred.name, args) for args in itertools.product(*choices))
    return frozenset(atoms)


# --- type inference ----------------------------------------------------------------------------


@dataclass(frozen=True)
class _Use:
    """An object filling a typed slot: the type asked for, and where (for messages)."""

    type: str
    what: str
    line: int | None = None
    column: int | None = None

    def place(self) -> str:
        return self.what if self.line is None else f"{self.what} at {self.line}:{self.column}"


def _resolve(uses: Mapping[str, Sequence[_Use]], hierarchy: TypeHierarchy) -> dict[str, str]:
    """Each object's most specific asked-for type; PDDLError-ready LogicError on a conflict."""
    resolved: dict[str, str] = {}
    for obj, obj_uses in uses.items():
        best = obj_uses[0]
        for use in obj_uses[1:]:
            if hierarchy.is_subtype(use.type, best.type):
                best = use
            elif not hierarchy.is_subtype(best.type, use.type):
                raise _TypeConflictError(obj, best, use)
        resolved[obj] = best.type
    return resolved


class _TypeConflictError(LogicError):
    def __init__(self, obj: str, first: _Use, second: _Use) -> None:
        self.second = second
        super().__init__(
            f"the type of object {obj!r} conflicts: {first.place()} makes it a {first.type}, "
            f"{second.place()} a {second.type}",
            hint="declare the objects with (:objects …) or fix the domain's signatures",
            subject=obj,
        )


def infer_objects(
    states: Iterable[Iterable[Atom]], actions: Iterable[GroundAction], domain: Domain
) -> tuple[Object, ...]:
    """The objects named in ``states`` and ``actions``, each typed with the most specific of the
    parameter types of the ``domain`` predicate and action slots it fills.

    Raises :class:`LogicError` when a predicate or action is unknown to the domain, has the wrong
    arity, or an object's slots ask for unrelated types.
    """
    uses: dict[str, list[_Use]] = {}
    for i, state in enumerate(states):
        for atom in sorted(state):
            types = _slot_types(domain, atom.predicate, len(atom.objects), "predicate")
            for obj, t in zip(atom.objects, types, strict=True):
                uses.setdefault(obj, []).append(_Use(t, f"{atom} in state {i}"))
    for i, act in enumerate(actions):
        types = _slot_types(domain, act.name, len(act.objects), "action")
        for obj, t in zip(act.objects, types, strict=True):
            uses.setdefault(obj, []).append(_Use(t, f"action {i} {act}"))
    resolved = _resolve(uses, domain.types)
    return tuple(Object(o, resolved[o]) for o in sorted(resolved))


def _slot_types(domain: Domain, name: str, arity: int, kind: str) -> tuple[str, ...]:
    if kind == "predicate":
        types = domain.predicate(name).types
    else:
        types = tuple(p.type for p in domain.action(name).parameters)
    if len(types) != arity:
        raise LogicError(f"{kind} {name} takes {len(types)} arguments, got {arity}", subject=name)
    return types


# --- s-expressions -----------------------------------------------------------------------------


@dataclass(frozen=True)
class _Word:
    text: str
    line: int
    column: int


@dataclass(frozen=True)
class _List:
    items: tuple[_Word | _List, ...]
    line: int
    column: int

    def head(self) -> str | None:
        first = self.items[0] if self.items else None
        return first.text if isinstance(first, _Word) else None


_Node = _Word | _List


class _Reader:
    """Turns text into nested lists, remembering where each starts (1-based line and column)."""

    def __init__(self, text: str, source: str | Path) -> None:
        self.text = text
        self.source = source
        self.lines = text.splitlines()

    def error(self, what: str, line: int | None, column: int | None) -> PDDLError:
        context = None
        if line is not None and 0 < line <= len(self.lines):
            context = self.lines[line - 1]
            if column is not None:
                context += "\n" + " " * (column - 1) + "^"
        return PDDLError(what, self.source, line=line, column=column, context=context)

    def at(self, node: _Node, what: str) -> PDDLError:
        return self.error(what, node.line, node.column)

    def parse(self) -> list[_Node]:
        stack: list[tuple[list[_Node], int, int]] = [([], 0, 0)]
        line, line_start = 1, 0
        for match in _TOKEN.finditer(self.text):
            token = match.group()
            if token == "\n":
                line, line_start = line + 1, match.end()
                continue
            column = match.start() - line_start + 1
            if token == "(":
                stack.append(([], line, column))
            elif token == ")":
                if len(stack) == 1:
                    raise self.error("unexpected ')'", line, column)
                items, start_line, start_col = stack.pop()
                stack[-1][0].append(_List(tuple(items), start_line, start_col))
            elif not token.startswith(";"):
                stack[-1][0].append(_Word(token.lower(), line, column))
        if len(stack) > 1:
            _, open_line, open_col = stack[-1]
            raise self.error("'(' is never closed", open_line, open_col)
        return stack[0][0]


# Parentheses, line breaks (to count lines), comments to the end of the line, and words.
_TOKEN = re.compile(r"[()\n]|;[^\n]*|[^\s();]+")


# --- parsing -----------------------------------------------------------------------------------

_STATE_HEADS = (":init", ":state")
_ACTION_HEADS = (":action", "operator:")


def trajectory_from_text(
    text: str,
    source: str | Path = "<string>",
    domain: Domain | None = None,
    observability: str = "full",
) -> SymbolicTrajectory:
    """Parse a trajectory in either variant; errors name ``source``, the line and the column.

    ``domain`` is needed for the variant without ``(:objects …)`` (the types come from it) and
    for ``observability="partial"`` (its predicates say which literals a state left unlisted);
    when given, every atom and action is also checked against it: known predicates and actions,
    the right arity, objects of fitting types.
    """
    if observability not in OBSERVABILITY:
        raise LogicError(f"unknown observability {observability!r}: use {', '.join(OBSERVABILITY)}")
    reader = _Reader(text, source)
    if observability == "partial" and domain is None:
        raise reader.error(
            "reading a trajectory with partial observability needs the domain: its predicates "
            "tell which literals a state leaves unlisted",
            None,
            None,
        )
    forms = reader.parse()
    if not forms:
        raise reader.error("no trajectory: the text is empty", None, None)
    top = forms[0]
    if not isinstance(top, _List) or top.head() != ":trajectory":
        raise reader.at(top, "expected (:trajectory …)")
    if len(forms) > 1:
        raise reader.at(forms[1], "text after the trajectory; a file holds one (:trajectory …)")
    sections = list(top.items[1:])
    declared: list[tuple[Object, _Word]] | None = None
    first = sections[0] if sections else None
    if isinstance(first, _List) and first.head() == ":objects":
        declared = _objects(reader, first)
        sections.pop(0)
    states: list[State] = []
    false: list[State] = []
    actions: list[GroundAction] = []
    uses: dict[str, list[_Use]] = {}
    for node in sections:
        head = node.head() if isinstance(node, _List) else None
        if head == ":objects":
            raise reader.at(node, "(:objects …) must come first in the trajectory")
        if not isinstance(node, _List) or head not in (*_STATE_HEADS, *_ACTION_HEADS):
            raise reader.at(node, "expected (:init …), (:state …) or (:action (name arg …))")
        expect_state = len(states) == len(actions)
        if (head in _STATE_HEADS) != expect_state:
            want = "a state" if expect_state else "an action"
            raise reader.at(node, f"expected {want} here: states and actions alternate")
        if head == ":init" and states:
            raise reader.at(node, "(:init …) can only be the first state; use (:state …)")
        if head in _STATE_HEADS:
            true, negative = _state(reader, node, domain, uses)
            states.append(true)
            false.append(negative)
        else:
            actions.append(_action(reader, node, domain, uses))
    if not states:
        raise reader.at(top, "the trajectory has no state")
    if len(states) == len(actions):
        raise reader.at(sections[-1], "the trajectory ends with an action; a state must follow")
    if declared is not None:
        _check_declared_objects(reader, declared, uses, domain)
        objects = [o for o, _ in declared]
    else:
        objects = _inferred_objects(reader, uses, domain, top)
    if observability == "full" or domain is None:
        return SymbolicTrajectory(objects, states, actions)
    every = groundings(domain, objects)
    unknown = [every - true - negative for true, negative in zip(states, false, strict=True)]
    return SymbolicTrajectory(objects, states, actions, unknown)


def _objects(reader: _Reader, node: _List) -> list[tuple[Object, _Word]]:
    """``(:objects a b - block c)``: names, each group followed by ``- type``; untyped: object."""
    objects: list[tuple[Object, _Word]] = []
    pending: list[_Word] = []
    seen: set[str] = set()
    items = node.items[1:]
    i = 0
    while i < len(items):
        item = items[i]
        if not isinstance(item, _Word):
            raise reader.at(item, "(:objects …) holds names and '- type'; 'either' is unsupported")
        if item.text != "-":
            if item.text in seen:
                raise reader.at(item, f"object {item.text!r} is declared twice")
            seen.add(item.text)
            pending.append(item)
            i += 1
            continue
        type_word = items[i + 1] if i + 1 < len(items) else None
        if not isinstance(type_word, _Word) or type_word.text == "-":
            raise reader.at(item, "'-' must be followed by a type name")
        if not pending:
            raise reader.at(item, "'-' must follow object names")
        objects.extend(_object(reader, w, type_word) for w in pending)
        pending = []
        i += 2
    objects.extend(_object(reader, w, None) for w in pending)
    return objects


def _object(reader: _Reader, word: _Word, type_word: _Word | None) -> tuple[Object, _Word]:
    """The object and the word that gives its type (its name when untyped)."""
    type_name = type_word.text if type_word is not None else ROOT_TYPE
    try:
        Object(word.text)
    except LogicError as exc:
        raise reader.at(word, str(exc)) from exc
    try:
        return Object(word.text, type_name), type_word or word
    except LogicError as exc:
        raise reader.at(type_word or word, str(exc)) from exc


def _call(reader: _Reader, node: _Node, what: str) -> tuple[_List, str, tuple[str, ...]]:
    """``(name arg …)`` as the list, its name and its arguments."""
    if not isinstance(node, _List) or not node.items:
        raise reader.at(node, f"expected {what} like (name arg …)")
    if node.head() == "not":
        raise reader.at(node, f"expected {what} like (name arg …), not a negative literal")
    words = []
    for item in node.items:
        if not isinstance(item, _Word):
            raise reader.at(item, f"the arguments of {what} must be object names")
        words.append(item.text)
    return node, words[0], tuple(words[1:])


def _record(
    reader: _Reader,
    node: _List,
    domain: Domain | None,
    uses: dict[str, list[_Use]],
    kind: str,
    name: str,
    args: tuple[str, ...],
    what: str,
) -> None:
    """Note the type each argument's slot asks for (``object`` without a domain)."""
    types: tuple[str, ...] = (ROOT_TYPE,) * len(args)
    if domain is not None:
        try:
            types = _slot_types(domain, name, len(args), kind)
        except LogicError as exc:
            raise reader.at(node, str(exc)) from exc
    for obj, t in zip(args, types, strict=True):
        uses.setdefault(obj, []).append(_Use(t, what, node.line, node.column))


def _state(
    reader: _Reader,
    node: _List,
    domain: Domain | None,
    uses: dict[str, list[_Use]],
) -> tuple[State, State]:
    """The atoms a state lists as true, and those it lists as false (``(not (…))``)."""
    listed: tuple[dict[Atom, _Node], dict[Atom, _Node]] = ({}, {})
    for item in node.items[1:]:
        inner: _Node = item
        negative = isinstance(item, _List) and item.head() == "not"
        if isinstance(item, _List) and negative:
            if len(item.items) != 2:
                raise reader.at(item, "expected a negative literal like (not (name arg …))")
            inner = item.items[1]
        call, name, args = _call(reader, inner, "an atom")
        try:
            atom = Atom(name, args)
        except LogicError as exc:
            raise reader.at(inner, str(exc)) from exc
        _record(reader, call, domain, uses, "predicate", name, args, atom.to_pddl())
        if atom in listed[not negative]:
            raise reader.at(item, f"{atom.to_pddl()} is listed both true and false in one state")
        listed[negative][atom] = item
    return frozenset(listed[0]), frozenset(listed[1])


def _action(
    reader: _Reader,
    node: _List,
    domain: Domain | None,
    uses: dict[str, list[_Use]],
) -> GroundAction:
    if len(node.items) != 2:
        raise reader.at(node, "expected one action like (:action (name arg …))")
    item = node.items[1]
    call, name, args = _call(reader, item, "an action")
    try:
        act = GroundAction(name, args)
    except LogicError as exc:
        raise reader.at(item, str(exc)) from exc
    _record(reader, call, domain, uses, "action", name, args, f"action {act.to_pddl()}")
    return act


def _check_declared_objects(
    reader: _Reader,
    declared: list[tuple[Object, _Word]],
    uses: Mapping[str, Sequence[_Use]],
    domain: Domain | None,
) -> None:
    types = {o.name: o.type for o, _ in declared}
    for obj, obj_uses in uses.items():
        if obj not in types:
            first = obj_uses[0]
            raise reader.error(
                f"{first.what} names object {obj!r}, which (:objects …) does not declare",
                first.line,
                first.column,
            )
    if domain is None:
        return
    for o, word in declared:
        if o.type not in domain.types:
            known = ", ".join(sorted(domain.types.names))
            raise reader.at(
                word,
                f"object {o.name} has type {o.type!r}, which the domain does not declare "
                f"(known types: {known})",
            )
    for obj, obj_uses in uses.items():
        for use in obj_uses:
            if not domain.types.is_subtype(types[obj], use.type):
                raise reader.error(
                    f"{use.what}: {obj} is declared a {types[obj]}, the domain expects a "
                    f"{use.type} here",
                    use.line,
                    use.column,
                )


def _inferred_objects(
    reader: _Reader, uses: Mapping[str, Sequence[_Use]], domain: Domain | None, top: _List
) -> list[Object]:
    if domain is None:
        raise reader.at(
            top,
            "the trajectory has no (:objects …): give the domain, whose signatures type them",
        )
    try:
        resolved = _resolve(uses, domain.types)
    except _TypeConflictError as exc:
        raise reader.error(exc.what + f" ({exc.hint})", exc.second.line, exc.second.column) from exc
    return [Object(o, resolved[o]) for o in sorted(resolved)]


# --- writing -----------------------------------------------------------------------------------


def trajectory_to_text(
    trajectory: SymbolicTrajectory, with_objects: bool = True, domain: Domain | None = None
) -> str:
    """The trajectory as text: ``(:objects …)`` and ``(:init …)`` first, or, with
    ``with_objects=False``, the variant that opens with ``(:state …)`` and lists no objects.
    With ``domain``, each state lists its false atoms (of the domain's predicates) as negative
    literals too, so that the text reads back the same with ``observability="partial"``; a
    trajectory with unknown atoms needs it. Without, a state lists what holds (the closed world).

    One section per line, atoms sorted, so equal trajectories give equal text.
    """
    if trajectory.partial and domain is None:
        raise LogicError(
            "writing a trajectory with unknown atoms needs the domain: its false atoms are "
            "listed as negative literals"
        )
    every = frozenset() if domain is None else groundings(domain, trajectory.objects)
    lines = ["(:trajectory"]
    if with_objects:
        lines.append(f"  (:objects{_objects_text(trajectory.sorted_objects())})")
    for i, state in enumerate(trajectory.states):
        head = ":init" if i == 0 and with_objects else ":state"
        atoms = "".join(" " + a.to_pddl() for a in sorted(state))
        false = every - state - trajectory.unknown[i]
        atoms += "".join(f" (not {a.to_pddl()})" for a in sorted(false))
        lines.append(f"  ({head}{atoms})")
        if i < len(trajectory.actions):
            lines.append(f"  (:action {trajectory.actions[i].to_pddl()})")
    lines.append(")")
    return "\n".join(lines) + "\n"


def _objects_text(objects: Sequence[Object]) -> str:
    groups: dict[str, list[str]] = {}
    for o in objects:
        groups.setdefault(o.type, []).append(o.name)
    text = ""
    for type_name in sorted(t for t in groups if t != ROOT_TYPE):
        text += " " + " ".join(groups[type_name]) + f" - {type_name}"
    if ROOT_TYPE in groups:  # untyped names come last: in PDDL they are objects
        text += " " + " ".join(groups[ROOT_TYPE])
    return text


# --- files -------------------------------------------------------------------------------------


def read_trajectory(
    path: str | Path, domain: Domain | None = None, observability: str = "full"
) -> SymbolicTrajectory:
    """Read a trajectory file (see :func:`trajectory_from_text`)."""
    try:
        text = Path(path).read_text(encoding="utf-8")
    except OSError as exc:
        raise PDDLError(f"cannot read trajectory file: {exc.strerror}", path) from exc
    except UnicodeDecodeError as exc:
        raise PDDLError(f"not a UTF-8 text file: {exc.reason}", path) from exc
    return trajectory_from_text(text, path, domain, observability)


def write_trajectory(
    path: str | Path,
    trajectory: SymbolicTrajectory,
    with_objects: bool = True,
    domain: Domain | None = None,
) -> None:
    """Write a trajectory file atomically (see :func:`trajectory_to_text`)."""
    text = trajectory_to_text(trajectory, with_objects, domain)
    try:
        atomic_write_text(path, text)
    except OSError as exc:
        raise PDDLError(f"cannot write trajectory file: {exc.strerror}", path) from exc


__all__ = [
    "OBSERVABILITY",
    "SymbolicStep",
    "SymbolicTrajectory",
    "groundings",
    "infer_objects",
    "read_trajectory",
    "trajectory_from_text",
    "trajectory_to_text",
    "write_trajectory",
]
