from __future__ import annotations

import json
from pathlib import Path

import duckdb
import polars as pl
import pytest

from dominfer.errors import EvalError
from dominfer.eval.results import RESULTS_FILE, ResultRow, ResultStore, read_results


def row(method: str = "ours-uniform", seed: int = 1, success: bool = True) -> ResultRow:
    return ResultRow("success", method, "stacking", 3, seed, success, 1.5, 4, 9, 4, "solved")


def test_rows_are_kept_one_file_each_and_gathered_into_parquet(tmp_path: Path) -> None:
    store = ResultStore(tmp_path)
    assert store.done() == set()
    store.add(row(seed=1))
    store.add(row(seed=2, success=False))
    store.add(row(seed=2, success=False))  # the same case again: one row
    assert store.done() == {row(seed=1).key, row(seed=2).key}
    table = store.table()
    assert len(table) == 2 and table["success"].to_list() == [True, False]
    back = read_results(tmp_path)
    assert back.equals(table)
    assert [ResultRow(**r) for r in back.iter_rows(named=True)] == store.rows()
    # the table opens in polars and duckdb as it is
    assert pl.read_parquet(tmp_path / RESULTS_FILE)["requested"].sum() == 18
    path = str(tmp_path / RESULTS_FILE)
    solved = duckdb.sql(f"SELECT count(*) FROM '{path}' WHERE success").fetchall()
    assert solved == [(1,)]


def test_a_folder_kept_without_its_row_files_still_resumes(tmp_path: Path) -> None:
    store = ResultStore(tmp_path)
    store.add(row(seed=1))
    store.add(row(seed=2))
    store.table()
    for path in store.rows_dir.glob("*.json"):
        path.unlink()
    assert store.done() == {row(seed=1).key, row(seed=2).key}
    store.add(row(seed=2, success=False))  # a row file replaces the table's row of its case
    assert [r.success for r in store.rows()] == [True, False]
    assert len(store.table()) == 2


def test_forgotten_cases_leave_the_table_and_the_row_files(tmp_path: Path) -> None:
    store = ResultStore(tmp_path)
    for seed in (1, 2):
        store.add(row(seed=seed))
        store.add(row("ours-gat", seed=seed))
    store.table()
    store.add(row(seed=3))  # a row file not yet gathered
    dropped = store.forget(methods=["ours-uniform"])
    assert sorted(r.seed for r in dropped) == [1, 2, 3]
    assert {r.method for r in store.rows()} == {"ours-gat"}
    assert set(read_results(tmp_path)["method"]) == {"ours-gat"}
    assert not [p for p in store.rows_dir.glob("*.json") if "ours-uniform" in p.name]
    assert store.forget(tasks=["washing"]) == []  # nothing matches: nothing changes
    assert len(store.rows()) == 2
    with pytest.raises(EvalError, match="at least one filter"):
        store.forget()


def test_eval_forget_from_the_command_line(tmp_path: Path) -> None:
    from typer.testing import CliRunner

    from dominfer.cli.main import app

    store = ResultStore(tmp_path)
    store.add(row(seed=1))
    store.add(row("ours-gat", seed=1))
    args = ["eval", "forget", str(tmp_path), "-m", "ours-gat", "-n", "3", "-e", "success"]
    result = CliRunner().invoke(app, args)
    assert result.exit_code == 0, result.output
    assert "forgot 1 case(s)" in result.output
    assert [r.method for r in store.rows()] == ["ours-uniform"]


def test_keys_name_the_case_and_stay_file_names() -> None:
    key = ResultRow("search-cost", "hill-climbing", "a/b c", 3, 0, True, 0, 0, 0, 0, "").key
    assert key == "search-cost.hill-climbing.a_b_c.3.0"
    assert "/" not in key


def test_bad_rows_and_tables_are_named(tmp_path: Path) -> None:
    store = ResultStore(tmp_path)
    store.add(row())
    bad = tmp_path / "rows" / "broken.json"
    bad.write_text("{")
    with pytest.raises(EvalError, match=r"broken\.json: not a result row"):
        store.rows()
    bad.write_text(json.dumps({**row().__dict__, "format": "dominfer.eval-results/9"}))
    with pytest.raises(EvalError, match="row format"):
        store.rows()
    (tmp_path / "x.parquet").write_bytes(b"not parquet")
    with pytest.raises(EvalError, match="cannot read the results table"):
        read_results(tmp_path / "x.parquet")
    pl.DataFrame({"method": ["a"]}).write_parquet(tmp_path / "y.parquet")
    with pytest.raises(EvalError, match="missing experiment"):
        read_results(tmp_path / "y.parquet")
