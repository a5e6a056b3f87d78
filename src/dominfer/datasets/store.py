"""Where versions live, how they are named, written in one step, listed and verified.

Layout: ``<root>/<name>/<MAJOR.MINOR.PATCH>/`` holding ``manifest.json``, the tables and
``logs/``. A version is assembled in a hidden folder beside it (``.<version>.<pid>.tmp``) and
renamed into place in one step, so a listed version is always whole; an existing version is
never overwritten. Hidden folders (staging, the ``.work`` folder of a resumable generate) are
never listed or loaded; a staging folder whose process is gone is removed by the next write.

A version is named ``NAME`` (its latest version) or ``NAME@VERSION``.
"""

from __future__ import annotations

import contextlib
import os
import re
import shutil
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path

import polars as pl

from dominfer.atomic import atomic_write_text
from dominfer.datasets.manifest import MANIFEST, Manifest, safe_relative, sha256_file
from dominfer.errors import DatasetError

DEFAULT_ROOT = Path("datasets")
_VERSION = re.compile(r"^(0|[1-9]\d*)\.(0|[1-9]\d*)\.(0|[1-9]\d*)$")
_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.-]*$")
_STAGE = re.compile(r"^\.(?P<version>[^/]+)\.(?P<pid>\d+)\.tmp$")


def check_name(name: str) -> str:
    """``name`` if it can name a dataset (letters, digits, ``_.-``), else DatasetError."""
    if not _NAME.match(name) or name.startswith("."):
        raise DatasetError(
            f"{name!r} cannot name a dataset",
            hint="use letters, digits, '_', '.' and '-', starting with a letter or digit",
        )
    return name


def parse_version(text: str) -> tuple[int, int, int]:
    """``1.2.3`` → (1, 2, 3); DatasetError for anything else."""
    match = _VERSION.match(text)
    if not match:
        raise DatasetError(f"{text!r} is not a version", hint="versions read MAJOR.MINOR.PATCH")
    return int(match[1]), int(match[2]), int(match[3])


def split_ref(ref: str) -> tuple[str, str | None]:
    """``name@1.0.0`` → (name, "1.0.0"); ``name`` → (name, None)."""
    name, _, version = ref.partition("@")
    check_name(name)
    if version:
        parse_version(version)
    return name, version or None


def versions(root: str | Path, name: str) -> list[str]:
    """The complete versions of dataset ``name`` under ``root``, oldest first."""
    folder = Path(root) / check_name(name)
    if not folder.is_dir():
        return []
    found = [
        p.name
        for p in folder.iterdir()
        if p.is_dir() and _VERSION.match(p.name) and (p / MANIFEST).is_file()
    ]
    return sorted(found, key=parse_version)


def names(root: str | Path) -> list[str]:
    """The datasets under ``root`` with at least one complete version, sorted."""
    base = Path(root)
    if not base.is_dir():
        return []
    return sorted(
        p.name
        for p in base.iterdir()
        if p.is_dir() and _NAME.match(p.name) and versions(base, p.name)
    )


def resolve(root: str | Path, ref: str) -> Path:
    """The folder of version ``ref`` (``NAME`` is the latest), which must exist."""
    name, version = split_ref(ref)
    have = versions(root, name)
    if not have:
        raise DatasetError(
            f"no dataset {name!r} under {root}",
            hint="list them with `dominfer dataset list`",
        )
    if version is None:
        version = have[-1]
    elif version not in have:
        raise DatasetError(
            f"dataset {name!r} has no version {version}", hint=f"versions: {', '.join(have)}"
        )
    return Path(root) / name / version


def next_version(root: str | Path, name: str) -> str:
    """1.0.0 for a new dataset, else the latest version with its minor number raised."""
    have = versions(root, name)
    if not have:
        return "1.0.0"
    major, minor, _ = parse_version(have[-1])
    return f"{major}.{minor + 1}.0"


def read_manifest(folder: str | Path) -> Manifest:
    """The manifest of the version in ``folder``."""
    path = Path(folder) / MANIFEST
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise DatasetError(f"cannot read the manifest: {exc.strerror}", file=path) from None
    return Manifest.from_json(text, path)


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def remove_stale_stages(folder: Path, name: str | None = None) -> None:
    """Remove staging folders in ``folder`` whose writing process is gone (only those of the
    folder ``name`` when given: a folder that is not a dataset's may hold others' files)."""
    if not folder.is_dir():
        return
    for entry in folder.iterdir():
        match = _STAGE.match(entry.name)
        if (
            match
            and (name is None or match["version"] == name)
            and int(match["pid"]) != os.getpid()
            and not _alive(int(match["pid"]))
        ):
            shutil.rmtree(entry, ignore_errors=True)


def publish_folder(
    target: Path,
    fill: Callable[[Path], None],
    *,
    exists: DatasetError,
    appeared: DatasetError | None = None,
) -> None:
    """Write the folder ``target`` in one step: ``fill`` writes its files into a staging folder
    beside it (``.<name>.<pid>.tmp``), which is flushed to disk and renamed to ``target``.

    ``exists`` is raised when ``target`` is there before, ``appeared`` (default ``exists``) when
    it appeared while the stage was written: it is never overwritten. Nothing is left behind
    when ``fill`` raises, and a killed process's staging folder is hidden and removed by the
    next write of the same name.
    """
    if target.exists():
        raise exists
    target.parent.mkdir(parents=True, exist_ok=True)
    remove_stale_stages(target.parent, target.name)
    stage = target.parent / f".{target.name}.{os.getpid()}.tmp"
    shutil.rmtree(stage, ignore_errors=True)
    stage.mkdir()
    try:
        fill(stage)
        _fsync_tree(stage)
        try:
            os.rename(stage, target)  # a non-empty target makes this fail: never overwritten
        except OSError:
            raise (appeared or exists) from None
        with contextlib.suppress(OSError):
            fd = os.open(target.parent, os.O_RDONLY)
            os.fsync(fd)
            os.close(fd)
    finally:
        shutil.rmtree(stage, ignore_errors=True)


def write_version(
    root: str | Path, name: str, version: str, fill: Callable[[Path], Manifest]
) -> Path:
    """Write version ``name@version``: ``fill`` writes the files into a staging folder and
    returns the manifest, which is written last; the folder is then renamed into place.

    DatasetError when the version exists; nothing is left behind when ``fill`` raises.
    """
    parse_version(version)
    folder = Path(root) / check_name(name)
    target = folder / version
    folder.mkdir(parents=True, exist_ok=True)
    remove_stale_stages(folder)

    def write(stage: Path) -> None:
        manifest = fill(stage)
        atomic_write_text(stage / MANIFEST, manifest.to_json() + "\n")
        os.chmod(stage / MANIFEST, 0o644)  # readable by all, as the tables are

    exists = DatasetError(
        f"dataset {name}@{version} exists and versions are immutable",
        file=target,
        hint="choose another --version",
    )
    appeared = DatasetError(
        f"dataset {name}@{version} appeared while this one was written",
        file=target,
        hint="versions are immutable; choose another --version",
    )
    publish_folder(target, write, exists=exists, appeared=appeared)
    return target


def _fsync_tree(folder: Path) -> None:
    """Flush every file of ``folder`` to disk, so the rename publishes written bytes."""
    for path in _files(folder):
        with open(path, "rb") as f:
            os.fsync(f.fileno())


def _files(folder: Path) -> Iterator[Path]:
    for path in sorted(folder.rglob("*")):
        if path.is_file():
            yield path


@dataclass(frozen=True)
class FileMismatch:
    """One file of a version that does not match its manifest (missing, changed, unlisted),
    and how."""

    path: str
    what: str

    def __str__(self) -> str:
        return f"{self.path}: {self.what}"


@dataclass(frozen=True)
class VerifyReport:
    """What ``verify`` found: the version, its manifest and every file that does not match."""

    folder: Path
    manifest: Manifest
    mismatches: tuple[FileMismatch, ...]

    @property
    def ok(self) -> bool:
        """True when every file matches the manifest."""
        return not self.mismatches

    def raise_for_mismatches(self) -> None:
        """DatasetError naming every file that differs, if any does."""
        if self.mismatches:
            first = self.mismatches[0]
            more = f" (and {len(self.mismatches) - 1} more)" if len(self.mismatches) > 1 else ""
            raise DatasetError(
                f"{first.what}{more}",
                file=self.folder / first.path,
                hint="the version was changed after it was written; rebuild it",
            )


def parquet_rows(path: Path) -> int:
    """The row count of a Parquet file, from its metadata."""
    return int(pl.scan_parquet(path).select(pl.len()).collect().item())


def verify(folder: str | Path) -> VerifyReport:
    """Recheck every file of the version in ``folder`` against its manifest: present, same size,
    same sha256, same row count; no file the manifest does not list; fingerprint consistent."""
    base = Path(folder)
    manifest = read_manifest(base)
    found: list[FileMismatch] = []
    listed = {MANIFEST}
    for entry in manifest.files:
        path = base / safe_relative(entry.path)
        listed.add(entry.path)
        if not path.is_file():
            found.append(FileMismatch(entry.path, "missing"))
            continue
        size = path.stat().st_size
        if size != entry.size:
            found.append(
                FileMismatch(entry.path, f"size {size} bytes, the manifest says {entry.size}")
            )
            continue
        if sha256_file(path) != entry.sha256:
            found.append(FileMismatch(entry.path, "sha256 differs from the manifest's"))
            continue
        if entry.rows is not None:
            try:
                rows = parquet_rows(path)
            except Exception as exc:
                found.append(FileMismatch(entry.path, f"not a readable Parquet file: {exc}"))
                continue
            if rows != entry.rows:
                found.append(
                    FileMismatch(entry.path, f"{rows} rows, the manifest says {entry.rows}")
                )
    for path in _files(base):
        rel = path.relative_to(base).as_posix()
        if rel not in listed:
            found.append(FileMismatch(rel, "not listed in the manifest"))
    if manifest.content_fingerprint() != manifest.fingerprint:
        found.append(FileMismatch(MANIFEST, "the fingerprint does not match the files it lists"))
    return VerifyReport(base, manifest, tuple(found))
