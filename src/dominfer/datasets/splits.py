"""Deterministic splits of a dataset's problems: by task (leave one out) and by seed.

A :class:`Split` decides from a problem's task and id alone, never from the order of the rows or a
random state, so the same dataset gives the same split on every machine. Composed tasks are never
in a training part: they exist to test generalisation to tasks never seen.

Text forms (the ``split=`` argument of :func:`~dominfer.datasets.training.load_training_view`
and the CLI): ``all``; ``seed:train`` / ``seed:test`` (optionally ``seed:test:0.25`` for the test
fraction); ``task:<name>:train`` / ``task:<name>:test`` (leave ``<name>`` out).
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from typing import Literal

from dominfer.errors import DatasetError
from dominfer.logic.tasks import is_composed, task_info

SplitBy = Literal["all", "task", "seed"]
Part = Literal["train", "test"]
DEFAULT_TEST_FRACTION = 0.2


def seed_fraction(problem_id: str, salt: str = "") -> float:
    """A number in [0, 1) fixed by the problem's id: where the seed split puts it."""
    digest = hashlib.sha256(f"{salt}/{problem_id}".encode()).digest()
    return int.from_bytes(digest[:8], "big") / 2.0**64


@dataclass(frozen=True)
class Split:
    """Which problems a view holds.

    - ``by="all"``: every problem;
    - ``by="task"``: ``part="test"`` holds the problems of ``held_out``; ``part="train"`` those of
      every other basic task;
    - ``by="seed"``: a problem is in ``test`` when :func:`seed_fraction` of its id is below
      ``test_fraction``; ``train`` holds the rest of the basic tasks' problems, and composed
      tasks' problems are always in ``test``.
    """

    by: SplitBy = "all"
    part: Part = "train"
    held_out: str | None = None  # by task: the task left out
    test_fraction: float = DEFAULT_TEST_FRACTION  # by seed
    salt: str = ""  # by seed: another salt gives another, equally deterministic, split

    def __post_init__(self) -> None:
        if self.by not in ("all", "task", "seed"):
            raise DatasetError(f"unknown split kind {self.by!r}", hint="use all, task or seed")
        if self.part not in ("train", "test"):
            raise DatasetError(f"unknown split part {self.part!r}", hint="use train or test")
        if self.by == "task":
            if self.held_out is None:
                raise DatasetError("a split by task names the task it leaves out")
            task_info(self.held_out)  # an unknown name lists the known ones
        if not 0.0 < self.test_fraction < 1.0:
            raise DatasetError(f"test_fraction must lie in (0, 1), got {self.test_fraction}")

    @classmethod
    def parse(cls, text: str) -> Split:
        """A split from its text form (module docstring)."""
        parts = text.split(":")
        if parts == ["all"]:
            return cls()
        if parts[0] == "seed" and len(parts) in (2, 3) and parts[1] in ("train", "test"):
            try:
                fraction = float(parts[2]) if len(parts) == 3 else DEFAULT_TEST_FRACTION
            except ValueError:
                fraction = -1.0  # refused below, with the others
            if fraction != -1.0:
                return cls("seed", _part(parts[1]), test_fraction=fraction)
        if parts[0] == "task" and len(parts) == 3 and parts[2] in ("train", "test"):
            return cls("task", _part(parts[2]), held_out=parts[1])
        raise DatasetError(
            f"cannot read split {text!r}",
            hint="use all, seed:train, seed:test[:FRACTION], task:NAME:train or task:NAME:test",
        )

    def __str__(self) -> str:
        if self.by == "all":
            return "all"
        if self.by == "task":
            return f"task:{self.held_out}:{self.part}"
        return f"seed:{self.part}:{self.test_fraction:g}"

    def contains(self, task: str | None, problem_id: str) -> bool:
        """True when the problem ``problem_id`` of ``task`` belongs to this split."""
        composed = is_composed(task)
        if self.by == "all":
            return True
        if self.by == "task":
            if self.part == "test":
                return task == self.held_out
            return not composed and task != self.held_out
        in_test = composed or seed_fraction(problem_id, self.salt) < self.test_fraction
        return in_test if self.part == "test" else not in_test


def _part(text: str) -> Part:
    return "train" if text == "train" else "test"


def leave_one_task_out(tasks: list[str] | tuple[str, ...]) -> list[tuple[Split, Split]]:
    """(train, test) for every basic task of ``tasks`` left out in turn, in the given order."""
    return [
        (Split("task", "train", held_out=t), Split("task", "test", held_out=t))
        for t in tasks
        if not is_composed(t)
    ]
