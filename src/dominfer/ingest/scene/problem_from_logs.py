"""Validation problems from observations: the initial scene from one log, the goal from another.

The paper sets its real validation problems up from photos of an initial and a goal scene;
:func:`problem_from_logs` does the same with two recordings (a few seconds of a still scene
each, or any demonstration: its start and its end):

- **objects and initial state** from ``INIT``: every object of the scene with its type, size
  and colour (the type's model colour where the scene gives none), at the pose where it
  *first rests* in the log (denoised as segmentation denoises it: the median of its samples
  while at rest, so tracker noise does not move it), its yaw about the vertical, and its
  properties (dirt, temperature, …) at the log's start;
- **goal** from ``GOAL``: the atoms that hold where the objects *last rest*, over the goal
  predicates. Those are the ``predicates`` given or, by default, every predicate of
  :data:`GOAL_PREDICATES` (where things are, and what was done to them) of which the goal scene
  has an atom the initial scene does not have; all of that predicate's atoms in the goal
  scene are the goal (Hanoi's goal then keeps the disks' order, stacking's the whole tower).

Both logs must show the same objects. The result is a
:class:`~dominfer.logic.task_problem.TaskProblem`, written as the validation-problem JSON of
:mod:`dominfer.logic.task_problem` for ``dominfer infer --problem``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import polars as pl

from dominfer.errors import IngestError
from dominfer.ingest.pipeline import IngestConfig, IngestResult, ingest
from dominfer.ingest.segment.object_motion import track_objects
from dominfer.logic.object_models import model
from dominfer.logic.task_problem import ObjectSpec, TaskProblem
from dominfer.logic.vocabulary import Vocabulary

GOAL_PREDICATES = (
    "on",
    "on_table",
    "in_region",
    "in_sink",
    "on_stove",
    "in_bin",
    "cleaned",
    "cooked",
    "drawn",
    "labeled",
)
"""The predicates a goal may be stated in by default: where things rest, what was done to them
(not the hand, not derived facts such as ``clear`` or ``on_peg``, which every disk of a tower on
a peg has, nor incidental relations such as ``near``)."""


def problem_from_logs(
    init: str | Path,
    goal: str | Path,
    config: IngestConfig | None = None,
    *,
    task: str | None = None,
    seed: int = 0,
    predicates: Sequence[str] | None = None,
    vocabulary: Vocabulary | None = None,
) -> TaskProblem:
    """The validation problem whose initial state ``init`` shows and whose goal ``goal`` shows
    (see the module docstring). ``task`` defaults to the task the logs' scene names."""
    cfg = config or IngestConfig()
    vocab = vocabulary or Vocabulary.default()
    start = ingest(init, cfg, vocab)
    end = ingest(goal, cfg, vocab)
    names = start.log.scene.names
    if set(names) != set(end.log.scene.names):
        raise IngestError(
            "the initial and the goal scene show different objects: "
            f"{', '.join(sorted(set(names) ^ set(end.log.scene.names)))} in only one",
            file=f"{init} / {goal}",
            hint="record both scenes with the same objects (the same scene file)",
        )
    wanted = _goal_predicates(start, end, predicates, vocab)
    final = end.trajectory.final_state
    goal_atoms = frozenset(a for a in final if a.predicate in wanted)
    if not goal_atoms:
        raise IngestError(
            "the goal scene states no goal: no atom of "
            f"{', '.join(sorted(wanted)) or 'the goal predicates'} holds there",
            file=goal,
            hint="is it the goal scene? name the goal predicates (--predicate)",
        )
    name = task or start.log.scene.task or end.log.scene.task or "observed"
    objects = _objects(start, cfg)
    movables = sum(not o.fixture for o in objects)
    return TaskProblem(name, seed, movables, objects, goal_atoms)


def _goal_predicates(
    start: IngestResult,
    end: IngestResult,
    given: Sequence[str] | None,
    vocab: Vocabulary,
) -> frozenset[str]:
    if given is not None:
        for p in given:
            vocab.predicate(p)  # an unknown name lists the known ones
        return frozenset(given)
    added = end.trajectory.final_state - start.trajectory.initial_state
    return frozenset(a.predicate for a in added if a.predicate in GOAL_PREDICATES)


def _objects(result: IngestResult, cfg: IngestConfig) -> tuple[ObjectSpec, ...]:
    """The objects of ``result``'s log where they first rest, with their first properties."""
    log = result.log
    series = result.series
    movables = tuple(o.name for o in log.scene.objects if not o.fixture)
    tracks = track_objects(log, series.ticks, movables, cfg.segmentation.motion)
    first: dict[str, int] = {}
    for k, rests in enumerate(tracks.rests):
        if rests:
            first[movables[k]] = (rests[0][0] + rests[0][1]) // 2
    objects = []
    for obj in log.scene.objects:
        if obj.name in movables:
            k = movables.index(obj.name)
            tick = first.get(obj.name, 0)
            p, q = tracks.positions[tick, k], tracks.quaternions[tick, k]
        else:
            rows = log.poses.filter(pl.col("frame") == obj.name)
            if rows.height == 0:
                raise IngestError(
                    f"fixture {obj.name!r} has no pose",
                    file=log.source,
                    hint="give its pose in the scene file (--scene)",
                )
            row = rows.row(0, named=True)
            p = (row["x"], row["y"], row["z"])
            q = (row["qx"], row["qy"], row["qz"], row["qw"])
        x, y, z, w = (float(v) for v in q)
        yaw = math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
        properties = _first_properties(log.properties, obj.name)
        color = obj.color or model(obj.type).color
        position = (float(p[0]), float(p[1]), float(p[2]))
        objects.append(ObjectSpec(obj.name, obj.type, obj.size, color, position, yaw, properties))
    return tuple(objects)


def _first_properties(table: pl.DataFrame, name: str) -> dict[str, float]:
    rows = table.filter(pl.col("object") == name).sort("t_ns")
    out: dict[str, float] = {}
    for row in rows.iter_rows(named=True):
        out.setdefault(str(row["property"]), float(row["value"]))
    return out
