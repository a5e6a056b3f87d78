"""What a task is, apart from how its problems are sampled and solved: :class:`TaskInfo`.

A task (:mod:`dominfer.logic.tasks`) is one of these plus a problem sampler and, optionally, a
reference domain, registered through a plugin. Datasets and models check task names and ask
whether a task is composed through :mod:`dominfer.logic.tasks`, without loading the simulator.
"""

from __future__ import annotations

from dataclasses import dataclass

from dominfer.errors import LogicError

MAX_OBJECTS = 15  # the most movables any of dominfer's tasks samples (see TaskInfo.max_objects)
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
