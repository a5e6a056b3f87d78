"""The Ray executor builds the same version as the local one (needs the ``ray`` extra)."""

from __future__ import annotations

from pathlib import Path

import pytest

from dominfer.datasets import Dataset
from dominfer.datasets.build import generate
from dominfer.executor import ExecutorConfig
from tests.datasets.conftest import TINY

pytestmark = pytest.mark.slow


def test_ray_with_two_workers_gives_the_local_fingerprint(tiny_root: Path, tmp_path: Path) -> None:
    pytest.importorskip("ray")
    seen: list[tuple[int, int]] = []
    executor = ExecutorConfig("ray", 2)
    result = generate(tmp_path, "tiny", TINY, executor=executor, progress=lambda *p: seen.append(p))
    assert result.manifest.fingerprint == Dataset.open(tiny_root, "tiny").manifest.fingerprint
    assert seen[-1] == (4, 4) and len(seen) == 5  # the start, then one call per episode
    import ray as ray_module

    assert not ray_module.is_initialized()  # the local instance it started is shut down
