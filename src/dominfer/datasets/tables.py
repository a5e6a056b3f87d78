"""The Parquet tables of a dataset version, their schemas, and the rows of one episode.

Every table has ``episode_index`` (0, 1, … in the version's episode order) as its first column,
as LeRobot's tables do, and is sorted by it, so a rebuild writes identical files.

- ``episodes``: one row per demonstration or problem — id, task, seed, objects, source log and
  its sha256, label status (``labelled``, ``unsolved``: no domain solves it, ``unlabelled``: no
  known task or problem, ``demo_failed``: the reference demonstration failed, kept without a
  log), where the steps came from (``labels``, ``segmented``, ``none``), counts and times.
- ``transitions``: one row per step — action, arguments, pre-image and post-image (sorted atom
  strings), ``[start_ns, end_ns)``, source and confidence.
- ``atoms``: atom intervals, ``[t_start_ns, t_end_ns)``, as ingest writes them.
- ``poses``: the pose table of every log (world frame).
- ``properties``: the property table of every log — ``t_ns, object, property, value``
  (temperature, dirt, ink, label; the gripper's width as object ``gripper``), as ingest read it —
  so that what the continuous state held at a time is read from the version, not its logs.
- ``problems``: objects, types, sizes, initial positions, yaws and properties, initial atoms,
  goal atoms, and the problem's JSON (:class:`~dominfer.logic.task_problem.TaskProblem`).
- ``labels``: per problem the 0/1 relevance ``y_p`` of every predicate and ``y_a`` of every
  action of the vocabulary (columns in ``manifest.info.label_columns``), the minimal domain set
  (``predicates``, ``actions``: skills; ``domain_actions``: the reference actions kept, variants
  included), how it was found (``method``, the elements ``tried`` in order) and its cost
  (``tamp_checks``, ``queries``, ``cached_queries``, ``task_planner_calls``).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import polars as pl

from dominfer.ingest.tables import ATOM_SCHEMA, POSE_SCHEMA, PROPERTY_SCHEMA

_EP = {"episode_index": pl.Int64()}
_STRS = pl.List(pl.String())

EPISODES_SCHEMA: dict[str, pl.DataType] = {
    **_EP,
    "episode_id": pl.String(),
    "task": pl.String(),
    "seed": pl.Int64(),
    "n_objects": pl.Int64(),
    "objects": _STRS,
    "source_log": pl.String(),
    "source_sha256": pl.String(),
    "origin": pl.String(),
    "label_status": pl.String(),
    "steps_from": pl.String(),
    "num_steps": pl.Int64(),
    "num_frames": pl.Int64(),
    "start_ns": pl.Int64(),
    "end_ns": pl.Int64(),
    "detail": pl.String(),
}

TRANSITIONS_SCHEMA: dict[str, pl.DataType] = {
    **_EP,
    "step": pl.Int64(),
    "action": pl.String(),
    "arguments": _STRS,
    "pre": _STRS,
    "post": _STRS,
    "start_ns": pl.Int64(),
    "end_ns": pl.Int64(),
    "source": pl.String(),
    "confidence": pl.Float64(),
}

ATOMS_SCHEMA: dict[str, pl.DataType] = {**_EP, **ATOM_SCHEMA}
POSES_SCHEMA: dict[str, pl.DataType] = {**_EP, **POSE_SCHEMA}
PROPERTIES_SCHEMA: dict[str, pl.DataType] = {**_EP, **PROPERTY_SCHEMA}

PROBLEMS_SCHEMA: dict[str, pl.DataType] = {
    **_EP,
    "problem_id": pl.String(),
    "task": pl.String(),
    "seed": pl.Int64(),
    "n_objects": pl.Int64(),
    "objects": _STRS,
    "types": _STRS,
    "sizes": pl.List(pl.List(pl.Float64())),
    "positions": pl.List(pl.List(pl.Float64())),
    "yaws": pl.List(pl.Float64()),
    "properties": _STRS,  # one JSON object per object
    "initial_atoms": _STRS,
    "goal_atoms": _STRS,
    "problem_json": pl.String(),  # null when the problem is not known (a human log)
}

LABELS_SCHEMA: dict[str, pl.DataType] = {
    **_EP,
    "problem_id": pl.String(),
    "task": pl.String(),
    "status": pl.String(),
    "y_p": pl.List(pl.Int8()),
    "y_a": pl.List(pl.Int8()),
    "predicates": _STRS,
    "actions": _STRS,
    "domain_actions": _STRS,
    "method": pl.String(),
    "tried": _STRS,
    "tamp_checks": pl.Int64(),
    "queries": pl.Int64(),
    "cached_queries": pl.Int64(),
    "task_planner_calls": pl.Int64(),
    "detail": pl.String(),
}

TABLES: Mapping[str, dict[str, pl.DataType]] = {
    "episodes": EPISODES_SCHEMA,
    "transitions": TRANSITIONS_SCHEMA,
    "atoms": ATOMS_SCHEMA,
    "poses": POSES_SCHEMA,
    "properties": PROPERTIES_SCHEMA,
    "problems": PROBLEMS_SCHEMA,
    "labels": LABELS_SCHEMA,
}
"""Every table of a version by name; its file is ``<name>.parquet``."""

ROW_TABLES = ("episodes", "transitions", "problems", "labels")
"""Tables whose rows an episode's record carries as JSON; ``atoms``, ``poses`` and
``properties`` are Parquet."""


def table_file(name: str) -> str:
    """The file name of table ``name``."""
    return f"{name}.parquet"


def frame(name: str, rows: Sequence[Mapping[str, Any]]) -> pl.DataFrame:
    """Table ``name`` from rows (dicts with the schema's keys), in the schema's column order."""
    schema = TABLES[name]
    return pl.DataFrame([{k: row.get(k) for k in schema} for row in rows], schema=schema)


def schema_text(name: str) -> dict[str, str]:
    """The schema of table ``name`` as column → type text, for the manifest."""
    return {column: str(dtype) for column, dtype in TABLES[name].items()}
