"""Small datasets generated once per session, shared by the dataset tests."""

from __future__ import annotations

import os
from collections.abc import Iterator
from pathlib import Path
from typing import TYPE_CHECKING

import pytest

from dominfer.datasets.build import BuildResult, GenerateConfig, generate

if TYPE_CHECKING:
    from dominfer.datasets.lerobot_export import LeRobotExport

TINY = GenerateConfig(tasks=("stacking", "washing"), per_task=2, objects=(2,))
"""Four episodes of two tasks, two objects each: the smallest dataset with two label sets."""


@pytest.fixture(scope="session")
def tiny_root(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Path]:
    """A root holding ``tiny@1.0.0``, generated from :data:`TINY` (read-only for tests)."""
    root = tmp_path_factory.mktemp("datasets")
    generate(root, "tiny", TINY)
    yield root


@pytest.fixture(scope="session")
def tiny(tiny_root: Path) -> BuildResult:
    """The result of generating ``tiny`` again: reused, unchanged."""
    return generate(tiny_root, "tiny", TINY)


def as_format_1(folder: Path) -> None:
    """Turn the version in ``folder`` into one written by a dominfer of ``dominfer.dataset/1``:
    no ``properties`` table, the old format in the manifest, its fingerprint recomputed."""
    import dataclasses

    from dominfer.datasets.manifest import MANIFEST, Manifest

    manifest = Manifest.from_json((folder / MANIFEST).read_text(encoding="utf-8"))
    (folder / "properties.parquet").unlink()
    tables = {n: t for n, t in manifest.info.tables.items() if n != "properties"}
    old = dataclasses.replace(
        manifest,
        files=tuple(f for f in manifest.files if f.path != "properties.parquet"),
        info=dataclasses.replace(manifest.info, tables=tables, format_version="dominfer.dataset/1"),
        format="dominfer.dataset/1",
        fingerprint="",
    )
    (folder / MANIFEST).write_text(old.to_json(), encoding="utf-8")


@pytest.fixture(scope="session")
def tiny_lerobot(tiny_root: Path, tmp_path_factory: pytest.TempPathFactory) -> LeRobotExport:
    """``tiny@1.0.0`` exported as a LeRobot v3.0 dataset (read-only for tests)."""
    from dominfer.datasets.lerobot_export import export_lerobot

    return export_lerobot(tiny_root, "tiny@1.0.0", tmp_path_factory.mktemp("lerobot") / "tiny")


@pytest.fixture(scope="session")
def lerobot_home(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Path]:
    """Hugging Face's and lerobot's folders in a temporary directory, offline, set before
    lerobot (and the ``datasets`` library it loads with) is first imported: nothing is
    downloaded or cached in the home folder."""
    base = tmp_path_factory.mktemp("hf")
    settings = {
        "HF_HOME": str(base),
        "HF_LEROBOT_HOME": str(base / "lerobot"),
        "HF_DATASETS_CACHE": str(base / "datasets"),
        "HF_HUB_OFFLINE": "1",
        "HF_DATASETS_OFFLINE": "1",
    }
    old = {k: os.environ.get(k) for k in settings}
    os.environ.update(settings)
    yield base
    for key, value in old.items():
        if value is None:
            os.environ.pop(key, None)
        else:
            os.environ[key] = value
