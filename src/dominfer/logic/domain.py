"""Planning domains and their restriction to a domain set ω."""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from functools import total_ordering

from dominfer.errors import LogicError, UnknownNameError
from dominfer.logic.action import Action
from dominfer.logic.atoms import Predicate
from dominfer.logic.terms import Type, TypeHierarchy, check_name, check_unique


@total_ordering
@dataclass(frozen=True)
class Domain:
    """A typed STRIPS domain with negative preconditions.

    Validated on construction: every literal names a declared predicate with the right arity, and
    every parameter has a declared type. Immutable and hashable, so candidate domains of the
    search can be deduplicated and cached.
    """

    name: str
    types: TypeHierarchy
    predicates: frozenset[Predicate]
    actions: frozenset[Action]
    _predicates: Mapping[str, Predicate] = field(init=False, repr=False, compare=False)
    _actions: Mapping[str, Action] = field(init=False, repr=False, compare=False)

    def __init__(
        self,
        name: str,
        types: TypeHierarchy | Iterable[Type] = (),
        predicates: Iterable[Predicate] = (),
        actions: Iterable[Action] = (),
    ) -> None:
        check_name(name, "domain")
        hierarchy = types if isinstance(types, TypeHierarchy) else TypeHierarchy(types)
        preds = tuple(predicates)
        acts = tuple(actions)
        where = f"domain {name}"
        check_unique((p.name for p in preds), "predicate", where)
        check_unique((a.name for a in acts), "action", where)
        by_pred = {p.name: p for p in preds}
        for p in preds:
            for param in p.parameters:
                if param.type not in hierarchy:
                    raise UnknownNameError("type", param.type, hierarchy.names)
        for a in acts:
            for param in a.parameters:
                if param.type not in hierarchy:
                    raise UnknownNameError("type", param.type, hierarchy.names)
            for atom in a.literals():
                pred = by_pred.get(atom.predicate)
                if pred is None:
                    raise LogicError(
                        f"{atom} uses undeclared predicate {atom.predicate!r}",
                        where=f"{where}, action {a.name}",
                        subject=atom.predicate,
                    )
                if len(atom.variables) != pred.arity:
                    raise LogicError(
                        f"{atom} has {len(atom.variables)} arguments, {pred.name} takes "
                        f"{pred.arity}",
                        where=f"{where}, action {a.name}",
                        subject=atom.predicate,
                    )
        object.__setattr__(self, "name", name)
        object.__setattr__(self, "types", hierarchy)
        object.__setattr__(self, "predicates", frozenset(preds))
        object.__setattr__(self, "actions", frozenset(acts))
        object.__setattr__(self, "_predicates", by_pred)
        object.__setattr__(self, "_actions", {a.name: a for a in acts})

    def _key(self) -> tuple[object, ...]:
        return (self.name, tuple(sorted(self.predicates)), tuple(sorted(self.actions)))

    def __lt__(self, other: object) -> bool:
        if not isinstance(other, Domain):
            return NotImplemented
        return self._key() < other._key()

    @property
    def predicate_names(self) -> frozenset[str]:
        """Names of the declared predicates."""
        return frozenset(self._predicates)

    @property
    def action_names(self) -> frozenset[str]:
        """Names of the declared actions."""
        return frozenset(self._actions)

    def predicate(self, name: str) -> Predicate:
        """The predicate called ``name``."""
        try:
            return self._predicates[name]
        except KeyError:
            raise UnknownNameError("predicate", name, self._predicates) from None

    def action(self, name: str) -> Action:
        """The action called ``name``."""
        try:
            return self._actions[name]
        except KeyError:
            raise UnknownNameError("action", name, self._actions) from None

    def sorted_predicates(self) -> tuple[Predicate, ...]:
        """Predicates sorted by name."""
        return tuple(self._predicates[n] for n in sorted(self._predicates))

    def sorted_actions(self) -> tuple[Action, ...]:
        """Actions sorted by name."""
        return tuple(self._actions[n] for n in sorted(self._actions))

    def restrict(self, predicates: Iterable[str], actions: Iterable[str]) -> Domain:
        """The sub-domain of the domain set ω = ``predicates`` ∪ ``actions``.

        Keeps only the named predicates and actions and drops every literal that mentions a
        removed predicate. Names must belong to this domain.
        """
        keep_p = frozenset(predicates)
        keep_a = frozenset(actions)
        for n in keep_p - self._predicates.keys():
            raise UnknownNameError("predicate", n, self._predicates)
        for n in keep_a - self._actions.keys():
            raise UnknownNameError("action", n, self._actions)
        return Domain(
            self.name,
            self.types,
            (self._predicates[n] for n in keep_p),
            (self._actions[n].keep_predicates(keep_p) for n in keep_a),
        )

    def with_actions(self, actions: Iterable[Action]) -> Domain:
        """The same types and predicates with ``actions`` replacing those of the same name."""
        merged = dict(self._actions)
        merged.update({a.name: a for a in actions})
        return Domain(self.name, self.types, self.predicates, merged.values())

    def size(self) -> int:
        """|ω|: the number of predicates plus the number of actions."""
        return len(self._predicates) + len(self._actions)

    def __str__(self) -> str:
        return f"Domain {self.name}: {len(self.predicates)} predicates, {len(self.actions)} actions"
