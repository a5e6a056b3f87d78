"""``dominfer dataset``: build, generate, verify, list, show, diff and export versioned datasets."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import typer
from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

from dominfer.cli.list_options import ListAlias, accepting, whole_number
from dominfer.cli.options import EXECUTOR, RAY_ADDRESS, executor_config
from dominfer.cli.output import failure, print_error, reports_errors
from dominfer.cli.scene_option import FRAME_NAME, GRIPPER_FRAME, POSE_TOPIC, SCENE, log_reader
from dominfer.errors import DominferError

if TYPE_CHECKING:
    from dominfer.datasets.build import BuildResult
    from dominfer.ingest.scene.scene_file import SceneFile

app = typer.Typer(
    help=(
        "Versioned datasets: <root>/<name>/<version>/ with manifest.json, Parquet tables "
        "(episodes, transitions, atoms, poses, properties, problems, labels) and the logs; "
        "exported to and built from LeRobot v3.0 datasets."
    ),
    no_args_is_help=True,
)

ROOT_HELP = "Folder of the datasets."

# The spelling of earlier releases, several values after one flag (--tasks a b, --objects 2 3 4):
# accepted until the next release, hidden from --help, with a note on standard error.
_EARLIER_LISTS = accepting(
    ListAlias("--tasks", "--task"), ListAlias("--objects", "--objects", whole_number)
)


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


def _scene_file(path: Path | None) -> SceneFile | None:
    """The scene file at ``path`` (None without one); one that does not read is a usage error
    naming ``--scene``."""
    from dominfer.ingest.scene.scene_file import read_scene

    if path is None:
        return None
    try:
        return read_scene(path)
    except DominferError as exc:
        raise typer.BadParameter(str(exc), param_hint="--scene") from None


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


@app.command("generate", cls=_EARLIER_LISTS)
@reports_errors
def generate(
    name: str = typer.Argument(..., help="Dataset name."),
    tasks: list[str] = typer.Option(
        ...,
        "--task",
        "-t",
        help="A task to sample (repeatable: -t stacking -t hanoi; see `dominfer sim tasks`).",
    ),
    per_task: int = typer.Option(30, "--per-task", min=1, help="Problems per task."),
    objects: list[int] = typer.Option(
        [2, 3, 4],
        "--objects",
        "-n",
        help="An object count (repeatable: -n 2 -n 3 -n 4); a task's problems cycle through them.",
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

    Example (two problems each of stacking and Hanoi, with 2 and then 3 objects):

      dominfer dataset generate small -t stacking -t hanoi -n 2 -n 3 --per-task 2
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
        [], "--from", help="MCAP logs or folders of them (repeat --from for several)."
    ),
    lerobot: Path | None = typer.Option(
        None,
        "--from-lerobot",
        help=(
            "A LeRobot v3.0 dataset folder instead of logs: each episode becomes a log. A "
            "dominfer export says which columns hold which object; any other dataset needs "
            "--scene with the key lerobot_columns."
        ),
    ),
    action_labels: bool = typer.Option(
        True,
        "--action-labels/--segment",
        help="--from-lerobot: keep an export's action labels, or segment every episode anew.",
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
    """Turn existing logs (simulated or human, labelled or not), or the episodes of a LeRobot
    dataset, into a dataset version.

    Logs whose scene names no known task and seed are kept, flagged unlabelled; a log that fails
    to ingest is reported, skipped and recorded in the manifest.

    Example (a LeRobot dataset that `dataset export` wrote):

      dominfer dataset build again --from-lerobot out/lerobot
    """
    from dominfer.datasets.build import BuildConfig, build
    from dominfer.ingest.pipeline import IngestConfig

    if bool(sources) == (lerobot is not None):
        raise typer.BadParameter("give logs with --from, or one --from-lerobot folder")
    ex = executor_config(executor, workers, ray_address)
    if lerobot is not None:
        from dominfer.datasets.lerobot_import import LeRobotImportConfig, build_from_lerobot

        imported = LeRobotImportConfig(_scene_file(scene), action_labels)
        result = _run_with_progress(
            "building",
            lambda advance: build_from_lerobot(
                root,
                name,
                lerobot,
                imported,
                BuildConfig(labels=labels),
                version=version,
                executor=ex,
                progress=advance,
            ),
        )
        _report(result)
        return
    reader = log_reader(scene, pose_topic, frame_name, gripper_frame)
    config = BuildConfig(labels=labels, ingest=IngestConfig(reader=reader))
    result = _run_with_progress(
        "building",
        lambda advance: build(
            root, name, sources, config, version=version, executor=ex, progress=advance
        ),
    )
    _report(result)


@app.command("export")
@reports_errors
def export(
    ref: str = typer.Argument(..., help="NAME (latest version) or NAME@VERSION."),
    fmt: str = typer.Option(..., "--format", help="The format to write: lerobot (LeRobot v3.0)."),
    out: Path = typer.Option(..., "--out", "-o", help="The folder to write (must not exist)."),
    root: Path = typer.Option(Path("datasets"), "--root", help=ROOT_HELP),
    fps: int | None = typer.Option(
        None, "--fps", min=1, help="Frames per second (default: the version's own pose rate)."
    ),
) -> None:
    """Write a version's episodes as a dataset that robot-learning tools open.

    LeRobot v3.0 (lerobot's LeRobotDataset, Rerun): per frame every object's pose, the
    gripper's pose and opening (observation.state), where each object was seen
    (observation.object_mask), the objects' properties, the next frame's gripper command
    (action) and the action segment under way; per episode the goal as a sentence and
    dominfer's labels. The same version gives the same bytes; an existing folder is left alone.

    Example:

      dominfer dataset export small@1.0.0 --format lerobot --out out/small-lerobot
    """
    from dominfer.datasets.lerobot_export import LeRobotExportConfig, export_lerobot

    formats = ("lerobot",)
    if fmt not in formats:
        raise typer.BadParameter(f"unknown format {fmt!r} (known: {', '.join(formats)})")
    done = export_lerobot(root, ref, out, LeRobotExportConfig(fps=fps))
    info = done.info
    if done.reused:
        typer.echo(f"{done.path} holds this export of {info.dataset} already; left as it is")
    else:
        typer.echo(f"{info.dataset} → {done.path} (LeRobot v3.0)")
    typer.echo(
        f"  {done.episodes} episodes, {done.frames} frames at {done.fps} fps, "
        f"{len(done.tasks)} tasks, {info.layout.slots} object slots"
    )
    for i in info.episodes_left_out:
        typer.echo(f"  left out episode {i}: it has no poses")
    typer.echo(f"  fingerprint: {info.fingerprint}")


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
        print_error(f"{report.folder / mismatch.path}: {mismatch.what}")
    raise failure(f"{m.name}@{m.version}: {len(report.mismatches)} files differ from the manifest")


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


@app.command("show")
@reports_errors
def show(
    ref: str = typer.Argument(..., help="NAME (latest version) or NAME@VERSION."),
    root: Path = typer.Option(Path("datasets"), "--root", help=ROOT_HELP),
) -> None:
    """Summary of a version: counts, label statuses and, per task, the label sets found."""
    from dominfer.datasets.dataset import Dataset
    from dominfer.datasets.summary import task_summaries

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
    for summary in task_summaries(ds):
        status = ", ".join(f"{k} {v}" for k, v in summary.statuses)
        typer.echo(f"{summary.task}: {summary.problems} problems ({status})")
        for labels, n in summary.label_sets:
            typer.echo(f"  {n:3d} × predicates {{{', '.join(labels.predicates)}}}")
            typer.echo(f"        actions    {{{', '.join(labels.actions)}}}")


_MARK = {"removed": "-", "added": "+", "changed": "~"}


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
    from dominfer.datasets.summary import diff_versions

    found = diff_versions(Dataset.open(root, a), Dataset.open(root, b))
    if found.same:
        typer.echo(
            f"{found.left} and {found.right} hold the same content ({found.left_fingerprint[:12]})"
        )
        return
    typer.echo(
        f"{found.left} {found.left_fingerprint[:12]}  vs  "
        f"{found.right} {found.right_fingerprint[:12]}"
    )
    for file in found.files:
        typer.echo(f"  {_MARK[file.change]} {file.path}")
    if found.build_config_differs:
        typer.echo("  build configs differ")
    for count in found.tasks:
        typer.echo(f"  {count.task}: {count.left} → {count.right} problems")
    for sets in found.label_sets:
        typer.echo(
            f"  {sets.task}: label sets differ ({len(sets.only_left)} only in {found.left}, "
            f"{len(sets.only_right)} only in {found.right})"
        )
    raise typer.Exit(1)
