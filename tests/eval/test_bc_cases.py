"""The behaviour-cloning baselines as evaluation methods: trained on a dataset, run closed-loop."""

from __future__ import annotations

from pathlib import Path

import pytest

from dominfer.datasets.build import GenerateConfig, generate
from dominfer.eval.experiments import EvalConfig, run_eval
from dominfer.eval.prepared import PreparationRecord
from dominfer.executor import ExecutorConfig


@pytest.mark.slow
def test_a_bc_policy_is_trained_once_and_solves_fresh_two_cube_stacking(tmp_path: Path) -> None:
    root = tmp_path / "datasets"
    generate(root, "tiny", GenerateConfig(tasks=("stacking",), per_task=4, objects=(2,)))
    config = EvalConfig("success", ("stacking",), ("bc-logical",), objects=(2,), problems=2,
                        dataset=f"{root}:tiny", executor=ExecutorConfig())  # fmt: skip
    table = run_eval(config, tmp_path / "eval")
    assert len(table) == 2
    assert table["success"].all(), table.select("reason", "detail")
    prepared = tmp_path / "eval" / "prepared" / "bc-logical" / "stacking" / "qv3"
    record = PreparationRecord.read(prepared)
    assert record.error == "" and record.training is not None
    assert record.training.train_accuracy >= 0.95
    assert (prepared / "policy" / "config.json").is_file()
    # without a dataset the method fails its cases with the reason, rather than crashing
    bare = EvalConfig("success", ("stacking",), ("bc-hybrid",), objects=(2,), problems=1,
                      executor=ExecutorConfig())  # fmt: skip
    (row,) = run_eval(bare, tmp_path / "bare").iter_rows(named=True)
    assert not row["success"] and row["reason"] == "preparation failed"
    assert "--dataset" in row["detail"]
