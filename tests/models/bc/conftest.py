"""A small dataset generated once per session, and policies trained on it, for the BC tests."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import pytest
import torch

from dominfer.datasets.build import GenerateConfig, generate
from dominfer.models.bc import BCTrainConfig, BCTrainResult, train_bc

SMALL = GenerateConfig(tasks=("stacking", "washing"), per_task=6, objects=(2,))
"""Six two-object demonstrations each of stacking and washing (seeds 0-5)."""

FRESH_SEEDS = (1000, 1001, 1002)
"""Seeds of problems no demonstration of :data:`SMALL` saw."""


@pytest.fixture(scope="session")
def bc_root(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A root holding ``small@1.0.0`` (read-only for tests)."""
    root = tmp_path_factory.mktemp("bc-datasets")
    generate(root, "small", SMALL)
    return root


@pytest.fixture(scope="session")
def stacking_logical(bc_root: Path) -> Iterator[BCTrainResult]:
    """A BC-logical policy of stacking trained on ``small`` (on one core: the machine is
    shared, and session fixtures run outside the per-test thread limit)."""
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        yield train_bc(bc_root, "small", BCTrainConfig("stacking", "logical", epochs=150))
    finally:
        torch.set_num_threads(threads)
