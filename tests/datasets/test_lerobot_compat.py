"""lerobot beside the CPU torch: torchvision imports, and a missing install says what to run."""

from __future__ import annotations

import importlib.util
import re
import subprocess
import sys
from pathlib import Path

import pytest

from dominfer.datasets import lerobot_compat
from dominfer.errors import MissingExtraError

ROOT = Path(__file__).resolve().parents[2]


def test_setup_installs_the_pins_the_error_names() -> None:
    setup = (ROOT / "scripts" / "setup.sh").read_text()
    assert f'LEROBOT_SPEC="{lerobot_compat.LEROBOT}"' in setup
    assert f'TORCHVISION_SPEC="{lerobot_compat.TORCHVISION}"' in setup
    assert re.search(r'install --no-deps "\$LEROBOT_SPEC" "\$TORCHVISION_SPEC"', setup)
    assert "dominfer[lerobot]" in (ROOT / "pyproject.toml").read_text()


def test_torchvision_imports_with_or_without_its_operators() -> None:
    # in a fresh interpreter: this one may have imported torchvision already
    code = (
        "from dominfer.datasets.lerobot_compat import allow_torchvision_without_ops as allow\n"
        "shimmed = allow()\n"
        "import torchvision, torchvision.extension as ext\n"
        "from torchvision import transforms\n"
        "assert shimmed != ext._has_ops(), (shimmed, ext._has_ops())\n"
        "assert allow() == shimmed\n"
        "print('ok', shimmed)\n"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert done.stdout.startswith("ok")


def test_a_missing_lerobot_names_the_commands(monkeypatch: pytest.MonkeyPatch) -> None:
    real = importlib.util.find_spec

    def without_lerobot(name: str, *args: object) -> object:
        return None if name == "lerobot" else real(name, *args)  # type: ignore[arg-type]

    monkeypatch.setattr(importlib.util, "find_spec", without_lerobot)
    with pytest.raises(MissingExtraError) as caught:
        lerobot_compat.lerobot_dataset_class()
    message = str(caught.value)
    assert "pip install 'dominfer[lerobot]'" in message
    assert "--no-deps lerobot==0.4.4 torchvision==0.28.0" in message
