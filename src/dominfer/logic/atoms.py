"""Predicates, ground atoms and lifted atoms."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

from dominfer.errors import LogicError
from dominfer.logic.terms import Parameter, check_name, check_unique


@dataclass(frozen=True, order=True)
class Predicate:
    """A predicate symbol with typed parameters, e.g. ``on(?a - movable, ?b - movable)``."""

    name: str
    parameters: tuple[Parameter, ...] = ()

    def __post_init__(self) -> None:
        check_name(self.name, "predicate")
        object.__setattr__(self, "parameters", tuple(self.parameters))
        check_unique((p.name for p in self.parameters), "parameter", f"predicate {self.name}")

    @property
    def arity(self) -> int:
        """Number of parameters."""
        return len(self.parameters)

    @property
    def types(self) -> tuple[str, ...]:
        """The parameter types, in order."""
        return tuple(p.type for p in self.parameters)

    def __call__(self, *objects: str) -> Atom:
        """The ground atom of this predicate over ``objects``."""
        if len(objects) != self.arity:
            raise LogicError(f"{self.name} takes {self.arity} arguments, got {len(objects)}")
        return Atom(self.name, objects)

    def __str__(self) -> str:
        return f"{self.name}({', '.join(str(p) for p in self.parameters)})"


@dataclass(frozen=True, order=True)
class Atom:
    """A ground atom: a predicate name applied to object names, e.g. ``on(a, b)``."""

    predicate: str
    objects: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        check_name(self.predicate, "predicate")
        object.__setattr__(self, "objects", tuple(self.objects))
        for o in self.objects:
            check_name(o, "object")

    def __str__(self) -> str:
        return f"{self.predicate}({','.join(self.objects)})"

    def to_pddl(self) -> str:
        """The atom as a PDDL literal, e.g. ``(on a b)``."""
        return "(" + " ".join((self.predicate, *self.objects)) + ")"

    @classmethod
    def parse(cls, text: str) -> Atom:
        """Parse ``on(a,b)`` or ``(on a b)``."""
        s = text.strip()
        if s.startswith("(") and s.endswith(")"):
            parts = s[1:-1].split()
            if not parts:
                raise LogicError(f"empty atom {text!r}")
            return cls(parts[0], tuple(parts[1:]))
        if "(" in s and s.endswith(")"):
            name, _, rest = s[:-1].partition("(")
            args = tuple(a.strip() for a in rest.split(",") if a.strip())
            return cls(name.strip(), args)
        return cls(s, ())


@dataclass(frozen=True, order=True)
class LiftedAtom:
    """A predicate applied to the parameters of an action, e.g. ``on(?o, ?u)``.

    ``variables`` are parameter names without the leading ``?``.
    """

    predicate: str
    variables: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        check_name(self.predicate, "predicate")
        object.__setattr__(self, "variables", tuple(self.variables))
        for v in self.variables:
            check_name(v, "variable")

    def ground(self, binding: Mapping[str, str]) -> Atom:
        """The ground atom under ``binding`` (variable name → object name)."""
        try:
            return Atom(self.predicate, tuple(binding[v] for v in self.variables))
        except KeyError as exc:
            raise LogicError(f"variable ?{exc.args[0]} of {self} is not bound") from None

    def __str__(self) -> str:
        return f"{self.predicate}({','.join('?' + v for v in self.variables)})"

    def to_pddl(self) -> str:
        """The atom as a PDDL literal, e.g. ``(on ?o ?u)``."""
        return "(" + " ".join((self.predicate, *("?" + v for v in self.variables))) + ")"
