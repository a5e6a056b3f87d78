"""``dominfer dataset``: build, generate, verify, list, show and diff versioned datasets."""

from __future__ import annotations

from collections import Counter
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import typer
from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn
from typer.core import TyperCommand

from dominfer.cli.options import EXECUTOR, RAY_ADDRESS, executor_config
from dominfer.cli.output import reports_errors
from dominfer.cli.scene_option import FRAME_NAME, GRIPPER_FRAME, POSE_TOPIC, SCENE, log_reader

if TYPE_CHECKING:
    from dominfer.datasets.build import BuildResult
    from dominfer.datasets.dataset import Dataset

app = typer.Typer(
    help=(
        "Versioned datasets: <root>/<name>/<version>/ with manifest.json, Parquet tables "
        "(episodes, transitions, atoms, poses, problems, labels) and the logs."
    ),
    no_args_is_help=True,
)

ROOT_HELP = "Folder of the datasets."


class _ListOptions(TyperCommand):
    """A command whose ``--tasks`` and ``--objects`` take several values after one flag
    (``--objects 2 3 4``), as well as the flag repeated."""

    greedy = ("--tasks", "--objects")

    def parse_args(self, ctx: Any, args: list[str]) -> list[str]:  # typer's own click Context
        return super().parse_args(ctx, _expand(args, self.greedy))


def _expand(args: Sequence[str], greedy: Sequence[str]) -> list[str]:
    """``--objects 2 3 4`` → ``--objects 2 --objects 3 --objects 4``: the values after a greedy
    flag run up to the next argument starting with ``-`` (so NAME goes before them)."""
    out: list[str] = []
    flag: str | None = None
    taken = False
    for arg in args:
        if flag is not None and arg not in greedy and not arg.startswith("-"):
            out += [flag, arg]
            taken = True
            continue
        if flag is not None and not taken:
            out.append(flag)  # a flag without values: click reports it
        flag, taken = (arg, False) if arg in greedy else (None, False)
        if flag is None:
            out.append(arg)
    if flag is not None and not taken:
        out.append(flag)
    return out


def _progress(console: Console, label: str) -> Progress:
    return Progress(
        TextColumn(f"[bold]{label}"),
        BarColumn(),
        MofNCompleteColumn(),
        TimeElapsedColumn(),
        console=console,
        transient=False,
    )


def _run_with_progress(label: str, run: Any) -> BuildResult:
    console = Console(stderr=True)
    with _progress(console, label) as progress:
        bar = progress.add_task(label, total=None)

        def advance(done: int, total: int) -> None:
            progress.update(bar, completed=done, total=total)

        result: BuildResult = run(advance)
    return result


def _report(result: BuildResult) -> None:
    m = result.manifest
    if result.reused:
        typer.echo(f"{result.ref} was built from this config before; left as it is")
    else:
        typer.echo(
            f"{result.ref}: {m.info.total_episodes} episodes in {result.time_s:.1f} s "
            f"({result.ran} run, {result.resumed} resumed from the work folder)"
        )
    statuses = ", ".join(f"{k} {v}" for k, v in sorted(m.info.label_status.items()))
    typer.echo(f"  path: {result.path}")
    typer.echo(f"  labels: {statuses or 'none'}")
    for skipped in m.skipped:
        typer.secho(f"  skipped {skipped['source']}: {skipped['error']}", fg=typer.colors.YELLOW)
    typer.echo(f"  fingerprint: {m.fingerprint}")


@app.command("generate", cls=_ListOptions)
@reports_errors
def generate(
    name: str = typer.Argument(..., help="Dataset name."),
    tasks: list[str] = typer.Option(
        ..., "--tasks", help="Tasks to sample (several after one --tasks)."
    ),
    per_task: int = typer.Option(30, "--per-task", min=1, help="Problems per task."),
    objects: list[int] = typer.Option(
        [2, 3, 4], "--objects", help="Object counts, cycled through per task (e.g. 2 3 4)."
    ),
    seed: int = typer.Option(0, "--seed", help="Seed of each task's first problem."),
    version: str | None = typer.Option(
        None, "--version", help="Version to write (default: 1.0.0, or the next minor)."
    ),
    root: Path = typer.Option(Path("datasets"), "--root", help=ROOT_HELP),
    executor: str = EXECUTOR,
    workers: int = typer.Option(1, "--workers", min=1, help="Jobs run at once."),
    ray_address: str | None = RAY_ADDRESS,
) -> None:
    """Sample problems in the simulator, record a demonstration of each, ingest and label it.

    A problem's label marks the predicates and actions it needs: the task's reference-domain
    elements are removed one at a time while the problem still solves in simulation. A killed
    run resumes from its work folder when started again with the same options.
    """
    from dominfer.datasets.build import GenerateConfig
    from dominfer.datasets.build import generate as run

    config = GenerateConfig(tuple(tasks), per_task, tuple(objects), seed)
    ex = executor_config(executor, workers, ray_address)
    result = _run_with_progress(
        "generating",
        lambda advance: run(root, name, config, version=version, executor=ex, progress=advance),
    )
    _report(result)


@app.command("build")
@reports_errors
def build_(
    name: str = typer.Argument(..., help="Dataset name."),
    sources: list[Path] = typer.Option(
        ..., "--from", help="MCAP logs or folders of them (repeat --from for several)."
    ),
    version: str | None = typer.Option(
        None, "--version", help="Version to write (default: 1.0.0, or the next minor)."
    ),
    root: Path = typer.Option(Path("datasets"), "--root", help=ROOT_HELP),
    labels: bool = typer.Option(
        True, "--labels/--no-labels", help="Label logs of a known task and seed (TAMP checks)."
    ),
    executor: str = EXECUTOR,
    workers: int = typer.Option(1, "--workers", min=1, help="Jobs run at once."),
    ray_address: str | None = RAY_ADDRESS,
    scene: Path | None = SCENE,
    pose_topic: list[str] = POSE_TOPIC,
    frame_name: list[str] = FRAME_NAME,
    gripper_frame: str | None = GRIPPER_FRAME,
) -> None:
    """Turn existing logs (simulated or human, labelled or not) into a dataset version.

    Logs whose scene names no known task and seed are kept, flagged unlabelled; a log that fails
    to ingest is reported, skipped and recorded in the manifest.
    """
    from dominfer.datasets.build import BuildConfig, build
    from dominfer.ingest.pipeline import IngestConfig

    reader = log_reader(scene, pose_topic, frame_name, gripper_frame)
    config = BuildConfig(labels=labels, ingest=IngestConfig(reader=reader))
    ex = executor_config(executor, workers, ray_address)
    result = _run_with_progress(
        "building",
        lambda advance: build(
            root, name, sources, config, version=version, executor=ex, progress=advance
        ),
    )
    _report(result)


@app.command("verify")
@reports_errors
def verify(
    ref: str = typer.Argument(..., help="NAME (latest version) or NAME@VERSION."),
    root: Path = typer.Option(Path("datasets"), "--root", help=ROOT_HELP),
) -> None:
    """Recheck every file's sha256, size and row count; name each file that differs (exit 1)."""
    from dominfer.datasets.store import resolve
    from dominfer.datasets.store import verify as check

    report = check(resolve(root, ref))
    m = report.manifest
    if report.ok:
        typer.echo(f"ok: {m.name}@{m.version}: {len(m.files)} files match, {m.fingerprint}")
        return
    for mismatch in report.mismatches:
        typer.secho(f"error: {report.folder / mismatch.path}: {mismatch.what}", fg="red", err=True)
    typer.secho(
        f"{m.name}@{m.version}: {len(report.mismatches)} files differ from the manifest",
        fg=typer.colors.RED,
        err=True,
    )
    raise typer.Exit(1)


@app.command("list")
@reports_errors
def list_(root: Path = typer.Option(Path("datasets"), "--root", help=ROOT_HELP)) -> None:
    """List every dataset version under the root (only complete ones)."""
    from dominfer.datasets.store import names, read_manifest, versions

    found = False
    for name in names(root):
        for v in versions(root, name):
            m = read_manifest(root / name / v)
            tasks = ", ".join(sorted(m.info.tasks))
            typer.echo(
                f"{name}@{v}  {m.info.total_episodes} episodes  {m.fingerprint[:12]}  "
                f"{m.created}  {tasks}"
            )
            found = True
    if not found:
        typer.echo(f"no datasets under {root}")


def label_sets(dataset: Dataset) -> dict[str, Counter[tuple[tuple[str, ...], tuple[str, ...]]]]:
    """Per task, how many problems have each (predicates, actions) label set."""
    import polars as pl

    labels = dataset.table("labels").filter(pl.col("status") == "labelled")
    out: dict[str, Counter[tuple[tuple[str, ...], tuple[str, ...]]]] = {}
    for row in labels.iter_rows(named=True):
        key = (tuple(row["predicates"]), tuple(row["actions"]))
        out.setdefault(str(row["task"]), Counter())[key] += 1
    return out


@app.command("show")
@reports_errors
def show(
    ref: str = typer.Argument(..., help="NAME (latest version) or NAME@VERSION."),
    root: Path = typer.Option(Path("datasets"), "--root", help=ROOT_HELP),
) -> None:
    """Summary of a version: counts, label statuses and, per task, the label sets found."""
    from dominfer.datasets.dataset import Dataset

    ds = Dataset.open(root, ref)
    m = ds.manifest
    info = m.info
    typer.echo(
        f"{ds.ref}  ({m.build.get('kind')}, created {m.created}, dominfer {m.dominfer_version})"
    )
    typer.echo(f"  fingerprint: {m.fingerprint}")
    typer.echo(f"  vocabulary:  {m.vocabulary_fingerprint}")
    typer.echo(
        f"  {info.total_episodes} episodes, {info.total_transitions} "
        f"transitions, {info.total_frames} frames, {len(m.sources)} logs"
    )
    statuses = ", ".join(f"{k} {v}" for k, v in sorted(info.label_status.items()))
    typer.echo(f"  label status: {statuses}")
    stats = m.stats
    if stats:
        typer.echo(
            f"  built in {stats.get('time_s', 0):.1f} s; labels: {stats.get('tamp_checks', 0)} "
            f"TAMP checks, {stats.get('queries', 0)} motion-planner queries"
        )
    for skipped in m.skipped:
        typer.echo(f"  skipped {skipped['source']}: {skipped['error']}")
    episodes = ds.table("episodes")
    sets = label_sets(ds)
    for task, count in sorted(info.tasks.items()):
        rows = episodes.filter(episodes["task"] == task) if task != "None" else episodes
        by_status = Counter(rows.get_column("label_status").to_list())
        status = ", ".join(f"{k} {v}" for k, v in sorted(by_status.items()))
        typer.echo(f"{task}: {count} problems ({status})")
        for (predicates, actions), n in sorted(sets.get(task, Counter()).items(), key=_by_count):
            typer.echo(f"  {n:3d} × predicates {{{', '.join(predicates)}}}")
            typer.echo(f"        actions    {{{', '.join(actions)}}}")


def _by_count(item: tuple[tuple[tuple[str, ...], tuple[str, ...]], int]) -> tuple[int, str]:
    return -item[1], str(item[0])


@app.command("diff")
@reports_errors
def diff(
    a: str = typer.Argument(..., help="NAME or NAME@VERSION."),
    b: str = typer.Argument(..., help="NAME or NAME@VERSION."),
    root: Path = typer.Option(Path("datasets"), "--root", help=ROOT_HELP),
) -> None:
    """Compare two versions: fingerprints, files, episodes per task, label sets.

    Exit code 0 when their contents are the same, 1 when they differ (as diff(1)).
    """
    from dominfer.datasets.dataset import Dataset

    left, right = Dataset.open(root, a), Dataset.open(root, b)
    ml, mr = left.manifest, right.manifest
    if ml.fingerprint == mr.fingerprint:
        typer.echo(f"{left.ref} and {right.ref} hold the same content ({ml.fingerprint[:12]})")
        return
    typer.echo(f"{left.ref} {ml.fingerprint[:12]}  vs  {right.ref} {mr.fingerprint[:12]}")
    files_l = {f.path: f.sha256 for f in ml.files}
    files_r = {f.path: f.sha256 for f in mr.files}
    for path in sorted(files_l.keys() | files_r.keys()):
        if path not in files_r:
            typer.echo(f"  - {path}")
        elif path not in files_l:
            typer.echo(f"  + {path}")
        elif files_l[path] != files_r[path]:
            typer.echo(f"  ~ {path}")
    if ml.config_hash != mr.config_hash:
        typer.echo("  build configs differ")
    tasks_l, tasks_r = ml.info.tasks, mr.info.tasks
    for task in sorted(tasks_l.keys() | tasks_r.keys()):
        if tasks_l.get(task, 0) != tasks_r.get(task, 0):
            typer.echo(f"  {task}: {tasks_l.get(task, 0)} → {tasks_r.get(task, 0)} problems")
    sets_l, sets_r = label_sets(left), label_sets(right)
    for task in sorted(sets_l.keys() | sets_r.keys()):
        if sets_l.get(task) != sets_r.get(task):
            only_l = set(sets_l.get(task, {})) - set(sets_r.get(task, {}))
            only_r = set(sets_r.get(task, {})) - set(sets_l.get(task, {}))
            typer.echo(
                f"  {task}: label sets differ ({len(only_l)} only in {left.ref}, "
                f"{len(only_r)} only in {right.ref})"
            )
    raise typer.Exit(1)
