"""The tables ingest produces and passes between its steps.

- the **pose table**: one row per (time, frame) in the world frame — ``t_ns, frame, x, y, z, qx, qy,
  qz, qw`` — sorted by ``frame`` then ``t_ns``;
- the **property table**: ``t_ns, object, property, value`` (the gripper's finger distance is
  object ``gripper``, property ``width``), sorted the same way;
- the **joint table**: ``t_ns, joint, position`` — the robot's joint states (radians, metres),
  from any ``JointState`` topic; empty for a log without them;
- an :class:`IngestedLog` holds them with the scene, the action labels, what was repaired and
  what was read (the container, its files, the message encodings).

Readers (:mod:`dominfer.ingest.read.mcap_reader`) fill an :class:`IngestedLog`; the predicate
series (:mod:`dominfer.ingest.atoms.series`) and the logical trajectory
(:mod:`dominfer.ingest.atoms.trajectory`) read it. Nothing here needs a simulator or a model.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Literal

import polars as pl

from dominfer.log_format import ActionLabel, SceneInfo

POSE_SCHEMA: dict[str, pl.DataType] = {
    "t_ns": pl.Int64(),
    "frame": pl.String(),
    "x": pl.Float64(),
    "y": pl.Float64(),
    "z": pl.Float64(),
    "qx": pl.Float64(),
    "qy": pl.Float64(),
    "qz": pl.Float64(),
    "qw": pl.Float64(),
}
"""Columns of the pose table: time (ns), frame (object name), position (m), quaternion (xyzw)."""

PROPERTY_SCHEMA: dict[str, pl.DataType] = {
    "t_ns": pl.Int64(),
    "object": pl.String(),
    "property": pl.String(),
    "value": pl.Float64(),
}
"""Columns of the property table."""

JOINT_SCHEMA: dict[str, pl.DataType] = {
    "t_ns": pl.Int64(),
    "joint": pl.String(),
    "position": pl.Float64(),
}
"""Columns of the joint table: time (ns), joint name, position (radians or metres)."""

ATOM_SCHEMA: dict[str, pl.DataType] = {
    "atom": pl.String(),
    "predicate": pl.String(),
    "t_start_ns": pl.Int64(),
    "t_end_ns": pl.Int64(),
}
"""Columns of the atom intervals: ``atom`` as text (``on(a,b)``), half-open ``[start, end)``."""

ATOM_STATUS_SCHEMA: dict[str, pl.DataType] = {**ATOM_SCHEMA, "status": pl.String()}
"""Columns of the atom intervals of a series with unknowns: ``status`` is ``true`` for an
interval where the atom holds, ``unknown`` for one where its truth was not observed (a frame it
depends on was lost); it is false wherever it has no interval. A series without unknowns is
written in :data:`ATOM_SCHEMA`, as before there were unknowns, so its file is the same; a reader
that knows no ``status`` column still reads the file, but takes its unknown intervals for true
ones."""
ATOM_STATUSES = ("true", "unknown")
"""The values of the ``status`` column."""


def empty_poses() -> pl.DataFrame:
    """A pose table with no rows."""
    return pl.DataFrame(schema=POSE_SCHEMA)


def empty_properties() -> pl.DataFrame:
    """A property table with no rows."""
    return pl.DataFrame(schema=PROPERTY_SCHEMA)


def empty_joints() -> pl.DataFrame:
    """A joint table with no rows."""
    return pl.DataFrame(schema=JOINT_SCHEMA)


@dataclass(frozen=True)
class IngestWarning:
    """A problem in the input that ingest repaired or worked around, with where it happened."""

    what: str  # e.g. "quaternion normalized", "duplicate timestamp dropped"
    where: str  # file, topic, frame
    count: int = 1  # how many times it happened
    t_ns: int | None = None  # the first time it happened

    def __str__(self) -> str:
        when = "" if self.t_ns is None else f" (first at t={self.t_ns} ns)"
        times = "" if self.count == 1 else f" ×{self.count}"
        return f"{self.where}: {self.what}{times}{when}"


@dataclass(frozen=True)
class IngestedLog:
    """One log, read: poses in the world frame, properties, scene, labels, and what was repaired."""

    source: Path  # the log: its file, its folder (rosbag2), or the first of its split files
    scene: SceneInfo
    poses: pl.DataFrame  # POSE_SCHEMA, world frame, sorted by frame then t_ns
    properties: pl.DataFrame  # PROPERTY_SCHEMA, sorted by object, property, t_ns
    actions: tuple[ActionLabel, ...] = ()  # empty for a log without labels
    warnings: tuple[IngestWarning, ...] = field(default=())
    # how the files were read: through their indexes, or from the start (one file at least)
    read_method: Literal["index", "linear"] = "linear"
    joints: pl.DataFrame = field(default_factory=empty_joints)  # JOINT_SCHEMA, by joint, t_ns
    # the container read (dominfer.ingest.read.containers.CONTAINERS): "mcap", "ros1-bag", …
    container: str = "mcap"
    # every file read, in reading order (several for split bags and rosbag2 folders)
    files: tuple[Path, ...] = ()
    # the message encodings of the topics read ("protobuf", "json", "cdr", "ros1"), sorted
    encodings: tuple[str, ...] = ()

    @cached_property
    def frames(self) -> tuple[str, ...]:
        """Every frame with at least one pose, sorted."""
        return tuple(sorted(self.poses.get_column("frame").unique().to_list()))

    @property
    def start_ns(self) -> int:
        """The first pose time."""
        return int(self.poses.get_column("t_ns").min())  # type: ignore[arg-type]

    @property
    def end_ns(self) -> int:
        """The last pose time."""
        return int(self.poses.get_column("t_ns").max())  # type: ignore[arg-type]

    @property
    def labelled(self) -> bool:
        """True when the log carries action labels."""
        return bool(self.actions)
