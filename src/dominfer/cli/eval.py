"""``dominfer eval``: the paper's experiments as commands, with a results table and figures."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from typing import Any

import typer
from rich.console import Console
from rich.progress import (
    BarColumn,
    MofNCompleteColumn,
    Progress,
    TextColumn,
    TimeElapsedColumn,
    TimeRemainingColumn,
)

from dominfer.cli.options import EXECUTOR, RAY_ADDRESS, executor_config
from dominfer.cli.output import reports_errors

app = typer.Typer(
    help="The paper's experiments: planning success, search cost, the size of Q_v.",
    no_args_is_help=True,
)

_PRESET = typer.Option("quick", "--preset", help="quick (minutes on 2 cores) or paper (full).")
_OUT = typer.Option(Path("out/eval"), "--out", "-o", help="Results folder (resumable).")
_TASKS = typer.Option(None, "--task", "-t", help="A task (repeatable; default: the preset's).")
_METHODS = typer.Option(None, "--method", "-m", help="A method (repeatable; default: preset's).")
_OBJECTS = typer.Option(
    None, "--objects", "-n", help="An object count (repeatable, up to 15; default: the preset's)."
)
_PROBLEMS = typer.Option(None, "--problems", min=1, help="Fresh problems per object count.")
_WORKERS = typer.Option(2, "--workers", "-j", min=1, help="Parallel workers.")
_LIMIT = typer.Option(30.0, "--limit-s", help="Time limit per fresh problem, seconds.")


def _overrides(**values: Any) -> dict[str, Any]:
    return {k: tuple(v) if isinstance(v, list) else v for k, v in values.items() if v}


def _run(experiment: str, preset: str, out: Path, **overrides: Any) -> None:
    from dominfer.eval.experiments import preset as find_preset
    from dominfer.eval.experiments import run_eval
    from dominfer.eval.figures import summary_markdown, write_figures

    config = replace(find_preset(preset, experiment), **overrides)
    console = Console(stderr=True)
    with Progress(
        TextColumn("[bold]{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TimeElapsedColumn(),
        TextColumn("left"),
        TimeRemainingColumn(),
        console=console,
    ) as progress:
        bars: dict[str, Any] = {}

        def planned(jobs: Any, preparations: int, cases: int) -> None:
            for note in jobs.skipped:
                console.print(f"skipped: {note}")
            bars["prep"] = progress.add_task("preparing", total=preparations)
            bars["cases"] = progress.add_task(experiment, total=cases)

        def prepared(folder: str) -> None:
            progress.advance(bars["prep"])

        def finished(row: Any) -> None:
            progress.advance(bars["cases"])

        table = run_eval(config, out, on_prepared=prepared, on_row=finished, on_jobs=planned)
    written = write_figures(table, out / "figures")
    typer.echo(summary_markdown(table.filter(table["experiment"] == experiment)))
    typer.echo(f"results: {out / 'results.parquet'} ({len(table)} rows)")
    typer.echo(f"figures: {', '.join(str(p) for p in written)}")


@app.command("success")
@reports_errors
def success(
    preset: str = _PRESET,
    out: Path = _OUT,
    tasks: list[str] | None = _TASKS,
    methods: list[str] | None = _METHODS,
    objects: list[int] | None = _OBJECTS,
    problems: int | None = _PROBLEMS,
    limit_s: float = _LIMIT,
    dataset: str = typer.Option(
        "", "--dataset", help="The BC policies' training set, ROOT:NAME@VERSION."
    ),
    executor: str = EXECUTOR,
    workers: int = _WORKERS,
    ray_address: str | None = RAY_ADDRESS,
) -> None:
    """Planning success on fresh problems against the number of objects, per task and method
    (ours with a learned and a uniform prior from one demonstration per task; the BC policies)."""
    _run(
        "success",
        preset,
        out,
        **_overrides(tasks=tasks, methods=methods, objects=objects, problems=problems),
        limit_s=limit_s,
        dataset=dataset,
        executor=executor_config(executor, workers, ray_address),
    )


@app.command("search-cost")
@reports_errors
def search_cost(
    preset: str = _PRESET,
    out: Path = _OUT,
    tasks: list[str] | None = _TASKS,
    methods: list[str] | None = _METHODS,
    rib_seeds: list[int] | None = typer.Option(
        None, "--rib-seed", help="A seed of RIB's runs (repeatable)."
    ),
    prior: str = typer.Option("uniform", "--prior", help="The prior of every search."),
    executor: str = EXECUTOR,
    workers: int = _WORKERS,
    ray_address: str | None = RAY_ADDRESS,
) -> None:
    """Motion-planner queries (requested and issued), candidates and wall time of ours, RIB,
    contraction and blind hill-climbing, per task."""
    _run(
        "search-cost",
        preset,
        out,
        **_overrides(tasks=tasks, methods=methods, rib_seeds=rib_seeds),
        prior=prior,
        executor=executor_config(executor, workers, ray_address),
    )


@app.command("validation-size")
@reports_errors
def validation_size(
    preset: str = _PRESET,
    out: Path = _OUT,
    tasks: list[str] | None = _TASKS,
    methods: list[str] | None = _METHODS,
    sizes: list[int] | None = typer.Option(None, "--size", help="A |Q_v| value (repeatable)."),
    objects: list[int] | None = _OBJECTS,
    problems: int | None = _PROBLEMS,
    limit_s: float = _LIMIT,
    executor: str = EXECUTOR,
    workers: int = _WORKERS,
    ray_address: str | None = RAY_ADDRESS,
) -> None:
    """Success of the inferred domain on fresh problems for |Q_v| = 1, 2, 3, 5 per task."""
    _run(
        "validation-size",
        preset,
        out,
        **_overrides(tasks=tasks, methods=methods, sizes=sizes, objects=objects, problems=problems),
        limit_s=limit_s,
        executor=executor_config(executor, workers, ray_address),
    )


@app.command("report")
@reports_errors
def report(
    results: Path = typer.Argument(..., help="A results folder or results.parquet.", exists=True),
    out: Path | None = typer.Option(None, "--out", "-o", help="Figures folder."),
) -> None:
    """Figures and the markdown summary of a results table."""
    from dominfer.eval.figures import summary_markdown, write_figures
    from dominfer.eval.results import read_results

    table = read_results(results)
    folder = out or (results if results.is_dir() else results.parent) / "figures"
    written = write_figures(table, folder)
    typer.echo(summary_markdown(table))
    typer.echo(f"figures: {', '.join(str(p) for p in written)}")


@app.command("forget")
@reports_errors
def forget(
    results: Path = typer.Argument(..., help="A results folder.", exists=True, file_okay=False),
    experiment: str | None = typer.Option(
        None, "--experiment", "-e", help="success, search-cost or validation-size."
    ),
    method: list[str] = typer.Option([], "--method", "-m", help="A method (repeatable)."),
    task: list[str] = typer.Option([], "--task", "-t", help="A task (repeatable)."),
    objects: list[int] = typer.Option([], "--objects", "-n", help="An object count (repeatable)."),
) -> None:
    """Drop finished cases (all filters must match), so the next run measures them again."""
    from dominfer.eval.results import ResultStore

    dropped = ResultStore(results).forget(
        experiment=experiment, methods=method, tasks=task, objects=objects
    )
    typer.echo(f"forgot {len(dropped)} case(s) of {results}")


@app.command("domain")
@reports_errors
def domain(
    domain_file: Path = typer.Argument(
        ..., help="A domain (PDDL), e.g. an inference's.", exists=True
    ),
    task: str = typer.Option(..., "--task", "-t", help="The task whose fresh problems to solve."),
    objects: list[int] = typer.Option(
        [2, 4, 6], "--objects", "-n", help="An object count (repeatable: -n 2 -n 4 -n 6)."
    ),
    problems: int = typer.Option(2, "--problems", min=1, help="Fresh problems per count."),
    limit_s: float = _LIMIT,
    out: Path | None = typer.Option(
        None,
        "--out",
        "-o",
        help="Results folder (default: eval/ beside the domain file, not the experiments' "
        "out/eval).",
        show_default=False,
    ),
    workers: int = _WORKERS,
) -> None:
    """A given domain on fresh problems of a task, solved in simulation: a table of success,
    its rows written to --out (by default the folder eval beside the domain file)."""
    from rich.table import Table

    from dominfer.eval.experiments import given_domain

    out = out if out is not None else domain_file.parent / "eval"

    table = given_domain(
        domain_file, task, out, objects=objects, problems=problems, limit_s=limit_s,
        workers=workers,
    )  # fmt: skip
    rows = table.filter((table["method"] == "given") & (table["task"] == task)).sort("objects")
    shown = Table(title=f"{domain_file} on fresh {task} problems", title_justify="left")
    for column in ("objects", "seed", "solved", "steps", "queries", "time s", "reason"):
        shown.add_column(column)
    for r in rows.iter_rows(named=True):
        shown.add_row(
            str(r["objects"]),
            str(r["seed"]),
            "yes" if r["success"] else "no",
            str(r["plan_length"]),
            str(r["requested"]),
            f"{r['time_s']:.1f}",
            r["reason"] + (f": {r['detail'][:60]}" if r["detail"] and not r["success"] else ""),
        )
    Console(width=120).print(shown)
    solved = int(rows["success"].sum())
    typer.echo(f"solved {solved} of {len(rows)} fresh problems; results in {out}")
    if solved < len(rows):
        raise typer.Exit(1)
