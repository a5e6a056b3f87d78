"""A ``dataset export`` killed (SIGKILL) while it writes leaves no partial LeRobot dataset.

The export runs as a subprocess, as a user would run it. One kill lands while the export's
hidden staging folder exists (the test watches for it), others at seeded random times over the
whole run; after each, ``--out`` is either absent or the whole export, byte for byte, and a
last run writes the same bytes as an export that was never interrupted.
"""

from __future__ import annotations

import os
import random
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from dominfer.datasets.lerobot_export import LeRobotExport

pytestmark = pytest.mark.slow

RANDOM_KILLS = 4


def start(root: Path, out: Path) -> subprocess.Popen[bytes]:
    command = [sys.executable, "-m", "dominfer.cli.main", "dataset", "export", "tiny@1.0.0"]
    return subprocess.Popen(
        [*command, "--format", "lerobot", "--out", str(out), "--root", str(root)],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,
    )


def files(folder: Path) -> dict[str, bytes]:
    return {
        p.relative_to(folder).as_posix(): p.read_bytes() for p in folder.rglob("*") if p.is_file()
    }


def kill(proc: subprocess.Popen[bytes]) -> None:
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()


def check(out: Path, reference: dict[str, bytes]) -> None:
    """``out`` is absent or the whole export; nothing else but hidden stages beside it."""
    if out.exists():
        assert files(out) == reference
    assert all(p.name.startswith(".") or p == out for p in out.parent.iterdir())


def test_a_killed_export_leaves_nothing_or_the_whole_export(
    tiny_root: Path, tiny_lerobot: LeRobotExport, tmp_path: Path
) -> None:
    reference = files(tiny_lerobot.path)
    out = tmp_path / "parent" / "tiny"
    out.parent.mkdir()
    caught = 0
    for _ in range(5):  # kill while the staging folder exists
        proc = start(tiny_root, out)
        while proc.poll() is None and not any(out.parent.glob(f".{out.name}.*.tmp")):
            time.sleep(0.001)
        if proc.poll() is None:
            kill(proc)
            caught += 1
            assert not out.exists()  # killed before the rename: no export, only the stage
            assert any(out.parent.glob(f".{out.name}.{proc.pid}.tmp"))
            break
        proc.wait()
        shutil.rmtree(out)
    assert caught == 1, "the export never was caught writing"
    rng = random.Random(26)
    began = time.perf_counter()
    assert start(tiny_root, tmp_path / "timed").wait(timeout=120) == 0
    duration = time.perf_counter() - began
    for _ in range(RANDOM_KILLS):
        proc = start(tiny_root, out)
        try:
            proc.wait(timeout=rng.uniform(0.2, duration * 1.1))
        except subprocess.TimeoutExpired:
            kill(proc)
        check(out, reference)
        if out.exists():
            shutil.rmtree(out)
    assert start(tiny_root, out).wait(timeout=120) == 0
    assert files(out) == reference
    assert [p.name for p in out.parent.iterdir()] == ["tiny"]  # dead stages were removed
