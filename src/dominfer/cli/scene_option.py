"""The ``--scene`` option of every command that reads logs, and what it does to the reader."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import typer

from dominfer.errors import DominferError

if TYPE_CHECKING:
    from dominfer.ingest.mcap_reader import ReaderConfig

SCENE_HELP = (
    "Scene file (YAML or JSON: each object's name, type, size or mesh, optional colour and "
    "fixture flag, and the pose of fixtures no frame tracks, such as the table) for logs "
    "without dominfer.scene metadata; it wins over the metadata."
)


def reader_with_scene(path: Path | None, base: ReaderConfig | None = None) -> ReaderConfig:
    """``base`` (default ReaderConfig) reading logs with the scene file at ``path`` (unchanged
    when None); a file that does not read is a usage error naming ``--scene``."""
    from dominfer.ingest.mcap_reader import ReaderConfig
    from dominfer.ingest.scene_file import read_scene, reader_config

    config = base or ReaderConfig()
    if path is None:
        return config
    try:
        return reader_config(read_scene(path), config)
    except DominferError as exc:
        raise typer.BadParameter(str(exc), param_hint="--scene") from None
