"""The robot of a log in Rerun: its URDF's meshes, moved by the log's joint states.

:func:`robot_model` finds the robot's URDF — the file given (``--urdf``, for a real robot's
bag) or the one a dominfer log carries in its attachments, written into a temporary folder — and
checks it against the log's joint states (``IngestedLog.joints``): every joint they name must be
one the URDF moves, or a :class:`~dominfer.errors.VizError` names the joints of both.
:func:`log_robot` then logs it with Rerun's URDF importer (``rr.urdf.UrdfTree``):

- ``/world/<robot>/visual_geometries/<link>/…``: the links' meshes, each placed in its link's
  named frame ``dominfer/<link>`` (collision geometry is left out);
- ``/world/<robot>/urdf_joints``: the URDF's joint origins, static transforms between those
  frames (a joint the log does not move stays at its zero);
- ``/world/<robot>/base``: the root link in the world: its pose in the log's pose table (a sim
  log's ``/tf_static``), else the world's origin;
- ``/world/<robot>/joints/<joint>``: each moving joint's transform, parent link → child link,
  computed from the URDF at every joint state (forward kinematics, joint by joint), in one
  column on the log's clock ``message_log_time``; a ``mimic`` joint follows its driver.

The frames carry the prefix ``dominfer/`` so that they never meet the link frames of Rerun's
own import of the same log (``--with-import``), which come from its ``/tf``.
"""

from __future__ import annotations

import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import polars as pl
from numpy.typing import NDArray

from dominfer.errors import IngestError, VizError
from dominfer.ingest.tables import IngestedLog
from dominfer.log_format import RobotDescription
from dominfer.viz.log_recording import STATIC_TIME, WORLD, log_time

FRAME_PREFIX = "dominfer/"
"""The prefix of the robot's link frames in dominfer's recordings."""
MOVING_KINDS = frozenset({"revolute", "continuous", "prismatic"})


@dataclass(frozen=True)
class RobotModel:
    """A robot to draw: its URDF, parsed, and the joints the log's joint states move."""

    urdf: Path  # the URDF file (in a temporary folder for a log's own)
    source: str  # where it came from, in words: "the log's attachments" or the file given
    tree: Any  # rerun.urdf.UrdfTree, with FRAME_PREFIX
    joints: tuple[str, ...]  # the URDF's moving joints the joint table holds, sorted
    packages: Path | None = None  # a ROS_PACKAGE_PATH holding the log's own URDF's package

    @property
    def name(self) -> str:
        """The URDF's robot name."""
        return str(self.tree.name)

    @property
    def root(self) -> str:
        """The robot's entity: ``/world/<robot>``."""
        return f"{WORLD}/{self.name}"

    @property
    def links(self) -> frozenset[str]:
        """The URDF's link names (frames of the log that are the robot's, not objects)."""
        names = {self.tree.root_link().name}
        for joint in self.tree.joints():
            names |= {joint.parent_link, joint.child_link}
        return frozenset(names)


def attached_description(log: Path) -> RobotDescription | None:
    """The robot description among the attachments of the MCAP file ``log``, or None."""
    from mcap.exceptions import McapError
    from mcap.reader import make_reader

    try:
        with log.open("rb") as stream:
            attachments = {a.name: a.data for a in make_reader(stream).iter_attachments()}
        return RobotDescription.from_attachments(attachments, str(log))
    except (McapError, OSError, ValueError) as exc:  # ValueError: IngestError too
        if isinstance(exc, IngestError):
            raise VizError(str(exc), log) from None
        return None  # a log whose attachments cannot be listed: drawn without its robot


def write_package(description: RobotDescription, folder: Path) -> Path:
    """The description's files written under ``folder/<package>/``, the URDF with its meshes
    named relative to itself; the URDF's path. ``folder`` is then a ``ROS_PACKAGE_PATH``."""
    package = folder / description.package
    urdf = package / description.urdf_name
    for name, _, data in description.attachments():
        path = folder / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_bytes(data)
    urdf.write_text(description.relative_urdf(), encoding="utf-8")
    return urdf


@contextmanager
def robot_model(log: IngestedLog, urdf: Path | None = None) -> Iterator[RobotModel | None]:
    """The robot of ``log``: the URDF ``urdf``, else the one the log carries; None when there
    is neither. VizError for a URDF that does not load, or joint states naming joints it does
    not move. A log's own URDF lives in a temporary folder until the block ends."""
    with tempfile.TemporaryDirectory(prefix="dominfer-robot-") as tmp:
        packages = None
        if urdf is not None:
            if not Path(urdf).is_file():
                raise VizError("no such URDF file", urdf, "give the robot's .urdf with --urdf")
            path, source = Path(urdf), str(urdf)
        else:
            description = attached_description(log.source)
            if description is None:
                yield None
                return
            packages = Path(tmp)
            path, source = write_package(description, packages), "the log's attachments"
        yield _model(log, path, source, packages)


def _model(log: IngestedLog, path: Path, source: str, packages: Path | None) -> RobotModel:
    import rerun as rr

    try:
        name = rr.urdf.UrdfTree.from_file_path(path).name
        tree = rr.urdf.UrdfTree.from_file_path(
            path,
            WORLD.strip("/"),  # the entities: /world/<robot>/…
            frame_prefix=FRAME_PREFIX,
            static_transform_entity_path=f"{WORLD}/{name}/urdf_joints",
        )
    except Exception as exc:  # the Rust parser raises plain exceptions
        raise VizError(f"the URDF does not load: {exc}", path) from None
    moving = sorted(j.name for j in tree.joints() if j.joint_type in MOVING_KINDS)
    named = sorted(log.joints.get_column("joint").unique().to_list())
    if packages is None and not named:
        raise VizError(
            "the log has no joint states to move the URDF's joints",
            log.source,
            "record the robot's sensor_msgs/JointState on /joint_states",
        )
    unknown = [n for n in named if n not in moving]
    if unknown:
        raise VizError(
            f"the joint states name joint(s) the URDF ({source}) does not move: "
            f"{', '.join(unknown)}; the log's joints: {', '.join(named)}; the URDF's moving "
            f"joints: {', '.join(moving) or 'none'}",
            log.source,
            "give the URDF of the robot that recorded the log (--urdf FILE)",
        )
    model = RobotModel(path, source, tree, tuple(named), packages)
    clash = sorted({model.name} & set(log.scene.names))
    if clash:
        raise VizError(f"the robot {model.name!r} takes the name of an object of the scene", path)
    return model


def log_robot(rec: Any, model: RobotModel, log: IngestedLog) -> int:
    """The robot's meshes, its base in the world and its moving joints over time (module
    docstring); the number of joint columns sent."""
    import rerun as rr

    stream = model.tree.stream(include_joint_transforms=True)
    rec.send_chunks(stream.drop(content=f"{model.root}/collision_geometries/**"))
    _log_base(rec, model, log.poses)
    joints = {j.name: j for j in model.tree.joints()}
    values = _joint_columns(log.joints, model.joints)
    for joint in joints.values():
        mimic = joint.mimic
        if joint.name in values:
            t_ns, positions = values[joint.name]
        elif mimic is not None and mimic.joint in values and joint.joint_type in MOVING_KINDS:
            t_ns, driver = values[mimic.joint]
            positions = mimic.multiplier * driver + mimic.offset
        else:
            continue
        rec.send_columns(
            f"{model.root}/joints/{rr.escape_entity_path_part(joint.name)}",
            indexes=[log_time(t_ns)],
            columns=joint.compute_transform_columns(positions.tolist(), clamp=False),
        )
    return len(values)


def _joint_columns(
    table: pl.DataFrame, names: tuple[str, ...]
) -> dict[str, tuple[NDArray[np.int64], NDArray[np.float64]]]:
    """Each joint's (times, positions), sorted by time."""
    out = {}
    for (name,), rows in table.partition_by("joint", as_dict=True, maintain_order=True).items():
        if name in names:
            rows = rows.sort("t_ns")
            out[str(name)] = (
                rows.get_column("t_ns").to_numpy(),
                rows.get_column("position").to_numpy().astype(np.float64),
            )
    return out


def _log_base(rec: Any, model: RobotModel, poses: pl.DataFrame) -> None:
    """The root link's frame in the world: its poses in the log, else the origin."""
    import rerun as rr

    entity = f"{model.root}/base"
    frames = {
        "parent_frame": "tf#" + WORLD,
        "child_frame": FRAME_PREFIX + model.tree.root_link().name,
    }
    rows = poses.filter(pl.col("frame") == model.tree.root_link().name).sort("t_ns")
    t_ns = rows.get_column("t_ns").to_numpy()
    xyz = rows.select("x", "y", "z").to_numpy()
    quat = rows.select("qx", "qy", "qz", "qw").to_numpy()
    static = (t_ns == STATIC_TIME) | (len(t_ns) <= 1)
    if not len(t_ns) or static.all():
        pose = {"translation": xyz[0], "quaternion": quat[0]} if len(t_ns) else {}
        rec.log(entity, rr.Transform3D(**pose, **frames), static=True)
        return
    rec.send_columns(
        entity,
        indexes=[log_time(t_ns)],
        columns=rr.Transform3D.columns(
            translation=xyz,
            quaternion=quat,
            parent_frame=[frames["parent_frame"]] * len(t_ns),
            child_frame=[frames["child_frame"]] * len(t_ns),
        ),
    )
