"""Logical trajectories: the actions of a demonstration with the logical states around each.

A :class:`LogicalTrajectory` is τ = ⟨(X₁, a₁), …, (Xₙ, aₙ)⟩ plus the final state: one
:class:`TrajectoryStep` per action with its pre-image (the state just before it started) and its
post-image (the state just after it ended) — the atoms observed true, and those whose truth
was not observed (a frame they depend on was lost) — each step saying how it was found: read
from an action label (:func:`from_labels`), segmented from the data, or inferred from the rests
of an object the tracker lost (:func:`dominfer.ingest.segment.segmentation.segment`). It is
written as human-readable JSON (:meth:`LogicalTrajectory.to_json`) and printed as text
(:meth:`LogicalTrajectory.to_text`).
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Literal, TypeAlias, get_args

from dominfer.errors import DominferError, IngestError
from dominfer.ingest.atoms.series import AtomSeries
from dominfer.log_format import ActionLabel
from dominfer.logic.action import GroundAction, State
from dominfer.logic.atoms import Atom

TRAJECTORY_SCHEMA = "dominfer.trajectory/1"
"""The ``schema`` field of a trajectory's JSON; a reader refuses any other."""

StepSource: TypeAlias = Literal["label", "segmented", "inferred"]
"""How a step was found: from an action label in the log, segmented from the data, or inferred
from where an object rested before and after the tracker lost it (the move itself never seen)."""

_SOURCES: tuple[str, ...] = get_args(StepSource)


@dataclass(frozen=True)
class TrajectoryStep:
    """One action of a demonstration over ``[start_ns, end_ns)`` with the states around it.

    ``confidence`` in [0, 1] says how well the action fits what was observed; a labelled step
    has 1.0. ``pre`` and ``post`` are the atoms observed true; ``pre_unknown`` and
    ``post_unknown`` the atoms whose truth was not observed before and after the step; an atom
    in neither is false.
    """

    action: GroundAction
    start_ns: int
    end_ns: int
    pre: State
    post: State
    source: StepSource = "label"
    confidence: float = 1.0
    pre_unknown: State = frozenset()
    post_unknown: State = frozenset()

    def __post_init__(self) -> None:
        where = f"trajectory step {self.action}"
        if not isinstance(self.action, GroundAction):
            raise IngestError(f"{where}: action must be a GroundAction, got {self.action!r}")
        for name in ("start_ns", "end_ns"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int):
                raise IngestError(f"{where}: {name} must be integer nanoseconds, got {value!r}")
        if self.start_ns >= self.end_ns:
            raise IngestError(f"{where}: start_ns {self.start_ns} is not before {self.end_ns}")
        object.__setattr__(self, "pre", _state(self.pre, f"{where} pre"))
        object.__setattr__(self, "post", _state(self.post, f"{where} post"))
        object.__setattr__(self, "pre_unknown", _state(self.pre_unknown, f"{where} pre_unknown"))
        object.__setattr__(self, "post_unknown", _state(self.post_unknown, f"{where} post_unknown"))
        if self.source not in _SOURCES:
            raise IngestError(f"{where}: source must be one of {_SOURCES}, got {self.source!r}")
        confidence = self.confidence
        if (
            isinstance(confidence, bool)
            or not isinstance(confidence, int | float)
            or not (math.isfinite(confidence) and 0.0 <= confidence <= 1.0)
        ):
            raise IngestError(f"{where}: confidence must lie in [0, 1], got {confidence!r}")
        object.__setattr__(self, "confidence", float(confidence))
        if self.source == "label" and self.confidence != 1.0:
            raise IngestError(f"{where}: a labelled step has confidence 1.0, got {confidence}")

    @property
    def added(self) -> State:
        """The atoms the step was seen to make true: true after it, false (not unknown) before."""
        return self.post - self.pre - self.pre_unknown

    @property
    def deleted(self) -> State:
        """The atoms the step was seen to make false: true before it, false (not unknown) after."""
        return self.pre - self.post - self.post_unknown

    def to_dict(self) -> dict[str, Any]:
        """The step as a JSON value: atoms and the action as sorted ``on(a,b)`` strings; the
        unknown atoms only where there are some, so a fully observed step reads as before."""
        value: dict[str, Any] = {
            "action": str(self.action),
            "start_ns": self.start_ns,
            "end_ns": self.end_ns,
            "source": self.source,
            "confidence": self.confidence,
            "pre": _atom_strings(self.pre),
            "post": _atom_strings(self.post),
        }
        if self.pre_unknown:
            value["pre_unknown"] = _atom_strings(self.pre_unknown)
        if self.post_unknown:
            value["post_unknown"] = _atom_strings(self.post_unknown)
        return value

    @classmethod
    def from_dict(cls, data: object, where: str = "trajectory step") -> TrajectoryStep:
        """The step stored by :meth:`to_dict`; IngestError if ``data`` is not one."""
        keys = {"action", "start_ns", "end_ns", "source", "confidence", "pre", "post"}
        optional = {"pre_unknown", "post_unknown"}
        present = optional & data.keys() if isinstance(data, dict) else set()
        obj = _expect_keys(data, keys | present, where)
        try:
            return cls(
                _parse_action(obj["action"], where),
                obj["start_ns"],
                obj["end_ns"],
                _parse_state(obj["pre"], f"{where} pre"),
                _parse_state(obj["post"], f"{where} post"),
                obj["source"],
                obj["confidence"],
                _parse_state(obj.get("pre_unknown", []), f"{where} pre_unknown"),
                _parse_state(obj.get("post_unknown", []), f"{where} post_unknown"),
            )
        except IngestError as exc:
            raise IngestError(f"{where}: {exc}") from None


@dataclass(frozen=True)
class LogicalTrajectory:
    """The logical trajectory of one log: its steps in time order, the first and last states."""

    source: str  # the log it was read from
    steps: tuple[TrajectoryStep, ...]
    initial_state: State
    final_state: State

    def __post_init__(self) -> None:
        where = f"trajectory of {self.source}"
        if not isinstance(self.source, str):
            raise IngestError(f"{where}: source must be a string, got {self.source!r}")
        steps = tuple(self.steps)
        for step in steps:
            if not isinstance(step, TrajectoryStep):
                raise IngestError(f"{where}: steps must be TrajectoryStep, got {step!r}")
        object.__setattr__(self, "steps", steps)
        object.__setattr__(self, "initial_state", _state(self.initial_state, f"{where} initial"))
        object.__setattr__(self, "final_state", _state(self.final_state, f"{where} final"))

    def __len__(self) -> int:
        return len(self.steps)

    @property
    def actions(self) -> tuple[GroundAction, ...]:
        """The actions of the steps, in order."""
        return tuple(s.action for s in self.steps)

    def to_dict(self) -> dict[str, Any]:
        """The trajectory as a JSON value (see :meth:`to_json`)."""
        return {
            "schema": TRAJECTORY_SCHEMA,
            "source": self.source,
            "initial_state": _atom_strings(self.initial_state),
            "final_state": _atom_strings(self.final_state),
            "steps": [s.to_dict() for s in self.steps],
        }

    def to_json(self) -> str:
        """Human-readable JSON: actions and atoms as ``on(a,b)`` strings, atoms sorted."""
        return json.dumps(self.to_dict(), indent=2, allow_nan=False) + "\n"

    @classmethod
    def from_json(cls, text: str | bytes, where: str = "trajectory.json") -> LogicalTrajectory:
        """The trajectory written by :meth:`to_json`; IngestError if ``text`` is not one."""
        try:
            data = json.loads(text)
        except (ValueError, UnicodeDecodeError) as exc:
            raise IngestError(f"{where}: not valid JSON ({exc})") from None
        keys = {"schema", "source", "initial_state", "final_state", "steps"}
        obj = _expect_keys(data, keys, where)
        if obj["schema"] != TRAJECTORY_SCHEMA:
            raise IngestError(
                f"{where}: schema {obj['schema']!r} is not {TRAJECTORY_SCHEMA!r} "
                "(written by another dominfer version?)"
            )
        if not isinstance(obj["steps"], list):
            raise IngestError(f"{where}: steps must be a JSON list")
        steps = [
            TrajectoryStep.from_dict(s, f"{where} step {i}") for i, s in enumerate(obj["steps"])
        ]
        return cls(
            obj["source"],
            tuple(steps),
            _parse_state(obj["initial_state"], f"{where} initial_state"),
            _parse_state(obj["final_state"], f"{where} final_state"),
        )

    def to_text(self, start_ns: int | None = None) -> str:
        """The trajectory for reading: one line per step with its action, how it was found, and
        the atoms it added (``+``) and deleted (``-``); for a step with unknown atoms, how many
        were unknown before and after it. Times are seconds from ``start_ns`` (the log's first
        pose, say), or as stamped when None."""
        origin = start_ns or 0
        lines = [
            f"{self.source}: {len(self.steps)} step(s)",
            f"  initial: {' '.join(_atom_strings(self.initial_state)) or '(empty)'}",
        ]
        for i, step in enumerate(self.steps):
            begin, end = (step.start_ns - origin) / 1e9, (step.end_ns - origin) / 1e9
            window = f"{begin:8.3f}-{end:8.3f} s"
            how = step.source if step.source == "label" else f"{step.source} {step.confidence:.2f}"
            if step.pre_unknown or step.post_unknown:
                how += f", unknown {len(step.pre_unknown)} before, {len(step.post_unknown)} after"
            changes = [f"+{a}" for a in _atom_strings(step.added)]
            changes += [f"-{a}" for a in _atom_strings(step.deleted)]
            lines.append(f"  {i:3d} {window}  {step.action}  [{how}]  {' '.join(changes)}")
        lines.append(f"  final: {' '.join(_atom_strings(self.final_state)) or '(empty)'}")
        return "\n".join(lines) + "\n"


def from_labels(series: AtomSeries, actions: Iterable[ActionLabel]) -> LogicalTrajectory:
    """The logical trajectory of labelled actions, read off the predicate series.

    A step's pre-image is the state at the last tick strictly before its label starts, its
    post-image the state at the first tick at or after the label ends (the first or last tick
    where the label reaches past the log's ends), each with the atoms unknown there. Steps are
    in order of start time; the initial and final states are those of the first and last ticks.
    """
    labels = sorted(actions, key=lambda a: (a.start_ns, a.end_ns))
    steps = []
    for label in labels:
        before, after = series.index_before(label.start_ns), series.index_from(label.end_ns)
        steps.append(
            TrajectoryStep(
                label.action,
                label.start_ns,
                label.end_ns,
                series.state_at(before),
                series.state_at(after),
                "label",
                1.0,
                series.unknown_at(before),
                series.unknown_at(after),
            )
        )
    return LogicalTrajectory(series.source, tuple(steps), series.state_at(0), series.state_at(-1))


# --- helpers ------------------------------------------------------------------------------------


def _state(atoms: object, where: str) -> State:
    if isinstance(atoms, str) or not isinstance(atoms, Iterable):
        raise IngestError(f"{where}: expected a set of atoms, got {atoms!r}")
    state = frozenset(atoms)
    for atom in state:
        if not isinstance(atom, Atom):
            raise IngestError(f"{where}: expected atoms, got {atom!r}")
    return state


def _atom_strings(state: State) -> list[str]:
    return sorted(str(a) for a in state)


def _expect_keys(data: object, keys: set[str], where: str) -> Mapping[str, Any]:
    if not isinstance(data, dict):
        raise IngestError(f"{where}: expected a JSON object, got {type(data).__name__}")
    missing = sorted(keys - data.keys())
    if missing:
        raise IngestError(f"{where}: missing key(s) {', '.join(missing)}")
    unknown = sorted(str(k) for k in data.keys() - keys)
    if unknown:
        raise IngestError(
            f"{where}: unknown key(s) {', '.join(unknown)} (known: {', '.join(sorted(keys))})"
        )
    return data


def _parse_call(text: object, kind: str, where: str) -> tuple[str, tuple[str, ...]]:
    """``name(a,b)`` as ``("name", ("a", "b"))``."""
    if not isinstance(text, str):
        raise IngestError(f"{where}: {kind} must be a string like 'on(a,b)', got {text!r}")
    name, open_, rest = text.strip().partition("(")
    if not open_ or not rest.endswith(")"):
        raise IngestError(f"{where}: cannot read {kind} {text!r} (expected 'name(a,b)')")
    args = tuple(a.strip() for a in rest[:-1].split(",")) if rest[:-1].strip() else ()
    return name.strip(), args


def _parse_action(text: object, where: str) -> GroundAction:
    name, args = _parse_call(text, "action", where)
    try:
        return GroundAction(name, args)
    except DominferError as exc:
        raise IngestError(f"{where}: bad action {text!r} ({exc})") from None


def _parse_state(items: object, where: str) -> State:
    if not isinstance(items, Sequence) or isinstance(items, str):
        raise IngestError(f"{where}: expected a list of atoms, got {items!r}")
    atoms = []
    for item in items:
        name, args = _parse_call(item, "atom", where)
        try:
            atoms.append(Atom(name, args))
        except DominferError as exc:
            raise IngestError(f"{where}: bad atom {item!r} ({exc})") from None
    return frozenset(atoms)
