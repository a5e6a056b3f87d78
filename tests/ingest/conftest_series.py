"""Factories for the series, trajectory and segmentation tests: hand-made logs and sim demos.

``make_log`` builds an :class:`IngestedLog` from per-frame pose samples; ``two_cubes_log`` is the
small scene most tests use. ``ingest_file`` reads a recorded sim demo into an ``IngestedLog`` with
the real MCAP reader, :func:`dominfer.ingest.read.mcap_reader.read_log`.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from pathlib import Path

import polars as pl

from dominfer.ingest.read.mcap_reader import read_log as read_mcap
from dominfer.ingest.tables import POSE_SCHEMA, PROPERTY_SCHEMA, IngestedLog
from dominfer.log_format import GRIPPER_FRAME, ActionLabel, SceneInfo, SceneObject

SECOND = 1_000_000_000
CUBE = (0.04, 0.04, 0.04)
TABLE = SceneObject("table", "table", (1.2, 1.6, 0.1), fixture=True)
TABLE_POSE = ((0.5, 0.0, -0.05), (0.0, 0.0, 0.0, 1.0))
IDENTITY = (0.0, 0.0, 0.0, 1.0)

Sample = tuple[int, Sequence[float], Sequence[float]]  # t_ns, position, quaternion


def pose_table(poses: Mapping[str, Sequence[Sample]]) -> pl.DataFrame:
    """The pose table (``POSE_SCHEMA``, sorted by frame then time) of per-frame samples."""
    rows = [
        (t, frame, *map(float, pos), *map(float, quat))
        for frame, samples in poses.items()
        for t, pos, quat in samples
    ]
    table = pl.DataFrame(rows, schema=POSE_SCHEMA, orient="row")
    return table.sort(["frame", "t_ns"])


def property_table(rows: Sequence[tuple[int, str, str, float]]) -> pl.DataFrame:
    """The property table (``PROPERTY_SCHEMA``, sorted) of ``(t_ns, object, property, value)``."""
    table = pl.DataFrame(list(rows), schema=PROPERTY_SCHEMA, orient="row")
    return table.sort(["object", "property", "t_ns"])


def make_log(
    objects: Sequence[SceneObject],
    poses: Mapping[str, Sequence[Sample]],
    properties: Sequence[tuple[int, str, str, float]] = (),
    actions: Sequence[ActionLabel] = (),
    source: str = "handmade.mcap",
) -> IngestedLog:
    """An ingested log of the given scene objects, pose samples, properties and labels."""
    return IngestedLog(
        Path(source),
        SceneInfo(tuple(objects), task="handmade", seed=0),
        pose_table(poses),
        property_table(properties),
        tuple(actions),
    )


def cube_track(
    rate_hz: float,
    duration_s: float,
    position_at: Callable[[float], Sequence[float]],
    start_ns: int = 0,
) -> list[Sample]:
    """Samples of one frame at ``rate_hz`` for ``duration_s``; ``position_at(t_s)`` gives xyz."""
    period = round(SECOND / rate_hz)
    count = round(duration_s * rate_hz) + 1
    return [
        (start_ns + k * period, position_at((k * period) / SECOND), IDENTITY) for k in range(count)
    ]


def two_cubes_log(
    *, stack_at_s: float = 1.0, duration_s: float = 2.0, rate_hz: float = 30.0
) -> IngestedLog:
    """Cubes ``a`` and ``b`` on a table; at ``stack_at_s`` cube ``a`` jumps onto ``b``.

    ``b`` stands at (0.5, 0, 0.02); ``a`` starts on the table at (0.5, 0.2, 0.02) and from
    ``stack_at_s`` on rests on ``b`` at (0.5, 0, 0.06). No gripper is tracked.
    """

    def a_at(t: float) -> tuple[float, float, float]:
        return (0.5, 0.0, 0.06) if t >= stack_at_s - 1e-12 else (0.5, 0.2, 0.02)

    objects = [
        TABLE,
        SceneObject("a", "block", CUBE),
        SceneObject("b", "block", CUBE),
    ]
    poses = {
        "table": [(0, *TABLE_POSE)],
        "a": cube_track(rate_hz, duration_s, a_at),
        "b": cube_track(rate_hz, duration_s, lambda t: (0.5, 0.0, 0.02)),
    }
    return make_log(objects, poses)


def ingest_file(path: Path) -> IngestedLog:
    """A recorded log read with dominfer's MCAP reader, as the rest of ingest sees it."""
    return read_mcap(path)


__all__ = [
    "CUBE",
    "GRIPPER_FRAME",
    "IDENTITY",
    "SECOND",
    "TABLE",
    "TABLE_POSE",
    "cube_track",
    "ingest_file",
    "make_log",
    "pose_table",
    "property_table",
    "two_cubes_log",
]
