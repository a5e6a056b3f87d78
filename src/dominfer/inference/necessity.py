"""Whether the observations need a learned literal: chances to take an action that were not taken.

Every pre-state of a trajectory is a *decision point*: the demonstrator chose one action there.
A *view* of an action at a decision point binds the action's parameters to distinct objects of
fitting types; its atoms are the state's atoms over those objects, each object replaced by its
parameter (``clear(b1)`` under ``x = b1`` is ``clear(?x)``). The views say which literals of a
precondition matter:

- a literal is **redundant** when no view satisfies the rest of the precondition and contradicts
  it: the rest already decides it in every observed state (an invariant of the traces, such as
  ``handempty`` ⇒ no ``holding``, or a mutex between an add effect and a kept precondition).
  Keeping it changes the action's applicability in no observed state;
- otherwise the k views (visits) that satisfy the rest but contradict the literal were chances
  to take the action that were never taken, while it was taken n times among the m views that
  satisfy the whole precondition. If the literal did not matter, n choices among m + k equal
  chances would all miss the k with probability ``(m / (m + k)) ** n``, the literal's *chance*.
  A small chance says the literal is needed; a large one that the observations cannot tell.

Partial observations (:attr:`~dominfer.inference.operators.Transition.pre_unknown`) take part as
they are: a view keeps the lifted atoms whose truth was not observed apart (``View.unknown``), a
view where the rest of the precondition is not known to hold is no chance at all, and one where
only the literal is unknown counts neither for it nor against it (``Chances.unseen``).

How untaken chances count depends on the demonstrator (:data:`CHANCE_MODELS`): a random walker
(``"uniform"``) would have taken the action anywhere it applied, so every untaken view is a
chance; a purposeful one (``"purposeful"``: plans, people) takes an action for what it changes,
so a view where the action would have changed nothing is no chance.

:mod:`dominfer.inference.operators` drops redundant literals and asks for a small chance only of
a negative precondition on an atom the action does not add.

Random walks choose uniformly among the applicable actions, which is the model of the chance;
plans are not random, but a plan that could have taken a shortcut and never did says the same.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from functools import cache

from dominfer.logic.action import Action, GroundAction, ObservedStep, State
from dominfer.logic.atoms import Atom, LiftedAtom
from dominfer.logic.terms import ROOT_TYPE, Object, TypeHierarchy

Fits = Callable[[str, str], bool]
"""``fits(obj, type)``: whether the object may fill a parameter of that type."""

MAX_VIEWS = 200_000
"""Views enumerated per action before the enumeration gives up (see :func:`views`)."""

CHANCE_MODELS = ("uniform", "purposeful")
"""How untaken views count as chances (module docstring)."""


@dataclass(frozen=True, eq=False)
class DecisionPoint:
    """A distinct pre-state (the atoms observed true, and those not observed), how often it was
    a decision point, what was chosen there, and the objects present."""

    state: State
    objects: tuple[str, ...]
    visits: int
    taken: Mapping[GroundAction, int]
    unknown: State = frozenset()


_Key = tuple[State, State, tuple[str, ...]]  # a decision point: true, unknown, objects


@dataclass(frozen=True, eq=False)
class Observations:
    """The decision points of some trajectories, and which objects fit which types."""

    points: tuple[DecisionPoint, ...]
    fits: Fits

    @classmethod
    def from_steps(
        cls,
        episodes: Iterable[tuple[Iterable[Object] | None, Iterable[ObservedStep]]],
        fits: Fits,
    ) -> Observations:
        """Decision points of ``episodes``: each a sequence of steps with the episode's objects,
        or ``None`` for the objects each step names."""
        visits: Counter[_Key] = Counter()
        taken: dict[_Key, Counter[GroundAction]] = {}
        for objects, steps in episodes:
            names = None if objects is None else tuple(sorted(o.name for o in objects))
            for step in steps:
                here = names
                if here is None:
                    named = {o for a in (*step.pre, *step.post) for o in a.objects}
                    named.update(o for a in step.pre_unknown for o in a.objects)
                    here = tuple(sorted(named | set(step.action.objects)))
                key = (step.pre, step.pre_unknown, here)
                visits[key] += 1
                taken.setdefault(key, Counter())[step.action] += 1
        points = tuple(
            DecisionPoint(state, objs, count, dict(taken[(state, unknown, objs)]), unknown)
            for (state, unknown, objs), count in visits.items()
        )
        return cls(points, fits)


def typed_fits(types: Mapping[str, str], hierarchy: TypeHierarchy) -> Fits:
    """Objects of known types; an object of no known type fits only ``object``."""

    def fits(obj: str, wanted: str) -> bool:
        have = types.get(obj)
        if have is None:
            return wanted == ROOT_TYPE
        return hierarchy.is_subtype(have, wanted)

    return fits


def slot_fits(
    steps: Iterable[ObservedStep],
    predicate_types: Mapping[str, tuple[str, ...]],
    action_types: Mapping[str, tuple[str, ...]],
    hierarchy: TypeHierarchy,
) -> Fits:
    """Objects typed by the slots they fill: one fits a parameter type when some predicate or
    action slot it fills asks for that type or a subtype of it."""
    slots: dict[str, set[str]] = {}

    def note(objects: tuple[str, ...], types: tuple[str, ...] | None) -> None:
        if types is None or len(types) != len(objects):
            return
        for o, t in zip(objects, types, strict=True):
            slots.setdefault(o, set()).add(t)

    for step in steps:
        for atom in (*step.pre, *step.post, *step.pre_unknown):
            note(atom.objects, predicate_types.get(atom.predicate))
        note(step.action.objects, action_types.get(step.action.name))

    def fits(obj: str, wanted: str) -> bool:
        return any(t in hierarchy and hierarchy.is_subtype(t, wanted) for t in slots.get(obj, ()))

    return fits


@dataclass(frozen=True)
class View:
    """An action's parameters bound at a decision point: the lifted atoms that hold, how often
    the point was visited, how often the action was taken with that binding there, and the
    lifted atoms whose truth was not observed."""

    atoms: frozenset[LiftedAtom]
    visits: int
    taken: int
    unknown: frozenset[LiftedAtom] = frozenset()

    def changes(self, add: frozenset[LiftedAtom], delete: frozenset[LiftedAtom]) -> bool:
        """Whether an action with these effects could change something here: an add effect
        not known to hold, or a delete effect (that it does not also add) not known false."""
        return bool(add - self.atoms) or bool((delete - add) & (self.atoms | self.unknown))


def _bindings(
    signature: Action, point: DecisionPoint, core: Sequence[LiftedAtom], fits: Fits
) -> Iterator[dict[str, str]]:
    """Distinct, type-fitting bindings of the parameters under which every ``core`` atom holds."""
    state = point.state
    if any(not a.variables and a.ground({}) not in state for a in core):
        return
    params = signature.parameters
    choices = [[o for o in point.objects if fits(o, p.type)] for p in params]
    # check each core atom as soon as its last variable is bound
    order = [p.name for p in params]
    due: list[list[LiftedAtom]] = [[] for _ in params]
    for atom in core:
        if atom.variables:
            due[max(order.index(v) for v in atom.variables)].append(atom)
    binding: dict[str, str] = {}
    used: set[str] = set()

    def extend(i: int) -> Iterator[dict[str, str]]:
        if i == len(params):
            yield dict(binding)
            return
        name = order[i]
        for obj in choices[i]:
            if obj in used:
                continue
            binding[name] = obj
            if all(a.ground(binding) in state for a in due[i]):
                used.add(obj)
                yield from extend(i + 1)
                used.discard(obj)
            del binding[name]

    yield from extend(0)


def views(
    observations: Observations,
    signature: Action,
    core: Iterable[LiftedAtom],
    predicates: frozenset[str],
) -> list[View] | None:
    """The views of ``signature`` at every decision point under which the ``core`` atoms hold,
    with atoms over ``predicates``; ``None`` when there are more than :data:`MAX_VIEWS`."""
    core = sorted(core)
    out: list[View] = []
    for point in observations.points:
        atoms = [a for a in point.state if a.predicate in predicates]
        unknown = [a for a in point.unknown if a.predicate in predicates]
        for binding in _bindings(signature, point, core, observations.fits):
            if len(out) >= MAX_VIEWS:
                return None
            inverse = {o: p for p, o in binding.items()}
            args = tuple(binding[p.name] for p in signature.parameters)
            taken = point.taken.get(GroundAction(signature.name, args), 0)
            out.append(View(_lift(atoms, inverse), point.visits, taken, _lift(unknown, inverse)))
    return out


def _lift(atoms: Iterable[Atom], inverse: Mapping[str, str]) -> frozenset[LiftedAtom]:
    return frozenset(
        _lifted(a.predicate, tuple(inverse[o] for o in a.objects))
        for a in atoms
        if all(o in inverse for o in a.objects)
    )


@cache
def _lifted(predicate: str, variables: tuple[str, ...]) -> LiftedAtom:
    """One lifted atom per name and variables: views build the same ones over and over."""
    return LiftedAtom(predicate, variables)


@dataclass(frozen=True)
class Chances:
    """What the views say about one literal given the rest of a precondition."""

    within: int  # visits of views where the whole precondition held
    taken: int  # instances among them
    against: int  # untaken visits of views where the rest held and the literal did not
    unseen: int = 0  # visits of views where the rest held and the literal was not observed

    @property
    def redundant(self) -> bool:
        """No view satisfied the rest and contradicted the literal."""
        return self.against == 0

    @property
    def probability(self) -> float:
        """``(m / (m + k)) ** n``: the chance that the instances all missed the views against the
        literal if it did not matter (1 when there are none)."""
        if not self.against or not self.taken:
            return 1.0
        return (self.within / (self.within + self.against)) ** self.taken


def chances(
    views: Iterable[View],
    literal: LiftedAtom,
    positive: bool,
    positives: frozenset[LiftedAtom],
    negatives: frozenset[LiftedAtom] = frozenset(),
    effects: tuple[frozenset[LiftedAtom], frozenset[LiftedAtom]] | None = None,
) -> Chances:
    """The views for and against ``literal``, a positive or a negative precondition, given the
    rest of the precondition (``positives``, ``negatives``): only views where the rest is known
    to hold count, and one where the literal was not observed is ``unseen``. With ``effects``
    (the action's add and delete effects), a view where the action would change nothing is no
    chance (the ``"purposeful"`` model)."""
    m = n = k = unseen = 0
    for view in views:
        if not positives <= view.atoms or negatives & (view.atoms | view.unknown):
            continue
        if effects is not None and not view.changes(*effects):
            continue
        if literal in view.unknown:
            unseen += view.visits - view.taken
        elif (literal in view.atoms) == positive:  # the whole precondition holds
            m += view.visits
            n += view.taken
        else:
            k += view.visits - view.taken
    return Chances(m, n, k, unseen)


def holds_everywhere(observations: Observations, signature: Action, atom: LiftedAtom) -> bool:
    """Whether ``atom`` holds under every distinct, type-fitting binding of its variables at
    every decision point where it was observed: a static fact of every object, about which the
    views say nothing."""
    variables = sorted(set(atom.variables))
    partial = Action(signature.name, tuple(p for p in signature.parameters if p.name in variables))
    for point in observations.points:
        for binding in _bindings(partial, point, (), observations.fits):
            ground = atom.ground(binding)
            if ground not in point.state and ground not in point.unknown:
                return False
    return True
