"""Layouts and their settings: the simulator's by default (the same problems byte for byte),
or a table and object sizes of the user's."""

from __future__ import annotations

import hashlib

import pytest

from dominfer.errors import LogicError
from dominfer.logic.layout import DEFAULT_SETTING, ProblemSetting
from dominfer.logic.object_models import (
    DEFAULT_TABLETOP,
    TABLE_CENTER,
    TABLE_SIZE,
    WORKSPACE_X,
    WORKSPACE_Y,
    Tabletop,
)
from dominfer.logic.tasks import TASKS, sample_problem

PROBLEMS_DIGEST = "92c0dc62a3d7c989152abbd2fa3cd43a6a6ff2a2b8c8281b0be4a30df1dd3de9"
"""SHA-256 of the problem files the built-in tasks sampled (2-5 objects, seeds 0 and 1000)
before layouts took a setting; a sampler that changes them changes every dataset and result."""


def test_the_default_setting_samples_the_problems_it_always_did() -> None:
    digest = hashlib.sha256()
    for name in sorted(n for n in TASKS if TASKS[n].plugin == "dominfer"):
        task = TASKS[name]
        for n in range(task.min_objects, min(task.max_objects, 5) + 1):
            for seed in (0, 1000):
                digest.update(sample_problem(name, n, seed).to_json().encode())
    assert digest.hexdigest() == PROBLEMS_DIGEST
    assert sample_problem("washing", 3, 4, DEFAULT_SETTING) == sample_problem("washing", 3, 4)


def test_the_simulator_s_table_is_all_within_reach() -> None:
    assert DEFAULT_TABLETOP == Tabletop(TABLE_SIZE, TABLE_CENTER) == Tabletop.before_arm(TABLE_SIZE)
    assert DEFAULT_TABLETOP.workspace_x == WORKSPACE_X  # exactly, so the draws are the same
    assert DEFAULT_TABLETOP.workspace_y == WORKSPACE_Y
    assert DEFAULT_SETTING.default and not ProblemSetting(sizes={"block": ((0.05,) * 3,)}).default


def test_a_smaller_table_stands_before_the_arm_and_narrows_the_workspace() -> None:
    small = Tabletop.before_arm((0.6, 0.5, 0.04))
    assert small.center == pytest.approx((0.45, 0.0, -0.02))  # near edge at x = 0.15, top at 0
    assert small.workspace_x == (WORKSPACE_X[0], WORKSPACE_X[1])  # x: 0.15 to 0.75 spans reach
    assert small.workspace_y == pytest.approx((-0.23, 0.23))  # y: the table's edges less 2 cm
    with pytest.raises(LogicError, match="leaves no room within the arm's reach"):
        Tabletop.before_arm((0.1, 0.1, 0.04))


def test_a_setting_lays_out_its_table_and_sizes() -> None:
    setting = ProblemSetting(
        Tabletop.before_arm((0.6, 0.5, 0.04)),
        {"block": ((0.05, 0.05, 0.05), (0.03, 0.03, 0.06)), "sink": ((0.2, 0.2, 0.05),)},
    )
    for seed in range(5):
        problem = sample_problem("stacking", 5, seed, setting)
        table = next(o for o in problem.objects if o.type == "table")
        assert table.size == (0.6, 0.5, 0.04) and table.position == pytest.approx((0.45, 0, -0.02))
        blocks = [o for o in problem.objects if o.type == "block"]
        # the scene's sizes in turn, each standing on the table top
        assert [o.size for o in blocks] == [(0.05, 0.05, 0.05), (0.03, 0.03, 0.06)] * 2 + [
            (0.05, 0.05, 0.05)
        ]
        for o in blocks:
            assert o.position[2] == pytest.approx(o.size[2] / 2)
            assert abs(o.position[1]) + o.size[1] / 2 <= 0.25  # on the narrower table
    washing = sample_problem("washing", 2, 0, setting)
    assert next(o for o in washing.objects if o.type == "sink").size == (0.2, 0.2, 0.05)
    with pytest.raises(LogicError, match=r"sizes of 'block' must be positive"):
        ProblemSetting(sizes={"block": ((0.0, 0.05, 0.05),)})
