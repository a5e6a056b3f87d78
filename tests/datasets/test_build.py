"""Generate and build: the tables, their round trip, determinism, readers, logs without a task."""

from __future__ import annotations

import json
from pathlib import Path

import duckdb
import polars as pl
import pytest

from dominfer.datasets import Dataset
from dominfer.datasets.build import BuildConfig, GenerateConfig, build, generate
from dominfer.datasets.tables import TABLES
from dominfer.errors import DatasetError
from dominfer.executor import ExecutorConfig
from dominfer.ingest import read_log
from dominfer.logic.task_problem import TaskProblem
from dominfer.logic.tasks import sample_problem, task
from dominfer.logic.vocabulary import Vocabulary
from tests.datasets.conftest import TINY
from tests.ingest.conftest import write_reference


def test_tables_hold_what_was_generated(tiny_root: Path) -> None:
    ds = Dataset.open(tiny_root, "tiny@1.0.0")
    episodes = ds.table("episodes")
    assert episodes.get_column("episode_id").to_list() == [
        "stacking-2-0", "stacking-2-1", "washing-2-0", "washing-2-1",
    ]  # fmt: skip
    assert set(episodes.get_column("label_status")) == {"labelled"}
    for name, schema in TABLES.items():
        table = ds.table(name)
        assert dict(table.schema) == schema, name
        assert table.height == ds.manifest.file(f"{name}.parquet").rows
    properties = ds.table("properties").filter(pl.col("episode_index") == 2)
    log = ds.log_path(2)  # washing: dirt and temperature change
    assert log is not None
    logged = read_log(log).properties
    assert properties.drop("episode_index").equals(logged)
    assert {"dirt", "temperature"} <= set(properties.get_column("property"))
    problems = ds.table("problems")
    row = problems.row(0, named=True)
    problem = TaskProblem.from_json(row["problem_json"])
    assert problem == sample_problem("stacking", 2, 0)  # the problem round-trips
    vocab = Vocabulary.default()
    assert row["initial_atoms"] == sorted(map(str, problem.initial_state(vocab)))
    labels = ds.table("labels")
    lab = labels.row(2, named=True)
    assert lab["task"] == "washing" and lab["tamp_checks"] > 1
    ref = task("washing").reference_domain()
    assert set(lab["predicates"]) <= ref.predicate_names
    assert {p for p, y in zip(vocab.predicate_names, lab["y_p"], strict=True) if y} == set(
        lab["predicates"]
    )
    assert lab["tried"][0].startswith("predicate:") and lab["tried"][-1].startswith("action:")
    transitions = ds.table("transitions").filter(pl.col("episode_index") == 0)
    assert transitions.get_column("action").to_list()[0] == "pick"
    assert ds.log_path(0) == ds.path / "logs" / "episode_000000.mcap"


def test_duckdb_and_polars_query_the_tables(tiny_root: Path) -> None:
    folder = tiny_root / "tiny" / "1.0.0"
    lazy = pl.scan_parquet(folder / "labels.parquet")
    by_polars = lazy.group_by("task").agg(pl.col("tamp_checks").sum()).sort("task").collect().rows()
    by_duckdb = duckdb.sql(
        f"SELECT task, sum(tamp_checks) FROM '{folder / 'labels.parquet'}' "
        "GROUP BY task ORDER BY task"
    ).fetchall()
    assert by_polars == [tuple(r) for r in by_duckdb] and len(by_polars) == 2
    steps = duckdb.sql(
        f"SELECT e.task, count(*) FROM '{folder / 'transitions.parquet'}' t "
        f"JOIN '{folder / 'episodes.parquet'}' e USING (episode_index) GROUP BY e.task"
    ).fetchall()
    assert sum(n for _, n in steps) == Dataset.open(tiny_root, "tiny").table("transitions").height


def test_generating_again_reuses_the_version(tiny_root: Path) -> None:
    again = generate(tiny_root, "tiny", TINY)
    assert again.reused and again.ref == "tiny@1.0.0"
    with pytest.raises(DatasetError, match="exists and was built from another config"):
        generate(tiny_root, "tiny", GenerateConfig(("stacking",), 1, (2,)), version="1.0.0")


@pytest.mark.slow
def test_two_workers_build_identical_tables(tiny_root: Path, tmp_path: Path) -> None:
    result = generate(tmp_path, "tiny", TINY, executor=ExecutorConfig("local", 2))
    first = Dataset.open(tiny_root, "tiny")
    assert result.manifest.fingerprint == first.manifest.fingerprint
    for name in TABLES:
        left = (first.path / f"{name}.parquet").read_bytes()
        assert (result.path / f"{name}.parquet").read_bytes() == left, name


def test_build_keeps_logs_of_unknown_problems_unlabelled(tmp_path: Path) -> None:
    (tmp_path / "logs").mkdir()
    write_reference(tmp_path / "logs" / "human.mcap", "protobuf")
    (tmp_path / "logs" / "junk.mcap").write_bytes(b"\x89MCAP0\r\n garbage")
    result = build(tmp_path / "ds", "human", [tmp_path / "logs"], BuildConfig())
    ds = Dataset.open(tmp_path / "ds", result.ref)
    episodes = ds.table("episodes")
    assert episodes.get_column("label_status").to_list() == ["unlabelled"]
    assert episodes.get_column("origin").to_list() == ["human.mcap"]
    assert [s["source"] for s in ds.manifest.skipped] == ["junk.mcap"]
    problem = ds.table("problems").row(0, named=True)
    assert problem["problem_json"] is None and problem["goal_atoms"] == []
    assert ds.table("labels").row(0, named=True)["y_p"] is None
    assert json.loads(json.dumps(ds.manifest.build))["sources"][0]["name"] == "human.mcap"


def test_bad_configs_are_refused() -> None:
    with pytest.raises(DatasetError, match="stacking takes 2 to"):
        GenerateConfig(("stacking",), 1, (1,))
    with pytest.raises(DatasetError, match="listed twice"):
        GenerateConfig(("stacking", "stacking"))
