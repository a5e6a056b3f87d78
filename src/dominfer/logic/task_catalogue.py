"""The task catalogue: every task's name, description, object range and kind, as plain data.

A task of the simulator (:mod:`dominfer.sim.tasks`) is one of these plus a problem sampler and a
reference domain. The catalogue holds dominfer's twelve tasks from the start, so that datasets and
models can check a task name, or ask whether a task is composed, without loading the simulator;
``sim.tasks`` registers its samplers against these entries. A new task (a plugin's) is added with
:func:`add_task`, which ``sim.tasks.register_task`` calls when it is given a :class:`TaskInfo`.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType

from dominfer.errors import LogicError, UnknownNameError

MAX_OBJECTS = 15  # the most movables any task samples (see TaskInfo.max_objects)
PAPER_MAX_OBJECTS = 9  # the paper's experiments stop here


@dataclass(frozen=True, order=True)
class TaskInfo:
    """What a task is, apart from how its problems are sampled and solved."""

    name: str
    description: str
    composed: bool = False  # composed tasks are never seen in training
    min_objects: int = 2  # the fewest movables a problem of the task has
    # The most movables the task's fixtures allow: trays hold 9, a region 4, a tower of 12 cubes
    # is the arm's reach, 12 sheets of paper fill the table (measured with the reference domain).
    max_objects: int = MAX_OBJECTS

    def __post_init__(self) -> None:
        if not self.name or not self.name.replace("_", "").isalnum():
            raise LogicError(f"{self.name!r} cannot name a task", hint="use letters, digits, '_'")
        if not 1 <= self.min_objects <= self.max_objects:
            raise LogicError(
                f"task {self.name}: objects must range over 1 <= min <= max, got "
                f"{self.min_objects} to {self.max_objects}"
            )


_BUILTIN = (
    TaskInfo("stacking", "Stack all cubes into one tower, in a given order.", max_objects=12),
    TaskInfo("unstacking", "Take towers of cubes apart onto the table."),
    TaskInfo("sorting", "Carry each cube into the region of its colour.", max_objects=12),
    TaskInfo("washing", "Wash every food item in the sink.", max_objects=9),
    TaskInfo("grilling", "Cook every food item on the stove.", max_objects=9),
    TaskInfo("cooking", "Wash every food item, then cook it.", max_objects=9),
    TaskInfo("table_cleaning", "Put everything on the table into the bin.", max_objects=9),
    TaskInfo("painting", "Hold the pen and draw on every sheet of paper.", max_objects=12),
    TaskInfo("hanoi", "Move the tower of disks to the last peg (Towers of Hanoi)."),
    TaskInfo(
        "unpack_and_cook",
        "Take the food out of the bin and cook it.",
        composed=True,
        max_objects=9,
    ),
    TaskInfo(
        "cook_and_plate",
        "Cook the food, then serve each item on its plate.",
        composed=True,
        max_objects=14,
    ),
    TaskInfo("labeling", "Hold the pen and label every cube.", composed=True),
)

_TASKS: dict[str, TaskInfo] = {t.name: t for t in _BUILTIN}
TASK_CATALOGUE: Mapping[str, TaskInfo] = MappingProxyType(_TASKS)
"""Task name → its entry, in registration order (dominfer's twelve first)."""


def add_task(info: TaskInfo) -> TaskInfo:
    """Add a new task to the catalogue; the entry. Adding an equal entry again changes nothing;
    another entry under a known name is a :class:`~dominfer.errors.LogicError`."""
    known = _TASKS.get(info.name)
    if known is not None and known != info:
        raise LogicError(
            f"task {info.name!r} is in the catalogue already, as {known}",
            hint="give the new task another name",
        )
    _TASKS[info.name] = info
    return info


def task_info(name: str) -> TaskInfo:
    """The entry of task ``name``; an unknown name lists the known ones."""
    try:
        return _TASKS[name]
    except KeyError:
        raise UnknownNameError("task", name, _TASKS) from None


def is_composed(name: str | None) -> bool:
    """True for a composed task (never in training); unknown tasks count as basic."""
    info = _TASKS.get(name) if name is not None else None
    return info is not None and info.composed
