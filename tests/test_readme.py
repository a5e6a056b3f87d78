"""The README's code blocks run, so the README never lies."""

from __future__ import annotations

import os
import re
import shlex
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
BLOCK = re.compile(r"^```(\w+)\n(.*?)^```", re.S | re.M)


def _example_folders() -> set[Path]:
    """The /tmp/dominfer-readme-… files and folders the README's examples write."""
    found = re.findall(r"/tmp/dominfer-readme[\w.-]*", README.read_text())
    return {Path(p) for p in found}


@pytest.fixture(scope="module", autouse=True)
def _fresh_examples() -> None:
    """The README's examples start from nothing, as a newcomer's do: what an earlier run (of
    another dominfer, maybe) left in their folders would change what they print or refuse."""
    for path in _example_folders():
        if path.is_dir():
            shutil.rmtree(path)
        elif path.exists():
            path.unlink()


def _blocks(language: str) -> list[str]:
    return [body for lang, body in BLOCK.findall(README.read_text()) if lang == language]


def test_readme_opens_with_the_two_commands() -> None:
    text = README.read_text()
    first = BLOCK.search(text)
    assert first is not None
    commands = [line.split("#")[0].strip() for line in first.group(2).splitlines()]
    assert commands == ["make demo", "make test"]
    assert text.index("make demo") < 400  # the first thing a newcomer reads
    for target in ("demo", "test"):
        # a dry run proves the target exists without running it (running `make test` here would
        # recurse into this very test)
        subprocess.run(["make", "-n", target], cwd=ROOT, check=True, capture_output=True)


@pytest.mark.parametrize("index", range(len(_blocks("python"))))
def test_python_blocks_run(index: int, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(ROOT)
    code = _blocks("python")[index]
    exec(compile(code, f"README.md python block {index}", "exec"), {"__name__": "__readme__"})


def _console_commands() -> list[str]:
    return [
        line[2:].strip()
        for body in _blocks("console")
        for line in body.splitlines()
        if line.startswith("$ ")
    ]


@pytest.mark.parametrize("command", _console_commands())
def test_console_commands_run(command: str) -> None:
    argv = shlex.split(command)
    assert argv[0] == "dominfer", "README console blocks run dominfer commands"
    env = dict(os.environ)
    env["PATH"] = str(Path(sys.executable).parent) + os.pathsep + env.get("PATH", "")
    proc = subprocess.run(argv, cwd=ROOT, env=env, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip(), f"{command} printed nothing"
