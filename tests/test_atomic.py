"""Atomic writes: all or nothing, and files with the modes the user's umask gives."""

from __future__ import annotations

import os
import stat
from collections.abc import Iterator
from pathlib import Path

import pytest

from dominfer.atomic import atomic_folder, atomic_path, atomic_write_text


@pytest.fixture
def umask() -> Iterator[int]:
    """A umask of 0o022 for the test (the suite's own may be anything)."""
    old = os.umask(0o022)
    try:
        yield 0o022
    finally:
        os.umask(old)


def _mode(path: Path) -> int:
    return stat.S_IMODE(path.stat().st_mode)


def test_a_written_file_has_the_umask_s_mode_not_0600(tmp_path: Path, umask: int) -> None:
    target = tmp_path / "out" / "scene.yaml"
    atomic_write_text(target, "objects: []\n")
    assert _mode(target) == 0o666 & ~umask == 0o644
    plain = tmp_path / "plain.txt"
    plain.write_text("x")
    assert _mode(target) == _mode(plain)  # as open() would have made it


def test_another_umask_gives_another_mode(tmp_path: Path) -> None:
    old = os.umask(0o077)
    try:
        atomic_write_text(tmp_path / "private.txt", "x")
    finally:
        os.umask(old)
    assert _mode(tmp_path / "private.txt") == 0o600


def test_a_folder_of_files_has_the_umask_s_modes(tmp_path: Path, umask: int) -> None:
    target = tmp_path / "ingest"
    with atomic_folder(target, ["a.json", "b.json"]) as stage:
        for name in ("a.json", "b.json"):
            (stage / name).write_text("{}")
    assert _mode(target) == 0o755  # mkdtemp would have left it 0o700
    assert {_mode(p) for p in target.iterdir()} == {0o644}
    with atomic_folder(target, ["a.json", "b.json"]) as stage:  # replaced whole
        for name in ("a.json", "b.json"):
            (stage / name).write_text("[]")
    assert _mode(target) == 0o755
    assert sorted(p.name for p in tmp_path.iterdir()) == ["ingest"]  # nothing left beside it


def test_a_failed_write_leaves_the_old_file_and_no_temporary(tmp_path: Path) -> None:
    target = tmp_path / "log.mcap"
    target.write_text("old")
    with pytest.raises(RuntimeError), atomic_path(target) as tmp:
        tmp.write_text("half")
        raise RuntimeError("writer failed")
    assert target.read_text() == "old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["log.mcap"]
