"""Literals that a partially observed demonstration left unknown, filled in where the
demonstrations themselves decide them.

A step's images give three values per atom: observed true (``pre``), not observed
(``pre_unknown``), observed false (neither). Learning takes an unknown literal as no evidence
either way; but many unknowns are decided by what was seen next to them, under the frame
assumption of STRIPS (an action changes only atoms over its arguments, and each of them the same
way every time):

- **inertia of other objects**: an atom naming an object that is not among the action's
  arguments keeps its value across the step, so a value seen on one side is the value on the
  other;
- **inertia of non-effects**: an atom over the arguments whose lifted form was seen false after
  some instance is no add effect, and one seen true after an injective instance is no delete
  effect; across such a step a false (true) value carries forward, and a true (false) value
  after it carries back;
- **effects seen to happen**: a lifted atom seen to change from false to true at an instance and
  never seen false after one is an add effect, so it is true after every instance (a delete
  effect likewise false).

One episode's consecutive steps share a state when the post-image of one is the pre-image of the
next with the same unknowns (trace files; an ingested log's images between two actions when
nothing was seen to differ), so what is filled in after a step is known before the next. The
rules run until nothing more is decided, at most :data:`MAX_ROUNDS` rounds. Instances whose
arguments repeat take part only through the other objects' inertia. Fully observed steps come
back unchanged.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

from dominfer.logic.action import GroundAction
from dominfer.logic.atoms import Atom
from dominfer.logic.trajectory_file import SymbolicStep

if TYPE_CHECKING:
    from dominfer.inference.operators import Transition

MAX_ROUNDS = 20
"""Rounds of the rules before completion stops (each round fills what the last one decided)."""

_Lifted = tuple[str, tuple[int, ...]]  # predicate, argument positions of the action


@dataclass
class _State:
    """A mutable three-valued state: the atoms known true and those not observed."""

    true: set[Atom]
    unknown: set[Atom]

    def value(self, atom: Atom) -> bool | None:
        if atom in self.unknown:
            return None
        return atom in self.true

    def set(self, atom: Atom, value: bool) -> None:
        self.unknown.discard(atom)
        if value:
            self.true.add(atom)


@dataclass
class _Effects:
    """What the instances of one action show of a lifted atom, as STRIPS effects."""

    added: bool = False  # changed false → true at some injective instance
    deleted: bool = False  # changed true → false at some injective instance
    not_add: bool = False  # false after some instance
    not_delete: bool = False  # true after some injective instance

    @property
    def add(self) -> bool:
        return self.added and not self.not_add

    @property
    def delete(self) -> bool:
        return self.deleted and not self.not_delete and not self.add


@dataclass
class _Step:
    action: GroundAction
    before: _State
    after: _State
    positions: dict[str, int] = field(init=False)

    def __post_init__(self) -> None:
        args = self.action.objects
        self.positions = {o: i for i, o in enumerate(args)} if len(set(args)) == len(args) else {}

    @property
    def injective(self) -> bool:
        return len(self.positions) == len(self.action.objects)

    def other(self, atom: Atom) -> bool:
        """Whether the atom names an object that is not among the action's arguments."""
        return not all(o in self.action.objects for o in atom.objects)

    def lift(self, atom: Atom) -> _Lifted:
        """The atom over the action's argument positions (of an injective step)."""
        return (atom.predicate, tuple(self.positions[o] for o in atom.objects))


def complete(episodes: Iterable[Sequence[Transition]]) -> list[Sequence[Transition]]:
    """The steps of every episode with the unknown literals the demonstrations decide filled in
    (module docstring); fully observed episodes come back as they were."""
    episodes = list(episodes)
    if not any(s.pre_unknown or s.post_unknown for steps in episodes for s in steps):
        return episodes
    chains = [_chain(steps) for steps in episodes]
    steps = [s for chain in chains for s in chain]
    for _ in range(MAX_ROUNDS):
        if not _round(steps, _effects(steps)):
            break
    return [
        [
            SymbolicStep(
                s.action,
                frozenset(s.before.true),
                frozenset(s.after.true),
                frozenset(s.before.unknown),
                frozenset(s.after.unknown),
            )
            for s in chain
        ]
        for chain in chains
    ]


def _chain(steps: Sequence[Transition]) -> list[_Step]:
    out: list[_Step] = []
    for step in steps:
        shared = (
            bool(out)
            and out[-1].after.true == step.pre
            and out[-1].after.unknown == step.pre_unknown
        )
        before = out[-1].after if shared else _State(set(step.pre), set(step.pre_unknown))
        out.append(_Step(step.action, before, _State(set(step.post), set(step.post_unknown))))
    return out


def _effects(steps: Sequence[_Step]) -> dict[tuple[str, _Lifted], _Effects]:
    """Per action and lifted atom, what its instances show, over the atoms that are unknown
    somewhere (the only ones the rules need)."""
    wanted: set[tuple[str, _Lifted]] = set()
    for s in steps:
        if s.injective:
            for atom in s.before.unknown | s.after.unknown:
                if not s.other(atom):
                    wanted.add((s.action.name, s.lift(atom)))
    out = {key: _Effects() for key in wanted}
    for s in steps:
        args = s.action.objects
        for key in ((s.action.name, lifted) for lifted in _liftings(s, wanted)):
            predicate, positions = key[1]
            atom = Atom(predicate, tuple(args[i] for i in positions))
            before, after = s.before.value(atom), s.after.value(atom)
            effects = out[key]
            if after is False:
                effects.not_add = True
                effects.deleted |= s.injective and before is True
            elif after is True and s.injective:
                effects.not_delete = True
                effects.added |= before is False
    return out


def _liftings(step: _Step, wanted: set[tuple[str, _Lifted]]) -> Iterable[_Lifted]:
    """The wanted lifted atoms of the step's action that ground to an atom over its arguments
    (every one of them for an injective step, only the false-after ones matter otherwise)."""
    for name, lifted in wanted:
        if name == step.action.name and all(i < len(step.action.objects) for i in lifted[1]):
            yield lifted


def _round(steps: Sequence[_Step], effects: dict[tuple[str, _Lifted], _Effects]) -> bool:
    """One pass of the rules over every step; whether anything was filled in."""
    filled = False
    for s in steps:
        for atom in sorted(s.before.unknown | s.after.unknown):
            before, after = s.before.value(atom), s.after.value(atom)
            if s.other(atom):  # another object's atom: the step leaves it as it was
                if before is None and after is not None:
                    s.before.set(atom, after)
                    filled = True
                elif after is None and before is not None:
                    s.after.set(atom, before)
                    filled = True
                continue
            if not s.injective:  # repeated arguments: it may be either parameter's
                continue
            e = effects.get((s.action.name, s.lift(atom)), _Effects())
            if after is None:
                if e.add or (before is True and e.not_delete):
                    s.after.set(atom, True)
                    filled = True
                elif e.delete or (before is False and e.not_add):
                    s.after.set(atom, False)
                    filled = True
                after = s.after.value(atom)
            if before is None and after is not None:
                if after and e.not_add:  # not added, so it held
                    s.before.set(atom, True)
                    filled = True
                elif not after and e.not_delete:  # not deleted, so it was false
                    s.before.set(atom, False)
                    filled = True
    return filled
