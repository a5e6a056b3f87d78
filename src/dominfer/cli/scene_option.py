"""The options of every command that reads logs (``--scene``, ``--pose-topic``, ``--frame-name``,
``--gripper-frame``), and what they do to the reader."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING

import typer

from dominfer.errors import DominferError

if TYPE_CHECKING:
    from dominfer.ingest.read.mcap_reader import ReaderConfig

SCENE_HELP = (
    "Scene file (YAML or JSON: each object's name, type (dominfer vocab lists them), size in "
    "metres or mesh, optional colour, fixture flag and origin (where its frame sits on its "
    "box: center, bottom, top or [x, y, z]), and the pose of fixtures no frame tracks, such "
    "as the table) for logs without dominfer.scene metadata; it wins over the metadata."
)
POSE_TOPIC_HELP = (
    "Also read TOPIC as poses, beside /tf and /tf_static (repeatable); a topic of an accepted "
    "pose message is found without it."
)
FRAME_NAME_HELP = (
    "TOPIC=NAME: the object a PoseStamped or PoseInFrame topic poses (default: the topic's last "
    "path element); TOPIC=A,B,… names a PosesInFrame topic's poses in order (repeatable)."
)
GRIPPER_FRAME_HELP = "The gripper's frame in the logs (default: gripper)."

# The option objects, shared by every command that reads logs.
SCENE = typer.Option(None, "--scene", help=SCENE_HELP)
POSE_TOPIC = typer.Option([], "--pose-topic", help=POSE_TOPIC_HELP)
FRAME_NAME = typer.Option([], "--frame-name", help=FRAME_NAME_HELP)
GRIPPER_FRAME = typer.Option(None, "--gripper-frame", help=GRIPPER_FRAME_HELP)


def reader_with_scene(path: Path | None, base: ReaderConfig | None = None) -> ReaderConfig:
    """``base`` (default ReaderConfig) reading logs with the scene file at ``path`` (unchanged
    when None); a file that does not read is a usage error naming ``--scene``."""
    from dominfer.ingest.read.mcap_reader import ReaderConfig
    from dominfer.ingest.scene.scene_file import read_scene, reader_config

    config = base or ReaderConfig()
    if path is None:
        return config
    try:
        return reader_config(read_scene(path), config)
    except DominferError as exc:
        raise typer.BadParameter(str(exc), param_hint="--scene") from None


def _frame_names(given: Sequence[str]) -> dict[str, str | tuple[str, ...]]:
    names: dict[str, str | tuple[str, ...]] = {}
    for text in given:
        topic, sep, value = text.partition("=")
        parts = tuple(p.strip() for p in value.split(","))
        if not sep or not topic.strip() or not all(parts):
            raise typer.BadParameter(
                f"{text!r} is not TOPIC=NAME or TOPIC=A,B,…", param_hint="--frame-name"
            )
        names[topic.strip()] = parts[0] if len(parts) == 1 else parts
    return names


def log_reader(
    scene: Path | None,
    pose_topics: Sequence[str] = (),
    frame_names: Sequence[str] = (),
    gripper_frame: str | None = None,
) -> ReaderConfig:
    """The ReaderConfig of the log-reading options; a value it refuses is a usage error that
    names the option."""
    from dominfer.ingest.read.mcap_reader import ReaderConfig

    base = ReaderConfig()
    changes: dict[str, object] = {}
    if pose_topics:
        extra = tuple(t for t in pose_topics if t not in base.pose_topics)
        changes["pose_topics"] = (*base.pose_topics, *extra)
    if frame_names:
        changes["frame_names"] = _frame_names(frame_names)
    if gripper_frame is not None:
        changes["gripper_frame"] = gripper_frame
    try:
        config = replace(base, **changes)  # type: ignore[arg-type]
    except DominferError as exc:
        hint = "/".join(
            option
            for option, field in (
                ("--pose-topic", "pose_topics"),
                ("--frame-name", "frame_names"),
                ("--gripper-frame", "gripper_frame"),
            )
            if field in changes
        )
        raise typer.BadParameter(str(exc), param_hint=hint) from None
    return reader_with_scene(scene, config)
