"""The conventions that action names carry, in one place.

- A reference domain may split a skill into variants, ``skill__variant`` (``pick__from_sink``): a
  step of either runs the vocabulary's skill ``pick``.
- The TAMP loop forbids a failed first step by splitting an action into two copies,
  ``a__first`` and ``a__later`` (:func:`dominfer.planning.execute.forbidding`); a plan of that
  domain is read back with :func:`unsplit`. Those two suffixes, and predicates starting with
  ``dominfer_``, are reserved: a domain read from PDDL may not use them.
"""

from __future__ import annotations

from dominfer.errors import LogicError
from dominfer.logic.action import GroundAction

VARIANT_SEPARATOR = "__"
FIRST_SUFFIX = "__first"  # the copy of an action that may run as the first step
LATER_SUFFIX = "__later"  # the copy that runs after the first step
SPLIT_SUFFIXES = (FIRST_SUFFIX, LATER_SUFFIX)
RESERVED_PREDICATE_PREFIX = "dominfer_"  # bookkeeping predicates of the TAMP loop


def skill_name(action: str) -> str:
    """The skill an action name runs: ``pick__from_sink`` and ``pick__first`` run ``pick``."""
    return action.split(VARIANT_SEPARATOR, 1)[0]


def skill_action(step: GroundAction) -> GroundAction:
    """``step`` as the vocabulary action its skill executes (variant suffixes removed)."""
    return GroundAction(skill_name(step.name), step.objects)


def unsplit(step: GroundAction) -> GroundAction:
    """A step of a domain with split copies as the step of the domain they were made from."""
    for suffix in SPLIT_SUFFIXES:
        if step.name.endswith(suffix):
            return GroundAction(step.name[: -len(suffix)], step.objects)
    return step


def check_not_reserved(name: str, kind: str) -> None:
    """Raise :class:`LogicError` when a domain's own ``name`` uses a reserved convention."""
    if kind == "action" and name.endswith(SPLIT_SUFFIXES):
        raise LogicError(
            f"action name {name!r} ends with a reserved suffix",
            hint=f"{' and '.join(SPLIT_SUFFIXES)} name the TAMP loop's split copies",
            subject=name,
        )
    if kind == "predicate" and name.startswith(RESERVED_PREDICATE_PREFIX):
        raise LogicError(
            f"predicate name {name!r} starts with the reserved {RESERVED_PREDICATE_PREFIX!r}",
            hint="that prefix names the TAMP loop's bookkeeping predicates",
            subject=name,
        )
