"""An opened dataset version: its manifest, its tables, its logs.

``Dataset.open(root, "name@1.0.0")`` (or ``"name"`` for the latest version) finds the version,
verifies it (every file's sha256, size and row count against the manifest; DatasetError naming
the first file that differs) and gives its tables as polars frames::

    ds = Dataset.open("datasets", "basic-train")
    ds.table("labels").filter(pl.col("status") == "labelled")
    ds.scan("poses")                     # lazy, for big tables
    ds.log_path(0)                       # the MCAP log of episode 0, or None
    ds.manifest.fingerprint

The files are plain Parquet and open in any reader (duckdb: ``SELECT * FROM
'datasets/basic-train/1.0.0/labels.parquet'``).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import polars as pl

from dominfer.datasets.manifest import Manifest
from dominfer.datasets.store import VerifyReport, resolve, verify
from dominfer.datasets.tables import TABLES, table_file
from dominfer.errors import DatasetError, UnknownNameError


@dataclass(frozen=True)
class Dataset:
    """One version of a dataset, opened (see the module docstring)."""

    path: Path
    manifest: Manifest

    @classmethod
    def open(cls, root: str | Path, ref: str, *, check: bool = True) -> Dataset:
        """The version ``ref`` (``NAME`` or ``NAME@VERSION``) under ``root``; with ``check`` it
        is verified first and a changed or missing file raises DatasetError."""
        folder = resolve(root, ref)
        report = verify(folder)
        if check:
            report.raise_for_mismatches()
        return cls(folder, report.manifest)

    @property
    def name(self) -> str:
        """The dataset's name."""
        return self.manifest.name

    @property
    def version(self) -> str:
        """The version, ``MAJOR.MINOR.PATCH``."""
        return self.manifest.version

    @property
    def ref(self) -> str:
        """``name@version``."""
        return f"{self.name}@{self.version}"

    def verify(self) -> VerifyReport:
        """Recheck every file against the manifest."""
        return verify(self.path)

    def has_table(self, name: str) -> bool:
        """True when the version holds table ``name`` (versions of an older format may lack
        one added since: ``properties`` came with ``dominfer.dataset/2``)."""
        if name not in TABLES:
            raise UnknownNameError("table", name, TABLES)
        return any(f.path == table_file(name) for f in self.manifest.files)

    def _table_path(self, name: str) -> Path:
        if not self.has_table(name):
            raise DatasetError(
                f"version {self.ref} has no table {name!r}: it was written in format "
                f"{self.manifest.format}, before the table was added",
                file=self.path,
                hint="build it again with this dominfer (dominfer dataset generate or build, "
                "the same options give a new version)",
            )
        path = self.path / table_file(name)
        if not path.is_file():
            raise DatasetError("table missing", file=path)
        return path

    def table(self, name: str) -> pl.DataFrame:
        """Table ``name`` (episodes, transitions, atoms, poses, properties, problems, labels)."""
        return pl.read_parquet(self._table_path(name))

    def scan(self, name: str) -> pl.LazyFrame:
        """Table ``name``, lazily."""
        return pl.scan_parquet(self._table_path(name))

    def log_path(self, episode_index: int) -> Path | None:
        """The MCAP log of an episode, or None when it has none."""
        for source in self.manifest.sources:
            if source.episode_index == episode_index:
                return self.path / source.path
        return None
