"""The tasks: dominfer's twelve and the plugins', their problems and their reference domains.

``sample_problem(task, n_objects, seed)`` lays out a task's problem on a :class:`Layout` with the
table on it: the task's sampler places its fixtures and draws its movable objects (no two
footprints overlap, all within the arm's reach), and states the goal as atoms of the vocabulary.
The same seed gives the same problem. ``n_objects`` counts the movable objects (disks, cubes,
food, pen and paper, plates); fixtures come on top. Tasks are registered through plugins
(:meth:`dominfer.logic.registry.Plugin.task`); dominfer's own are in
:mod:`dominfer.logic.builtin_tasks`. Nothing here loads the simulator.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping

import numpy as np

from dominfer.errors import LogicError, PluginError
from dominfer.logic.atoms import Atom
from dominfer.logic.layout import DEFAULT_SETTING, Layout, LayoutError, ProblemSetting
from dominfer.logic.registry import TaskEntry, registry
from dominfer.logic.task_catalogue import MAX_OBJECTS, PAPER_MAX_OBJECTS, TaskInfo
from dominfer.logic.task_problem import TaskProblem

LAYOUT_ATTEMPTS = 20  # draws of a layout before a sampler gives up on a seed


class _Tasks(Mapping[str, TaskEntry]):
    """The registry's tasks, read when asked (so that plugins loaded later are in it)."""

    def __getitem__(self, name: str) -> TaskEntry:
        return registry().tasks[name]

    def __iter__(self) -> Iterator[str]:
        return iter(tuple(registry().tasks))

    def __len__(self) -> int:
        return len(registry().tasks)


TASKS: Mapping[str, TaskEntry] = _Tasks()
"""Every registered task by name, dominfer's twelve first, then the plugins' in load order."""


def task(name: str) -> TaskEntry:
    """The task called ``name``; an unknown name lists the known ones."""
    return registry().task(name)


def task_info(name: str) -> TaskInfo:
    """What task ``name`` is (its catalogue entry); an unknown name lists the known ones."""
    return task(name).info


def is_composed(name: str | None) -> bool:
    """True for a composed task (never in training); unknown tasks count as basic."""
    entry = None if name is None else registry().tasks.get(name)
    return entry is not None and entry.info.composed


def sample_problem(
    task_name: str, n_objects: int, seed: int, setting: ProblemSetting = DEFAULT_SETTING
) -> TaskProblem:
    """A problem of ``task_name`` with ``n_objects`` movable objects laid out in ``setting``
    (the simulator's table and model sizes by default); same seed, same problem."""
    t = task(task_name)
    if not t.min_objects <= n_objects <= t.max_objects:
        raise LogicError(
            f"task {task_name} takes {t.min_objects} to {t.max_objects} objects, got {n_objects}"
        )
    key = [seed, n_objects, _stable_hash(task_name)]
    for attempt in range(LAYOUT_ATTEMPTS):
        # a crowded draw that leaves no room for the last objects is drawn again, from a key
        # that still depends only on the seed; the first attempt keeps the original key
        rng = np.random.default_rng(key if attempt == 0 else [*key, attempt])
        layout = Layout(rng, setting)
        layout.add_table()
        try:
            goal = frozenset(t.sampler(layout, n_objects))
        except LayoutError:
            continue
        _check_goal(t, goal)
        return TaskProblem(task_name, seed, n_objects, tuple(layout.objects), goal)
    raise LogicError(
        f"task {task_name}: no layout of {n_objects} objects fits "
        f"{setting.tabletop.describe()} in {LAYOUT_ATTEMPTS} draws from seed {seed}"
    )


def _check_goal(t: TaskEntry, goal: frozenset[Atom]) -> None:
    if not all(isinstance(a, Atom) for a in goal):
        raise PluginError(
            f"the sampler of task {t.name!r} returned {sorted(map(repr, goal))[:3]}…, "
            "not atoms of the vocabulary",
            plugin=t.plugin,
            hint="return Atom(predicate, (object, …)) values",
        )


def _stable_hash(text: str) -> int:
    return sum((i + 1) * ord(c) for i, c in enumerate(text))


__all__ = [
    "LAYOUT_ATTEMPTS",
    "MAX_OBJECTS",
    "PAPER_MAX_OBJECTS",
    "TASKS",
    "TaskEntry",
    "is_composed",
    "sample_problem",
    "task",
    "task_info",
]
