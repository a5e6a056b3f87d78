"""Small datasets generated once per session, shared by the dataset tests."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import pytest

from dominfer.datasets.build import BuildResult, GenerateConfig, generate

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
