"""Writes that never leave a half-written file where a good one was.

The temporary files and folders are created with the modes a plain ``open`` or ``mkdir`` would
give them (``0o666`` and ``0o777`` less the process's umask), not ``tempfile``'s private
``0o600`` and ``0o700``: what replaces the target is a file the user's other tools may read.
"""

from __future__ import annotations

import os
import secrets
import shutil
from collections.abc import Collection, Iterator
from contextlib import contextmanager
from pathlib import Path

_TRIES = 100  # random names tried before giving up (each taken one is a file of that name)


def _fresh(folder: Path, prefix: str, suffix: str, *, is_folder: bool) -> Path:
    """A new empty file or folder of a random name in ``folder``; the kernel applies the umask
    to the mode asked for."""
    for _ in range(_TRIES):
        path = folder / f"{prefix}{secrets.token_hex(6)}{suffix}"
        try:
            if is_folder:
                os.mkdir(path, 0o777)
            else:
                os.close(os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666))
        except FileExistsError:
            continue
        return path
    raise FileExistsError(f"no free temporary name in {folder} after {_TRIES} tries")


def temporary_file(folder: Path, prefix: str, suffix: str = ".tmp") -> Path:
    """A new empty file in ``folder`` named ``PREFIX<random>SUFFIX``, mode 0o666 less the umask
    (``tempfile.mkstemp`` would make it 0o600)."""
    return _fresh(folder, prefix, suffix, is_folder=False)


def temporary_folder(folder: Path, prefix: str, suffix: str = ".tmp") -> Path:
    """A new empty folder in ``folder`` named ``PREFIX<random>SUFFIX``, mode 0o777 less the umask
    (``tempfile.mkdtemp`` would make it 0o700)."""
    return _fresh(folder, prefix, suffix, is_folder=True)


@contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; on success it replaces ``path`` in one step.

    If the body raises, the temporary file is removed and ``path`` is left as it was.
    """
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    tmp_path = temporary_file(target.parent, f".{target.name}.")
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
    stage = temporary_folder(where, f".{target.name}.")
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
    old = temporary_folder(target.parent, f".{target.name}.", ".old")
    os.rename(target, old / target.name)
    try:
        os.rename(stage, target)
    except BaseException:
        os.rename(old / target.name, target)  # if this fails too, the old set stays in ``old``
        os.rmdir(old)
        raise
    shutil.rmtree(old, ignore_errors=True)
