"""Planning problems: typed objects, an initial state and a conjunctive goal."""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from functools import total_ordering

from dominfer.errors import LogicError, UnknownNameError
from dominfer.logic.action import State
from dominfer.logic.atoms import Atom
from dominfer.logic.domain import Domain
from dominfer.logic.terms import Object, check_name, check_unique


@total_ordering
@dataclass(frozen=True)
class Problem:
    """A planning problem. The goal is a conjunction of positive and negative ground atoms."""

    name: str
    domain_name: str
    objects: frozenset[Object]
    init: State
    goal: frozenset[Atom]
    negative_goal: frozenset[Atom] = frozenset()
    _objects: Mapping[str, Object] = field(init=False, repr=False, compare=False)

    def __init__(
        self,
        name: str,
        domain_name: str,
        objects: Iterable[Object],
        init: Iterable[Atom],
        goal: Iterable[Atom],
        negative_goal: Iterable[Atom] = (),
    ) -> None:
        check_name(name, "problem")
        check_name(domain_name, "domain")
        objs = tuple(objects)
        where = f"problem {name}"
        check_unique((o.name for o in objs), "object", where)
        by_name = {o.name: o for o in objs}
        init_s, goal_s, neg_s = frozenset(init), frozenset(goal), frozenset(negative_goal)
        for part, atoms in (("init", init_s), ("goal", goal_s), ("goal", neg_s)):
            for atom in atoms:
                for o in atom.objects:
                    if o not in by_name:
                        raise LogicError(
                            f"{atom} in the {part} names undeclared object {o!r}", where=where
                        )
        both = goal_s & neg_s
        if both:
            raise LogicError(f"goal asks for {min(both)} and its negation", where=where)
        object.__setattr__(self, "name", name)
        object.__setattr__(self, "domain_name", domain_name)
        object.__setattr__(self, "objects", frozenset(objs))
        object.__setattr__(self, "init", init_s)
        object.__setattr__(self, "goal", goal_s)
        object.__setattr__(self, "negative_goal", neg_s)
        object.__setattr__(self, "_objects", by_name)

    def _key(self) -> tuple[object, ...]:
        return (
            self.name,
            self.domain_name,
            tuple(sorted(self.objects)),
            tuple(sorted(self.init)),
            tuple(sorted(self.goal)),
            tuple(sorted(self.negative_goal)),
        )

    def __lt__(self, other: object) -> bool:
        if not isinstance(other, Problem):
            return NotImplemented
        return self._key() < other._key()

    def object(self, name: str) -> Object:
        """The object called ``name``."""
        try:
            return self._objects[name]
        except KeyError:
            raise UnknownNameError("object", name, self._objects) from None

    def sorted_objects(self) -> tuple[Object, ...]:
        """Objects sorted by name."""
        return tuple(self._objects[n] for n in sorted(self._objects))

    def goal_holds(self, state: State) -> bool:
        """True when every positive goal atom holds in ``state`` and no negative one does."""
        return self.goal <= state and not (self.negative_goal & state)

    def check_against(self, domain: Domain) -> None:
        """Raise :class:`LogicError` unless the problem is well-formed for ``domain``.

        Object types must be declared by the domain; atoms must use declared predicates with the
        right arity and objects of fitting types.
        """
        where = f"problem {self.name}"
        for o in self.objects:
            if o.type not in domain.types:
                raise UnknownNameError("type", o.type, domain.types.names)
        for atom in (*self.init, *self.goal, *self.negative_goal):
            pred = domain.predicate(atom.predicate)
            if len(atom.objects) != pred.arity:
                raise LogicError(
                    f"{atom} has {len(atom.objects)} arguments, {pred.name} takes {pred.arity}",
                    where=where,
                )
            for obj, param in zip(atom.objects, pred.parameters, strict=True):
                if not domain.types.is_subtype(self._objects[obj].type, param.type):
                    raise LogicError(
                        f"{atom}: {obj} is a {self._objects[obj].type}, "
                        f"{pred.name} expects a {param.type}",
                        where=where,
                    )

    def restrict(self, predicates: Iterable[str]) -> Problem:
        """The problem with every atom over a predicate outside ``predicates`` dropped."""
        keep = frozenset(predicates)
        return Problem(
            self.name,
            self.domain_name,
            self.objects,
            (a for a in self.init if a.predicate in keep),
            (a for a in self.goal if a.predicate in keep),
            (a for a in self.negative_goal if a.predicate in keep),
        )
