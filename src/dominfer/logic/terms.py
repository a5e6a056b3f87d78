"""Names, types, typed parameters and objects: the terms the symbolic core is built from."""

from __future__ import annotations

import re
from collections.abc import Iterable
from dataclasses import dataclass, field

from dominfer.errors import LogicError, UnknownNameError

ROOT_TYPE = "object"

# Fast Downward lower-cases every name it reads, so only lower-case names survive a round trip.
_NAME = re.compile(r"^[a-z][a-z0-9_\-]*$")


# Words of the PDDL grammar that the pddl library will not read back as names.
RESERVED = frozenset(
    {
        "and", "or", "not", "imply", "forall", "exists", "when", "either", "define", "domain",
        "problem", "increase", "decrease", "assign", "scale-up", "scale-down", "minimize",
        "maximize", "total-time", "oneof", "object",
    }
)  # fmt: skip


def check_name(name: str, kind: str) -> None:
    """Raise :class:`LogicError` unless ``name`` is a PDDL name that survives Fast Downward."""
    if not isinstance(name, str) or not _NAME.match(name):
        raise LogicError(
            f"{kind} name {name!r} is not a valid name",
            hint="use lower-case letters, digits, '_' and '-', starting with a letter",
        )
    if name in RESERVED and not (kind == "type" and name == ROOT_TYPE):
        raise LogicError(f"{kind} name {name!r} is a PDDL keyword", hint="choose another name")


@dataclass(frozen=True, order=True)
class Type:
    """A PDDL type; every type but ``object`` has a parent."""

    name: str
    parent: str | None = ROOT_TYPE

    def __post_init__(self) -> None:
        check_name(self.name, "type")
        if self.name == ROOT_TYPE:
            if self.parent is not None:
                raise LogicError(f"type {ROOT_TYPE!r} is the root and has no parent")
        elif self.parent is None:
            raise LogicError(f"type {self.name!r} has no parent", hint=f"use {ROOT_TYPE!r}")
        else:
            check_name(self.parent, "type")
            if self.parent == self.name:
                raise LogicError(f"type {self.name!r} is its own parent")


@dataclass(frozen=True)
class TypeHierarchy:
    """A closed set of types, always including ``object``, without cycles."""

    types: frozenset[Type]
    _chains: dict[str, tuple[str, ...]] = field(init=False, repr=False, compare=False, hash=False)

    def __init__(self, types: Iterable[Type] = ()) -> None:
        given = {t.name: t for t in types}
        given.setdefault(ROOT_TYPE, Type(ROOT_TYPE, None))
        object.__setattr__(self, "types", frozenset(given.values()))
        chains: dict[str, tuple[str, ...]] = {}
        for name in given:
            chain = [name]
            parent = given[name].parent
            while parent is not None:
                if parent not in given:
                    raise UnknownNameError("type", parent, given)
                if parent in chain:
                    raise LogicError(f"type hierarchy has a cycle through {parent!r}")
                chain.append(parent)
                parent = given[parent].parent
            chains[name] = tuple(chain)
        object.__setattr__(self, "_chains", chains)

    def __contains__(self, name: object) -> bool:
        return name in self._chains

    @property
    def names(self) -> frozenset[str]:
        """The names of every type."""
        return frozenset(self._chains)

    def ancestors(self, name: str) -> tuple[str, ...]:
        """``name`` and all its ancestors, nearest first, ending with ``object``."""
        try:
            return self._chains[name]
        except KeyError:
            raise UnknownNameError("type", name, self._chains) from None

    def is_subtype(self, name: str, ancestor: str) -> bool:
        """True when ``name`` is ``ancestor`` or descends from it."""
        return ancestor in self.ancestors(name)

    def sorted(self) -> tuple[Type, ...]:
        """Types in a deterministic order, parents before children."""
        return tuple(sorted(self.types, key=lambda t: (len(self._chains[t.name]), t.name)))


@dataclass(frozen=True, order=True)
class Parameter:
    """A typed parameter of a predicate or an action, named without the leading ``?``."""

    name: str
    type: str = ROOT_TYPE

    def __post_init__(self) -> None:
        check_name(self.name, "parameter")
        check_name(self.type, "type")

    def __str__(self) -> str:
        return f"?{self.name} - {self.type}"


@dataclass(frozen=True, order=True)
class Object:
    """A typed object of a problem."""

    name: str
    type: str = ROOT_TYPE

    def __post_init__(self) -> None:
        check_name(self.name, "object")
        check_name(self.type, "type")

    def __str__(self) -> str:
        return f"{self.name} - {self.type}"


def check_unique(names: Iterable[str], kind: str, where: str) -> None:
    """Raise :class:`LogicError` when a name occurs twice."""
    seen: set[str] = set()
    for name in names:
        if name in seen:
            raise LogicError(f"{kind} {name!r} is declared twice", where=where)
        seen.add(name)
