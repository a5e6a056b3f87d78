"""The typical effect of an action: the changes by which segmentation names a demonstration's step.

An action's preconditions and effects are learned; what is given, when the action is registered,
is only how to recognise it in an unlabelled demonstration: the changes it typically makes
(``+holding(o)``, ``-on_table(o)``, …), which of them are key (must be seen for the action to be
named), the predicate whose switch marks the moment it happens, and context atoms that hold before
it. :mod:`dominfer.ingest.segment.action_effects` matches observed changes against them.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

from dominfer.errors import LogicError
from dominfer.logic.atoms import LiftedAtom

HOLDING = "holding"
"""The predicate whose switch marks a grasp or a release, the default event of an action."""


@dataclass(frozen=True)
class Change:
    """An expected change: one of ``atoms`` appears (``+``) or disappears (``-``).

    A ``key`` change must be observed (where it is observable) for the action to be named at all.
    Variables that are not parameters of the action match any object.
    """

    sign: Literal["+", "-"]
    atoms: tuple[LiftedAtom, ...]
    key: bool = False

    def __str__(self) -> str:
        return self.sign + "|".join(str(a) for a in self.atoms) + ("!" if self.key else "")


@dataclass(frozen=True)
class ActionEffect:
    """The typical effect of an action, by which a segment is named.

    ``parameters`` are the action's parameter names in order; ``event`` is the predicate whose
    switch marks the moment the action happens; ``requires`` are atoms that hold in the
    pre-image (context, e.g. the pen is held while drawing).
    """

    action: str
    parameters: tuple[str, ...]
    changes: tuple[Change, ...]
    event: str
    requires: tuple[LiftedAtom, ...] = ()
    description: str = ""

    @property
    def arity(self) -> int:
        """Number of parameters."""
        return len(self.parameters)

    @property
    def grasps(self) -> bool:
        """True when the action takes an object into the hand (a key ``+holding``)."""
        return any(c.key and c.sign == "+" and _mentions(c, HOLDING) for c in self.changes)

    @property
    def releases(self) -> bool:
        """True when the action lets go of the held object (a key ``-holding``)."""
        return any(c.key and c.sign == "-" and _mentions(c, HOLDING) for c in self.changes)


def _mentions(change: Change, predicate: str) -> bool:
    return any(a.predicate == predicate for a in change.atoms)


def lifted_atom(text: str) -> LiftedAtom:
    """The atom written ``on(o,u)`` (no spaces needed) as a lifted atom."""
    name, paren, rest = text.strip().partition("(")
    if not paren or not rest.endswith(")"):
        raise LogicError(f"{text!r} is not an atom written like on(o,u)")
    args = tuple(a.strip() for a in rest[:-1].split(",") if a.strip())
    return LiftedAtom(name.strip(), args)


def parse_change(text: str) -> Change:
    """The change written ``+on(o,u)!``: a sign, atoms separated by ``|``, ``!`` for a key."""
    sign, body = text[:1], text[1:]
    if sign not in ("+", "-"):
        raise LogicError(f"effect change {text!r} must start with + or -")
    key = body.endswith("!")
    atoms = tuple(lifted_atom(a) for a in body.rstrip("!").split("|"))
    return Change("+" if sign == "+" else "-", atoms, key)


def parse_effect(
    action: str,
    parameters: Sequence[str],
    changes: Sequence[str],
    *,
    event: str = HOLDING,
    requires: Sequence[str] = (),
    description: str = "",
) -> ActionEffect:
    """The typical effect of ``action`` (parameters ``parameters``) from its written changes
    (see :func:`parse_change`); LogicError when it is malformed or has no key change."""
    effect = ActionEffect(
        action,
        tuple(parameters),
        tuple(parse_change(c) for c in changes),
        event,
        tuple(lifted_atom(r) for r in requires),
        description,
    )
    if not any(c.key for c in effect.changes):
        raise LogicError(
            f"the effect of action {action!r} has no key change",
            hint="mark the change that must be seen with a trailing '!', e.g. +in_bowl(o)!",
        )
    return effect
