from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import pytest

from dominfer.errors import EvalError, UnknownNameError
from dominfer.eval.experiments import EvalConfig, experiment_jobs, preset, run_eval
from dominfer.eval.figures import PAPER_LABEL, method_styles, summary_markdown, write_figures
from dominfer.eval.results import ResultRow, ResultStore
from dominfer.executor import ExecutorConfig
from dominfer.inference.report import InferenceReport


def test_the_success_jobs_cover_every_task_method_and_count(tmp_path: Path) -> None:
    config = EvalConfig(
        "success", ("stacking", "labeling"), ("ours-uniform", "bc-hybrid"), objects=(2, 3, 4),
        problems=2,
    )  # fmt: skip
    jobs = experiment_jobs(config, tmp_path)
    by = {(c.method, c.task): [] for c in jobs.cases}  # type: dict[tuple[str, str], list[int]]
    for c in jobs.cases:
        by[(c.method, c.task)].append(c.objects)
    assert by[("ours-uniform", "stacking")] == [2, 2, 3, 3, 4, 4]
    assert by[("ours-uniform", "labeling")] == [3, 3, 4, 4]  # composed tasks from 3 objects
    assert by[("bc-hybrid", "stacking")] == [2, 2, 3, 3, 4, 4]
    assert ("bc-hybrid", "labeling") not in by  # policies are trained per basic task
    assert any("bc-hybrid on labeling" in s for s in jobs.skipped)
    assert len(jobs.preparations) == 3  # one per (method, task) the cases need
    assert len({c.key for c in jobs.cases}) == len(jobs.cases)
    # fresh problems are neither the demonstration (seed 0) nor Q_v (seeds 1000…)
    assert all(c.seed >= 7000 for c in jobs.cases)
    # beyond nine objects, each task goes as far as its fixtures allow
    big = experiment_jobs(replace(config, objects=(9, 12, 15), problems=1), tmp_path)
    assert sorted(c.objects for c in big.cases if c.task == "labeling" and "ours" in c.method) == [
        9, 12, 15,
    ]  # fmt: skip
    assert sorted(c.objects for c in big.cases if c.task == "stacking" and "ours" in c.method) == [
        9, 12,
    ]  # fmt: skip
    assert any("stacking with [15] objects" in s for s in big.skipped)


def test_search_cost_runs_rib_with_several_seeds_and_sizes_share_preparations(
    tmp_path: Path,
) -> None:
    jobs = experiment_jobs(preset("quick", "search-cost"), tmp_path)
    rib = [c.seed for c in jobs.cases if c.method == "rib" and c.task == "stacking"]
    assert rib == [0, 1] and not jobs.preparations
    sizes = replace(preset("quick", "validation-size"), tasks=("stacking",), sizes=(1, 3))
    jobs = experiment_jobs(sizes, tmp_path)
    assert sorted({c.method for c in jobs.cases}) == ["ours-uniform-qv1", "ours-uniform-qv3"]
    assert sorted(p.validation for p in jobs.preparations) == [1, 3]
    # the success experiment's inference (|Q_v| = 3) is the validation-size one for k = 3
    success = experiment_jobs(replace(preset("quick", "success"), tasks=("stacking",)), tmp_path)
    assert success.preparations[0].folder in {p.folder for p in jobs.preparations}


def test_bad_configs_are_refused() -> None:
    with pytest.raises(EvalError, match="unknown experiment"):
        EvalConfig("speed", ("stacking",), ("ours-uniform",))
    with pytest.raises(EvalError, match="unknown method 'magic'"):
        EvalConfig("success", ("stacking",), ("magic",))
    with pytest.raises(EvalError, match=r"unknown method 'ours-uniform'.*known: ours, rib"):
        EvalConfig("search-cost", ("stacking",), ("ours-uniform",))
    with pytest.raises(UnknownNameError, match="unknown task 'juggling'"):
        EvalConfig("success", ("juggling",), ("ours-uniform",))
    with pytest.raises(EvalError, match=r"object counts \[16\] outside 2…15"):
        EvalConfig("success", ("stacking",), ("ours-uniform",), objects=(16,))
    with pytest.raises(EvalError, match="no preset 'huge'"):
        preset("huge", "success")


def test_a_run_resumes_without_redoing_finished_cases(tmp_path: Path) -> None:
    config = EvalConfig("success", ("stacking",), ("ours-uniform",), objects=(2, 3), problems=1,
                        executor=ExecutorConfig())  # fmt: skip
    rows: list[ResultRow] = []
    table = run_eval(config, tmp_path, on_row=rows.append)
    assert len(table) == 2 and len(rows) == 2
    assert table["success"].all(), table.select("objects", "reason", "detail")
    assert (tmp_path / "prepared" / "ours-uniform" / "stacking" / "qv3" / "domain.pddl").is_file()
    again: list[ResultRow] = []
    assert len(run_eval(config, tmp_path, on_row=again.append)) == 2
    assert again == []  # nothing left to do
    # as if the first run had been killed before this case finished (and before the table)
    (ResultStore(tmp_path).rows_dir / f"{rows[0].key}.json").unlink()
    (tmp_path / "results.parquet").unlink()
    run_eval(config, tmp_path, on_row=again.append)
    assert [r.key for r in again] == [rows[0].key]


def test_validation_size_cases_plan_with_the_domain_inferred_from_k_problems(
    tmp_path: Path,
) -> None:
    config = EvalConfig("validation-size", ("stacking",), ("ours-uniform",), objects=(3,),
                        problems=1, sizes=(1,), executor=ExecutorConfig())  # fmt: skip
    table = run_eval(config, tmp_path)
    (row,) = table.iter_rows(named=True)
    assert row["method"] == "ours-uniform-qv1" and row["validation"] == 1
    assert row["success"], row
    report = tmp_path / "prepared" / "ours-uniform" / "stacking" / "qv1" / "report.json"
    assert len(InferenceReport.read(report).validation or ()) == 1


def test_each_method_keeps_one_style_in_every_panel() -> None:
    methods = ["bc-logical", "ours-uniform", "ours-gat", "bc-hybrid", "ours-gat"]
    styles = method_styles(methods)
    assert sorted(styles) == sorted(set(methods))
    assert len({s["color"] for s in styles.values()}) == 4  # a colour each
    assert styles["ours-gat"]["marker"] == styles["ours-uniform"]["marker"] == "o"
    assert styles["bc-hybrid"]["marker"] == "s"
    # two lines of a family that lie on each other stay visible: filled and hollow
    assert styles["ours-gat"]["markerfacecolor"] != styles["ours-uniform"]["markerfacecolor"]
    assert method_styles(list(reversed(methods))) == styles  # the order given does not matter


def test_figures_and_summary_from_a_table(tmp_path: Path) -> None:
    store = ResultStore(tmp_path)
    for n in (3, 4):
        for seed, ok in ((1, True), (2, n == 3)):
            store.add(ResultRow("success", "ours-uniform", "labeling", n, seed, ok, 1, 1, 1, 1, ""))
    store.add(ResultRow("validation-size", "ours-uniform-qv1", "labeling", 3, 1, True, 1, 1, 1,
                        1, "", validation=1))  # fmt: skip
    for method, requested in (("ours", 100), ("rib", 2000)):
        store.add(ResultRow("search-cost", method, "labeling", 3, 0, True, 5, 20, requested, 0,
                            "", candidates=9, omega_size=6))  # fmt: skip
    table = store.table()
    written = write_figures(table, tmp_path / "figures")
    names = sorted(p.name for p in written)
    assert names == [
        "search_cost.png", "search_cost.svg", "success.png", "success.svg", "summary.md",
        "validation_size.png", "validation_size.svg",
    ]  # fmt: skip
    assert all(p.stat().st_size > 1000 for p in written if p.suffix in (".png", ".svg"))
    summary = summary_markdown(table)
    assert "| labeling | ours-uniform | 100 (2) | 50 (2) |" in summary
    assert f"| labeling | {PAPER_LABEL} | 100 | 100 |" in summary  # the paper's table beside
    assert "| labeling | rib | 1/1 | 9 | 2000 | 20 |" in summary
