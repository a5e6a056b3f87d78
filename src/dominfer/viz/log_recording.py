"""An ingested log as Rerun data: the 3D world, the predicate series and the action segments.

Everything is logged on the log's own clock, the timestamp timeline ``message_log_time`` that
Rerun's MCAP importer uses too, so that this recording and ``rerun mcap convert`` of the same log
line up when merged. Poses, properties and predicate series are sent in columns
(``send_columns``), one call per entity, never message by message.

Entities:

- ``/world``: the scene, z up. ``/world/<object>`` is a box with the object's size and colour
  from the scene metadata, moved by a ``Transform3D`` at every pose sample of the log (a static
  one for a frame with a single pose, such as a ``/tf_static`` transform); ``/world/gripper``
  is the gripper's pose, drawn as a palm with two fingers (``/world/gripper/fingers``) as far
  apart as the logged gripper width (no gripper for a log that tracks none);
- ``/world/<robot>``: the robot, drawn from its URDF and moved by the log's joint states
  (:mod:`dominfer.viz.robot`); its links are not drawn as frames of ``/world`` of their own;
- ``/predicates/<predicate>/<a>,<b>``: one 0/1 series per ground atom whose value changes, with a
  point at the start of the series, at every switch (the interval bounds of ``atoms.parquet``)
  and at the last tick, NaN (a gap) where the atom is unknown; ``/predicates/hand_empty`` for an
  atom without arguments;
- ``/object_properties/<object>/<property>``: the continuous properties (gripper width too);
- ``/action_segments``: a text log entry at the start of every action with its window, how it
  was found, the atoms it added and deleted, and its pre- and post-images; one at its end;
- ``/scene`` and ``/trajectory``: text documents with the scene and the logical trajectory.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
import polars as pl
from numpy.typing import NDArray

from dominfer.ingest.atoms.series import AtomSeries
from dominfer.ingest.atoms.trajectory import LogicalTrajectory
from dominfer.ingest.pipeline import IngestResult
from dominfer.log_format import GRIPPER_FRAME, GRIPPER_WIDTH, SceneInfo
from dominfer.logic.atoms import Atom

if TYPE_CHECKING:
    from dominfer.viz.robot import RobotModel

LOG_TIMELINE = "message_log_time"
"""The timeline of the log's clock, named as Rerun's MCAP importer names it (a timestamp)."""

WORLD = "/world"
PREDICATES = "/predicates"
PROPERTIES = "/object_properties"
ACTIONS = "/action_segments"
SCENE_DOCUMENT = "/scene"
TRAJECTORY_DOCUMENT = "/trajectory"

STATIC_TIME = int(np.iinfo(np.int64).min)
"""The time a sample that holds for all time may carry (ingest's ``ALWAYS``)."""

PALM_HALF_SIZE = (0.01, 0.04, 0.01)  # m, the gripper's palm in the TCP frame
FINGER_HALF_SIZE = (0.006, 0.004, 0.022)  # m, one finger
FINGER_LENGTH = 0.044  # m from the palm to the tool centre point between the fingertips
OPEN_WIDTH = 0.08  # m, the finger distance drawn when a log has none
GRIPPER_COLOR = (90, 90, 100, 255)


@dataclass(frozen=True)
class LogSummary:
    """What was logged from one ingested log."""

    frames: int  # frames with a transform (objects and the gripper)
    pose_samples: int  # transform rows sent
    atoms: int  # changing atoms with a series
    switches: int  # value changes over all those series
    actions: int  # action segments in the text log
    robot: str | None = None  # the robot drawn (its URDF's name), None for none
    robot_joints: int = 0  # its joints moved by the log's joint states
    notes: tuple[str, ...] = ()  # what was left out, in words


def log_time(t_ns: NDArray[np.int64] | list[int]) -> Any:
    """An index column of the log's clock for integer nanoseconds."""
    import rerun as rr

    stamps = np.asarray(t_ns, dtype=np.int64).astype("datetime64[ns]")
    return rr.TimeColumn(LOG_TIMELINE, timestamp=stamps)


def object_entity(name: str, root: str = WORLD) -> str:
    """The entity of an object (or the gripper) of the world under ``root``."""
    return f"{root}/{name}"


def atom_entity(atom: Atom) -> str:
    """The entity of an atom's series: ``/predicates/on/a,b``, ``/predicates/hand_empty``."""
    base = f"{PREDICATES}/{atom.predicate}"
    return f"{base}/{','.join(atom.objects)}" if atom.objects else base


def predicate_entity(predicate: str) -> str:
    """The entity under which the series of a predicate's atoms lie."""
    return f"{PREDICATES}/{predicate}"


def rgba8(color: tuple[float, float, float, float] | None) -> tuple[int, int, int, int]:
    """An RGBA colour in [0, 1] as 8-bit channels (grey for None)."""
    if color is None:
        return (160, 160, 160, 255)
    r, g, b, a = (round(255 * c) for c in color)
    return (r, g, b, a)


# --- the world ---------------------------------------------------------------------------------


def log_scene(rec: Any, scene: SceneInfo, root: str = WORLD, *, gripper: bool = True) -> None:
    """The world's axes (z up), one static box per scene object, and (with ``gripper``) the
    gripper's shape."""
    import rerun as rr

    rec.log(root, rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
    for obj in scene.objects:
        half = tuple(s / 2 for s in obj.size)
        rec.log(
            object_entity(obj.name, root),
            rr.Boxes3D(
                half_sizes=[half],
                colors=[rgba8(obj.color)],
                labels=[obj.name],
                fill_mode="solid",
                show_labels=not obj.fixture,
            ),
            static=True,
        )
    if not gripper:
        return
    # The TCP frame's z axis points out of the palm, between the fingers.
    rec.log(
        object_entity(GRIPPER_FRAME, root),
        rr.Boxes3D(
            half_sizes=[PALM_HALF_SIZE],
            centers=[(0.0, 0.0, -FINGER_LENGTH - PALM_HALF_SIZE[2])],
            colors=[GRIPPER_COLOR],
            fill_mode="solid",
        ),
        static=True,
    )
    rec.log(
        f"{object_entity(GRIPPER_FRAME, root)}/fingers",
        rr.Boxes3D(half_sizes=[FINGER_HALF_SIZE] * 2, colors=[GRIPPER_COLOR], fill_mode="solid"),
        static=True,
    )


def finger_centers(width: NDArray[np.float64]) -> NDArray[np.float64]:
    """(2·T, 3) centres of the two fingers for T gripper widths, in the TCP frame."""
    offset = np.asarray(width, dtype=np.float64) / 2 + FINGER_HALF_SIZE[1]
    centers = np.zeros((len(offset), 2, 3))
    centers[:, 0, 1] = -offset
    centers[:, 1, 1] = offset
    centers[:, :, 2] = -FINGER_HALF_SIZE[2]
    flat: NDArray[np.float64] = centers.reshape(-1, 3)
    return flat


def log_fingers(rec: Any, t_ns: NDArray[np.int64], width: NDArray[np.float64], root: str) -> None:
    """The fingers' centres at every gripper-width sample (columns)."""
    import rerun as rr

    entity = f"{object_entity(GRIPPER_FRAME, root)}/fingers"
    columns = rr.Boxes3D.columns(centers=finger_centers(width)).partition([2] * len(t_ns))
    rec.send_columns(entity, indexes=[log_time(t_ns)], columns=columns)


def log_transforms(rec: Any, poses: pl.DataFrame, root: str = WORLD) -> tuple[int, int]:
    """One ``Transform3D`` column per frame of the pose table; (frames, rows sent).

    A frame with a single pose (``/tf_static``, a fixture posed once) gets a static transform:
    it holds at every time, before the log's first sample too.
    """
    import rerun as rr

    frames = rows = 0
    for (frame,), table in poses.partition_by("frame", as_dict=True, maintain_order=True).items():
        entity = object_entity(str(frame), root)
        t_ns = table.get_column("t_ns").to_numpy()
        xyz = table.select("x", "y", "z").to_numpy()
        quat = table.select("qx", "qy", "qz", "qw").to_numpy()
        static = (t_ns == STATIC_TIME) | (len(t_ns) == 1)
        if static.any():
            i = int(np.flatnonzero(static)[0])
            rec.log(entity, rr.Transform3D(translation=xyz[i], quaternion=quat[i]), static=True)
        moving = ~static
        if moving.any():
            rec.send_columns(
                entity,
                indexes=[log_time(t_ns[moving])],
                columns=rr.Transform3D.columns(translation=xyz[moving], quaternion=quat[moving]),
            )
        frames += 1
        rows += len(t_ns)
    return frames, rows


def log_properties(
    rec: Any, properties: pl.DataFrame, root: str = WORLD, *, gripper: bool = True
) -> None:
    """A series per (object, property), and (with ``gripper``) the gripper's fingers at its
    logged width, or open where the log has none."""
    import rerun as rr

    has_width = False
    groups = properties.partition_by(["object", "property"], as_dict=True, maintain_order=True)
    for (obj, prop), table in groups.items():
        t_ns = table.get_column("t_ns").to_numpy()
        values = table.get_column("value").to_numpy().astype(np.float64)
        moving = t_ns != STATIC_TIME
        t_ns, values = t_ns[moving], values[moving]
        if len(t_ns) == 0:
            continue
        entity = f"{PROPERTIES}/{obj}/{prop}"
        rec.log(entity, rr.SeriesLines(names=f"{obj}.{prop}"), static=True)
        rec.send_columns(
            entity, indexes=[log_time(t_ns)], columns=rr.Scalars.columns(scalars=values)
        )
        if gripper and obj == GRIPPER_FRAME and prop == GRIPPER_WIDTH:
            has_width = True
            log_fingers(rec, t_ns, values, root)
    if gripper and not has_width:
        static_centers = finger_centers(np.array([OPEN_WIDTH]))
        rec.log(
            f"{object_entity(GRIPPER_FRAME, root)}/fingers",
            rr.Boxes3D.from_fields(centers=static_centers),
            static=True,
        )


# --- predicates ----------------------------------------------------------------------------------


def series_points(series: AtomSeries, atom: Atom) -> tuple[NDArray[np.int64], NDArray[np.float64]]:
    """The times and 0/1 values logged for ``atom``: the first tick, every switch, the last tick;
    NaN where it is unknown, so its line has a gap there.

    A switch is a tick whose value (true, false or unknown) differs from the tick before; its
    time is the bound of an interval of ``series.table()`` (``atoms.parquet``).
    """
    column = series.column(atom).astype(np.float64)
    column[series.unknown_column(atom)] = np.nan
    code = np.nan_to_num(column, nan=2.0)
    switches = np.flatnonzero(code[1:] != code[:-1]) + 1
    index = np.unique(np.concatenate([[0], switches, [series.num_steps - 1]]))
    times: NDArray[np.int64] = series.ticks[index].astype(np.int64)
    values: NDArray[np.float64] = column[index]
    return times, values


def log_predicates(rec: Any, series: AtomSeries) -> tuple[int, int]:
    """A stepped 0/1 series per changing atom; (atoms, switches)."""
    import rerun as rr

    atoms = series.changed_atoms()
    switches = 0
    for atom in atoms:
        entity = atom_entity(atom)
        times, values = series_points(series, atom)
        known = values[np.isfinite(values)]  # a switch is seen: from one known value to another
        switches += int(np.count_nonzero(known[1:] != known[:-1]))
        rec.log(
            entity, rr.SeriesLines(names=str(atom), interpolation_mode="StepAfter"), static=True
        )
        rec.send_columns(
            entity, indexes=[log_time(times)], columns=rr.Scalars.columns(scalars=values)
        )
    return len(atoms), switches


# --- actions -------------------------------------------------------------------------------------


def _atoms_text(atoms: frozenset[Atom]) -> str:
    return " ".join(sorted(map(str, atoms))) or "(none)"


def log_actions(rec: Any, trajectory: LogicalTrajectory) -> int:
    """A text log entry at the start and at the end of every action segment; the segment count."""
    import rerun as rr

    times: list[int] = []
    texts: list[str] = []
    levels: list[str] = []
    for i, step in enumerate(trajectory.steps):
        how = "label" if step.source == "label" else f"segmented, confidence {step.confidence:.2f}"
        changes = [f"+{a}" for a in sorted(map(str, step.added))]
        changes += [f"-{a}" for a in sorted(map(str, step.deleted))]
        window = f"{step.start_ns / 1e9:.3f}-{step.end_ns / 1e9:.3f} s"
        times.append(step.start_ns)
        texts.append(
            f"step {i}: {step.action} [{window}, {how}]  {' '.join(changes) or '(no change)'}\n"
            f"pre:  {_atoms_text(step.pre)}\n"
            f"post: {_atoms_text(step.post)}"
        )
        levels.append("INFO")
        times.append(step.end_ns)
        texts.append(f"step {i}: {step.action} ends")
        levels.append("DEBUG")
    if not times:
        return 0
    order = np.argsort(np.asarray(times, dtype=np.int64), kind="stable")
    rec.send_columns(
        ACTIONS,
        indexes=[log_time(np.asarray(times, dtype=np.int64)[order])],
        columns=rr.TextLog.columns(
            text=[texts[i] for i in order], level=[levels[i] for i in order]
        ),
    )
    return len(trajectory.steps)


def scene_markdown(scene: SceneInfo, source: str) -> str:
    """The scene as a markdown document: task, seed, and a table of the objects."""
    lines = [
        f"# {source}",
        "",
        f"task: **{scene.task or 'unknown'}**, seed: {scene.seed}",
        "",
        "| object | type | size (m) | fixture |",
        "|---|---|---|---|",
    ]
    for obj in scene.objects:
        size = " × ".join(f"{s:.3f}" for s in obj.size)
        lines.append(f"| {obj.name} | {obj.type} | {size} | {'yes' if obj.fixture else ''} |")
    for key, value in scene.extra.items():
        lines.append(f"\n{key}: {value}")
    return "\n".join(lines) + "\n"


def log_ingested(rec: Any, result: IngestResult, robot: RobotModel | None = None) -> LogSummary:
    """Everything of an ingested log: world, transforms, properties, predicates, actions, and
    ``robot`` (see :func:`~dominfer.viz.robot.robot_model`) moved by the log's joint states."""
    import rerun as rr

    from dominfer.viz.robot import log_robot

    log = result.log
    gripper = GRIPPER_FRAME in log.frames  # a human demonstration tracks none
    log_scene(rec, log.scene, gripper=gripper)
    poses = log.poses
    notes: list[str] = []
    joints = 0
    if robot is not None:
        poses = poses.filter(~pl.col("frame").is_in(sorted(robot.links)))
        joints = log_robot(rec, robot, log)
    elif log.joints.height:
        count = log.joints.get_column("joint").n_unique()
        notes.append(
            f"the log has joint states of {count} joints but no robot description: "
            "give the robot's URDF (--urdf FILE) to draw it"
        )
    frames, rows = log_transforms(rec, poses)
    log_properties(rec, log.properties, gripper=gripper)
    atoms, switches = log_predicates(rec, result.series)
    actions = log_actions(rec, result.trajectory)
    rec.log(
        SCENE_DOCUMENT,
        rr.TextDocument(scene_markdown(log.scene, log.source.name), media_type="text/markdown"),
        static=True,
    )
    rec.log(TRAJECTORY_DOCUMENT, rr.TextDocument(result.trajectory.to_text()), static=True)
    name = None if robot is None else robot.name
    return LogSummary(frames, rows, atoms, switches, actions, name, joints, tuple(notes))
