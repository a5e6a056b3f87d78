"""Where the vocabulary has no word for what a demonstration shows: the steps no atom explains.

The method assumes the vocabulary holds every predicate a task needs. When it lacks one, the
logical trajectory shows it in three ways, which :func:`find_gaps` reports per step:

- ``unchanged``: the step changed no atom about any of its arguments (the food was cooked, its
  temperature rose, and nothing the vocabulary says changed);
- ``unplaced``: an object the step moved ends up resting nowhere the vocabulary can say: no
  predicate marked as saying where a thing rests (``rests_on``: ``on``, ``in_sink``…) holds of it
  after the step, and it is not held (the food was put on the stove and no ``on_stove`` says so);
- ``unnamed``: an argument of the step appears in no atom before or after it (the cube was
  placed into a region that no atom mentions): nothing learned could say what the step does to
  it.

An unlabelled demonstration is segmented by the actions' typical effects, so an action whose
effect is the missing predicate (``cook``'s ``cooked``) is no step at all; what shows it is a
property that changed outside every step about its object (``unsegmented``: the food's
temperature rose from 20 to 100 and no step explains it). Such a gap names no action, so nothing
is invented for it; it says what to add (a predicate, or the step's label).

A search that ends with no domain set solving the validation problems is the other symptom; its
facts (goals stated in predicates the vocabulary lacks, why each problem failed) are
:func:`search_gap`'s. Both go into ``report.json``; ``dominfer ingest --print`` prints the steps,
and ``dominfer viz --inference`` draws them on the timeline.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from enum import StrEnum
from typing import Any

import numpy as np

from dominfer.ingest.atoms.series import IntArray, align
from dominfer.ingest.atoms.trajectory import TrajectoryStep
from dominfer.ingest.pipeline import IngestResult
from dominfer.logic.action import State
from dominfer.logic.registry import registry
from dominfer.logic.task_problem import TaskProblem
from dominfer.logic.vocabulary import Vocabulary

MOVED_M = 0.01
"""An object whose centre moved more than this over a step (m) was moved by it."""

HOLDING = "holding"


class GapKind(StrEnum):
    """How a step shows that the vocabulary lacks a predicate (see the module docstring)."""

    UNCHANGED = "unchanged"
    UNPLACED = "unplaced"
    UNNAMED = "unnamed"
    UNSEGMENTED = "unsegmented"  # a property changed outside every step about its object


def describe_gap(step: int, action: str, detail: str, start_ns: int, end_ns: int) -> str:
    """One line of a gap: the step and its action (or, between steps, when), what is missing."""
    if step < 0:
        return f"{start_ns / 1e9:.2f}-{end_ns / 1e9:.2f} s: {detail}"
    return f"step {step} {action}: {detail}"


@dataclass(frozen=True)
class StepGap:
    """One step of one demonstration that no atom of the vocabulary explains."""

    demo: int  # index of the demonstration
    source: str  # its log
    step: int  # index of the step in its trajectory (-1: between steps, ``unsegmented``)
    action: str  # the ground action, ``put_on_stove(food0)`` ("" between steps)
    name: str  # the action's name ("" between steps)
    kind: GapKind
    objects: tuple[str, ...]  # the objects it involves: the arguments, then those it moved
    detail: str  # what is missing, in words
    start_ns: int
    end_ns: int

    def describe(self) -> str:
        """One line: the step, its action, what is missing."""
        return describe_gap(self.step, self.action, self.detail, self.start_ns, self.end_ns)

    def to_value(self) -> dict[str, Any]:
        """The gap as a JSON value (for reports)."""
        return {
            "demo": self.source,
            "step": self.step,
            "action": self.action,
            "kind": str(self.kind),
            "objects": list(self.objects),
            "detail": self.detail,
            "start_ns": self.start_ns,
            "end_ns": self.end_ns,
        }


def find_gaps(demos: Sequence[IngestResult], vocabulary: Vocabulary) -> tuple[StepGap, ...]:
    """Every step of ``demos`` that no atom of ``vocabulary`` explains, in order."""
    placing = frozenset(registry().rests_on) | {HOLDING}
    found: list[StepGap] = []
    for index, demo in enumerate(demos):
        moved = moved_objects(demo)
        for k, step in enumerate(demo.trajectory.steps):
            found.extend(_step_gaps(index, demo, k, step, moved[k], placing, vocabulary))
        found.extend(_unsegmented(index, demo))
    return tuple(found)


PROPERTY_CHANGE = 0.05
"""A property's change counts when it exceeds this share of the range of its values."""


def _unsegmented(index: int, demo: IngestResult) -> list[StepGap]:
    """The property changes of ``demo`` that happen outside every step about their object."""
    ticks, scene = align(demo.log, demo.series.config)
    steps = demo.trajectory.steps
    out = []
    for name, values in sorted(scene.properties.items()):
        seen = values[np.isfinite(values)]
        span = float(seen.max() - seen.min()) if len(seen) else 0.0
        if span <= 0.0:
            continue
        for i, obj in enumerate(scene.names):
            column = values[:, i]
            moving = np.flatnonzero(np.abs(np.diff(column)) > 0.0) + 1
            if not len(moving):
                continue
            # runs of ticks where the value changes, each one change
            runs = np.split(moving, np.flatnonzero(np.diff(moving) > 1) + 1)
            for run in runs:
                start, end = int(run[0]) - 1, int(run[-1])
                before, after = float(column[start]), float(column[end])
                if abs(after - before) <= PROPERTY_CHANGE * span:
                    continue
                t0, t1 = int(ticks[start]), int(ticks[end])
                if any(
                    obj in s.action.objects and s.start_ns <= t1 and t0 < s.end_ns for s in steps
                ):
                    continue
                out.append(
                    StepGap(
                        index,
                        demo.trajectory.source,
                        -1,
                        "",
                        "",
                        GapKind.UNSEGMENTED,
                        (obj,),
                        f"{name} of {obj} went from {before:.3g} to {after:.3g} and no "
                        "step explains it (no action's typical effect says so: a predicate "
                        "for it, or a label)",
                        t0,
                        t1,
                    )
                )
    return out


def moved_objects(demo: IngestResult) -> list[tuple[str, ...]]:
    """Per step, the movables whose centre moved more than :data:`MOVED_M` over it."""
    steps = demo.trajectory.steps
    if not steps:
        return []
    ticks, scene = align(demo.log, demo.series.config)
    movable = [i for i, o in enumerate(demo.log.scene.objects) if not o.fixture]
    out = []
    for step in steps:
        pre, post = step_ticks(ticks, step)
        shift = np.linalg.norm(scene.positions[post] - scene.positions[pre], axis=-1)
        out.append(tuple(scene.names[i] for i in movable if shift[i] > MOVED_M))
    return out


def step_ticks(ticks: IntArray, step: TrajectoryStep) -> tuple[int, int]:
    """The clock indices of a step's pre-image (the last tick before it starts) and post-image
    (the first tick at or after it ends), as the trajectory reads them."""
    pre = max(int(np.searchsorted(ticks, step.start_ns, side="left")) - 1, 0)
    post = min(int(np.searchsorted(ticks, step.end_ns, side="left")), len(ticks) - 1)
    return pre, post


def _step_gaps(
    index: int,
    demo: IngestResult,
    k: int,
    step: TrajectoryStep,
    moved: tuple[str, ...],
    placing: frozenset[str],
    vocabulary: Vocabulary,
) -> list[StepGap]:
    args = step.action.objects
    involved = (*dict.fromkeys(args), *(o for o in moved if o not in args))
    known = vocabulary.predicate_names
    pre, post = _known(step.pre, known), _known(step.post, known)
    changed = (pre ^ post) - step.pre_unknown - step.post_unknown
    out: list[StepGap] = []

    def gap(kind: GapKind, detail: str) -> None:
        out.append(
            StepGap(
                index,
                demo.trajectory.source,
                k,
                str(step.action),
                step.action.name,
                kind,
                involved,
                detail,
                step.start_ns,
                step.end_ns,
            )
        )

    hidden = step.pre_unknown | step.post_unknown  # a change there may be what nobody saw
    about = set(involved)
    if not any(set(a.objects) & about for a in changed | hidden):
        gap(
            GapKind.UNCHANGED,
            f"no atom about {', '.join(involved) or 'anything'} changed: what the step did "
            "has no predicate",
        )
    unplaced = [
        o
        for o in moved
        if not any(a.predicate in placing and a.objects[:1] == (o,) for a in post)
        and not any(o in a.objects for a in hidden)  # lost: its pose is the last one seen
    ]
    if unplaced:
        gap(
            GapKind.UNPLACED,
            f"{', '.join(unplaced)} moved and rest(s) nowhere the vocabulary can say (no "
            "predicate of where a thing rests holds, nor holding)",
        )
    mentioned = {o for a in pre | post | step.pre_unknown | step.post_unknown for o in a.objects}
    unnamed = [o for o in dict.fromkeys(args) if o not in mentioned]
    if unnamed:
        gap(
            GapKind.UNNAMED,
            f"argument(s) {', '.join(unnamed)} appear in no atom before or after the step",
        )
    return out


def _known(state: State, known: Iterable[str]) -> State:
    names = frozenset(known)
    return frozenset(a for a in state if a.predicate in names)


@dataclass(frozen=True)
class SearchGap:
    """Why the search found no domain set that solves the validation problems."""

    unstated: tuple[str, ...]  # predicates the problems' goals name and the vocabulary lacks
    reasons: tuple[str, ...]  # per validation problem, why the last domain tried failed

    def to_value(self) -> dict[str, Any]:
        """The gap as a JSON value (for reports)."""
        return {"unstated_goal_predicates": list(self.unstated), "reasons": list(self.reasons)}

    def describe(self) -> str:
        """One line."""
        text = "no domain set solved the validation problems"
        if self.unstated:
            text += (
                f"; their goals name predicates the vocabulary lacks: {', '.join(self.unstated)}"
            )
        return text


def unstated_predicates(problems: Iterable[TaskProblem], vocabulary: Vocabulary) -> tuple[str, ...]:
    """The predicates that the problems' goals name and ``vocabulary`` lacks, sorted."""
    named = {a.predicate for p in problems for a in p.goal}
    return tuple(sorted(named - set(vocabulary.predicate_names)))


def search_gap(
    problems: Sequence[TaskProblem], vocabulary: Vocabulary, reasons: Sequence[str]
) -> SearchGap:
    """The facts of a search that solved nothing: the unstated goal predicates, the reasons."""
    return SearchGap(unstated_predicates(problems, vocabulary), tuple(reasons))


__all__ = [
    "GapKind",
    "SearchGap",
    "StepGap",
    "find_gaps",
    "moved_objects",
    "search_gap",
    "step_ticks",
    "unstated_predicates",
]
