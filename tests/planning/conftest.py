"""Fixtures of the planner tests: the blocksworld domain and a watched temporary folder."""

from __future__ import annotations

from pathlib import Path

import pytest

from dominfer.logic import Domain
from dominfer.planning import PlannerConfig
from tests.planning.blocksworld import blocksworld_domain


@pytest.fixture(scope="session")
def bw_domain() -> Domain:
    """The 4-operator blocksworld."""
    return blocksworld_domain()


@pytest.fixture
def planner_dir(tmp_path: Path) -> Path:
    """An empty folder for the planner's temporary directories, to check that nothing stays."""
    folder = tmp_path / "planner"
    folder.mkdir()
    return folder


@pytest.fixture
def watched(planner_dir: Path) -> PlannerConfig:
    """The default configuration, with its temporary directories in ``planner_dir``."""
    return PlannerConfig(temp_dir=planner_dir)
