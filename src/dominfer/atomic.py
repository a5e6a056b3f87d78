"""Writes that never leave a half-written file where a good one was."""

from __future__ import annotations

import os
import shutil
import tempfile
from collections.abc import Collection, Iterator
from contextlib import contextmanager
from pathlib import Path


@contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; on success it replaces ``path`` in one step.

    If the body raises, the temporary file is removed and ``path`` is left as it was.
    """
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
    os.close(fd)
    tmp_path = Path(tmp)
    try:
        yield tmp_path
        os.replace(tmp_path, target)
    finally:
        tmp_path.unlink(missing_ok=True)


def atomic_write_text(path: str | Path, text: str) -> None:
    """Write ``text`` (UTF-8) to ``path`` atomically."""
    with atomic_path(path) as tmp:
        tmp.write_text(text, encoding="utf-8")


@contextmanager
def atomic_folder(path: str | Path, names: Collection[str]) -> Iterator[Path]:
    """Yield an empty staging folder; when the body returns, the files ``names`` it wrote there
    appear in the folder ``path`` together; when it raises, none of them does and ``path`` is
    left as it was.

    When ``path`` is missing or holds nothing but ``names``, the staging folder lies beside it
    and takes its place whole: the old folder is renamed aside, the new one renamed in, the old
    one removed (should the process die between those two renames, the old set survives whole
    in a hidden folder beside ``path``, never mixed with the new one). When ``path`` also holds
    other entries (a folder shared with other files), the staging folder lies inside it and the
    files are moved in one by one once all of them are written. The body must write exactly
    ``names``, else ValueError and nothing is moved.
    """
    target = Path(path).absolute()
    wanted = frozenset(names)
    if not wanted or any(Path(n).name != n or n.startswith(".") for n in wanted):
        raise ValueError(f"names must be plain file names, got {sorted(wanted)}")
    if target.exists() and not target.is_dir():
        raise NotADirectoryError(f"{target} is not a folder")
    shared = target.is_dir() and not _holds_only(target, wanted)
    where = target if shared else target.parent
    where.mkdir(parents=True, exist_ok=True)
    stage = Path(tempfile.mkdtemp(prefix=f".{target.name}.", suffix=".tmp", dir=where))
    try:
        yield stage
        written = {p.name for p in stage.iterdir()}
        if written != wanted:
            raise ValueError(
                f"the staging folder holds {sorted(written)}, expected exactly {sorted(wanted)}"
            )
        if shared:
            for name in sorted(wanted):
                os.replace(stage / name, target / name)
        elif target.exists():
            _swap(stage, target)
        else:
            os.rename(stage, target)
    finally:
        shutil.rmtree(stage, ignore_errors=True)


def _holds_only(folder: Path, names: frozenset[str]) -> bool:
    return all(entry.name in names for entry in folder.iterdir())


def _swap(stage: Path, target: Path) -> None:
    """Put the folder ``stage`` where the folder ``target`` is, and remove the old one."""
    old = Path(tempfile.mkdtemp(prefix=f".{target.name}.", suffix=".old", dir=target.parent))
    os.rename(target, old / target.name)
    try:
        os.rename(stage, target)
    except BaseException:
        os.rename(old / target.name, target)  # if this fails too, the old set stays in ``old``
        os.rmdir(old)
        raise
    shutil.rmtree(old, ignore_errors=True)
