"""Lifted STRIPS operators with negative preconditions, and their groundings."""

from __future__ import annotations

from collections.abc import Collection, Iterable, Mapping
from dataclasses import dataclass
from functools import total_ordering
from typing import Protocol

from dominfer.errors import LogicError
from dominfer.logic.atoms import Atom, LiftedAtom
from dominfer.logic.terms import Parameter, check_name, check_unique

State = frozenset[Atom]
"""A logical state: the set of ground atoms that hold (closed-world)."""


def _sorted(atoms: Iterable[LiftedAtom]) -> tuple[LiftedAtom, ...]:
    return tuple(sorted(atoms))


@total_ordering
@dataclass(frozen=True, eq=True)
class Action:
    """A lifted action: typed parameters, preconditions (positive, negative) and add/delete effects.

    The vocabulary's actions carry only a signature (empty bodies); preconditions and effects are
    learned from demonstrations. Effects follow PDDL semantics: deletes are applied before adds.
    """

    name: str
    parameters: tuple[Parameter, ...] = ()
    preconditions: frozenset[LiftedAtom] = frozenset()
    negative_preconditions: frozenset[LiftedAtom] = frozenset()
    add_effects: frozenset[LiftedAtom] = frozenset()
    delete_effects: frozenset[LiftedAtom] = frozenset()

    def __post_init__(self) -> None:
        check_name(self.name, "action")
        object.__setattr__(self, "parameters", tuple(self.parameters))
        for f in ("preconditions", "negative_preconditions", "add_effects", "delete_effects"):
            object.__setattr__(self, f, frozenset(getattr(self, f)))
        where = f"action {self.name}"
        check_unique((p.name for p in self.parameters), "parameter", where)
        names = {p.name for p in self.parameters}
        for atom in self.literals():
            unbound = [v for v in atom.variables if v not in names]
            if unbound:
                raise LogicError(
                    f"{atom} uses ?{unbound[0]}, which is not a parameter", where=where
                )
        both = self.preconditions & self.negative_preconditions
        if both:
            raise LogicError(
                f"{min(both)} is both a positive and a negative precondition", where=where
            )

    def _key(self) -> tuple[object, ...]:
        return (
            self.name,
            self.parameters,
            _sorted(self.preconditions),
            _sorted(self.negative_preconditions),
            _sorted(self.add_effects),
            _sorted(self.delete_effects),
        )

    def __lt__(self, other: object) -> bool:
        if not isinstance(other, Action):
            return NotImplemented
        return self._key() < other._key()

    @property
    def arity(self) -> int:
        """Number of parameters."""
        return len(self.parameters)

    def literals(self) -> Iterable[LiftedAtom]:
        """Every lifted atom the action mentions, in preconditions or effects."""
        yield from self.preconditions
        yield from self.negative_preconditions
        yield from self.add_effects
        yield from self.delete_effects

    def signature(self) -> Action:
        """The same action with empty preconditions and effects."""
        return Action(self.name, self.parameters)

    def keep_predicates(self, predicates: Collection[str]) -> Action:
        """The action with every literal over a predicate outside ``predicates`` dropped."""

        def keep(atoms: frozenset[LiftedAtom]) -> frozenset[LiftedAtom]:
            return frozenset(a for a in atoms if a.predicate in predicates)

        return Action(
            self.name,
            self.parameters,
            keep(self.preconditions),
            keep(self.negative_preconditions),
            keep(self.add_effects),
            keep(self.delete_effects),
        )

    def ground(self, objects: Iterable[str]) -> GroundAction:
        """The ground action for the given object names, bound to the parameters in order."""
        return GroundAction(self.name, tuple(objects))

    def instantiate(self, objects: Iterable[str]) -> GroundOperator:
        """Ground preconditions and effects for the given object names."""
        args = tuple(objects)
        if len(args) != self.arity:
            raise LogicError(f"action {self.name} takes {self.arity} arguments, got {len(args)}")
        binding = dict(zip((p.name for p in self.parameters), args, strict=True))
        return GroundOperator(
            GroundAction(self.name, args),
            _ground(self.preconditions, binding),
            _ground(self.negative_preconditions, binding),
            _ground(self.add_effects, binding),
            _ground(self.delete_effects, binding),
        )

    def __str__(self) -> str:
        return f"{self.name}({', '.join(str(p) for p in self.parameters)})"


def _ground(atoms: frozenset[LiftedAtom], binding: Mapping[str, str]) -> frozenset[Atom]:
    return frozenset(a.ground(binding) for a in atoms)


@dataclass(frozen=True, order=True)
class GroundAction:
    """An action name applied to object names: one step of a plan, e.g. ``stack(a, b)``."""

    name: str
    objects: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        check_name(self.name, "action")
        object.__setattr__(self, "objects", tuple(self.objects))
        for o in self.objects:
            check_name(o, "object")

    def __str__(self) -> str:
        return f"{self.name}({','.join(self.objects)})"

    def to_pddl(self) -> str:
        """The step as Fast Downward writes it, e.g. ``(stack a b)``."""
        return "(" + " ".join((self.name, *self.objects)) + ")"


@dataclass(frozen=True)
class GroundOperator:
    """A ground action with its ground preconditions and effects."""

    action: GroundAction
    preconditions: frozenset[Atom]
    negative_preconditions: frozenset[Atom]
    add_effects: frozenset[Atom]
    delete_effects: frozenset[Atom]

    def applicable(self, state: State) -> bool:
        """True when every positive precondition holds and no negative one does."""
        return self.preconditions <= state and not (self.negative_preconditions & state)

    def apply(self, state: State) -> State:
        """The successor state (deletes first, then adds); does not check applicability."""
        return (state - self.delete_effects) | self.add_effects


class DemonstratedStep(Protocol):
    """One demonstrated step as its readers see it: an action with the atoms observed true just
    before and just after it (an ingested trajectory's step, a trace file's, a dataset's)."""

    @property
    def action(self) -> GroundAction: ...

    @property
    def pre(self) -> State: ...

    @property
    def post(self) -> State: ...


class ObservedStep(DemonstratedStep, Protocol):
    """A :class:`DemonstratedStep` with the atoms whose truth was not observed before and after
    it (an object out of view); an atom in neither ``pre`` nor ``pre_unknown`` is false."""

    @property
    def pre_unknown(self) -> State: ...

    @property
    def post_unknown(self) -> State: ...
