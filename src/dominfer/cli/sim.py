"""``dominfer sim``: list the tasks, record simulated demonstrations."""

from __future__ import annotations

from pathlib import Path

import typer
from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn
from rich.table import Table

from dominfer.cli.options import parse_fidelity
from dominfer.cli.output import failure, print_error, reports_errors
from dominfer.errors import DominferError

app = typer.Typer(
    help="Simulated worlds: list the tasks, record demonstrations to MCAP.",
    no_args_is_help=True,
)


@app.command("tasks")
@reports_errors
def tasks() -> None:
    """List the tasks: dominfer's 9 basic ones, its 3 composed ones never seen in training, and
    the loaded plugins' (`--plugin`)."""
    from dominfer.logic.tasks import TASKS

    table = Table(title="Tasks", title_justify="left")
    table.add_column("task", style="bold")
    table.add_column("kind")
    table.add_column("objects")
    table.add_column("reference domain")
    table.add_column("plugin")
    table.add_column("what to do")
    for t in TASKS.values():
        kind = "composed" if t.composed else "basic"
        reference = Path(t.reference_source).stem if t.reference_pddl is not None else "none"
        objects = f"{t.min_objects}-{t.max_objects}"
        table.add_row(t.name, kind, objects, reference, t.plugin, t.description)
    Console(width=140).print(table)


@app.command("demo")
@reports_errors
def demo(
    task: str = typer.Option(..., "--task", "-t", help="Task name (see `dominfer sim tasks`)."),
    objects: int = typer.Option(
        3, "--objects", "-n", help="Number of movable objects (see `dominfer sim tasks`)."
    ),
    seed: int = typer.Option(0, "--seed", "-s", help="Problem seed; the same seed, the same demo."),
    out: Path = typer.Option(
        ..., "--out", "-o", help="Output .mcap file, or a folder when --count is above 1."
    ),
    count: int = typer.Option(1, "--count", "-k", min=1, help="Record K demos, seeds S..S+K-1."),
    fidelity: str = typer.Option(
        "kinematic", "--fidelity", help="kinematic (IK at key poses) or full (OMPL paths)."
    ),
    motion_planner: str = typer.Option(
        "rrtconnect",
        "--motion-planner",
        help="OMPL planner of full-fidelity paths: rrtconnect or bitstar.",
    ),
    labels: bool = typer.Option(
        True,
        "--labels/--no-labels",
        help="Write action labels on /actions (off: like a human demo).",
    ),
    rate: float = typer.Option(30.0, "--rate", help="Recording rate, samples per sim second."),
    noise_mm: float = typer.Option(0.0, "--noise-mm", help="Pose noise (std dev), millimetres."),
    noise_deg: float = typer.Option(0.0, "--noise-deg", help="Orientation noise (std dev), deg."),
    drop: float = typer.Option(0.0, "--drop", help="Fraction of /tf messages dropped, 0-1."),
) -> None:
    """Plan with the task's reference domain, execute with the skills, record an MCAP log."""
    from dominfer.rollout.demonstrator import DemoConfig, DemoResult, record_demo

    mode = parse_fidelity(fidelity)
    config = DemoConfig(
        fidelity=mode,
        rate_hz=rate,
        labels=labels,
        pose_noise_m=noise_mm / 1000.0,
        pose_noise_deg=noise_deg,
        drop_rate=drop,
        motion_planner=motion_planner,
    )
    console = Console(stderr=True)
    targets = [(seed, out)] if count == 1 else [
        (s, out / f"{task}-{objects}-{s}.mcap") for s in range(seed, seed + count)
    ]  # fmt: skip
    results: list[DemoResult] = []
    failed = 0
    with Progress(
        TextColumn("[bold]{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TimeElapsedColumn(),
        console=console,
        disable=count == 1,
    ) as progress:
        bar = progress.add_task(f"recording {task}", total=len(targets))
        for s, path in targets:
            try:
                results.append(record_demo(task, objects, s, path, config))
            except DominferError as exc:
                if count == 1:
                    raise
                failed += 1
                print_error(exc, prefix=f"seed {s}: ", console=console)
            progress.advance(bar)
    for r in results:
        typer.echo(
            f"{r.path}: {r.problem.task}, {r.problem.n_objects} objects, seed {r.problem.seed}, "
            f"{len(r.plan)} actions, {r.duration_ns / 1e9:.1f} s sim time, {r.frames} frames, "
            f"{r.queries} motion-planner queries"
        )
    if failed:
        raise failure(f"{failed} of {len(targets)} demos failed")


@app.command("human")
@reports_errors
def human(
    task: str = typer.Option(..., "--task", "-t", help="Task name (see `dominfer sim tasks`)."),
    objects: int = typer.Option(3, "--objects", "-n", help="Number of movable objects."),
    seed: int = typer.Option(0, "--seed", "-s", help="Problem seed; the same seed, the same demo."),
    out: Path = typer.Option(
        ..., "--out", "-o", help="Output: a .mcap log or ROS 2 bag, or a FoundationPose folder."
    ),
    format: str = typer.Option(
        "mcap", "--format", "-f", help="mcap (dominfer log), ros2 (bag of TF) or foundationpose."
    ),
    noise_mm: float = typer.Option(2.0, "--noise-mm", help="Tracker position noise, mm."),
    noise_deg: float = typer.Option(2.0, "--noise-deg", help="Tracker rotation noise, degrees."),
    drop: float = typer.Option(0.05, "--drop", help="Share of frames lost in runs, 0-1."),
    rate: float = typer.Option(30.0, "--rate", help="Tracker frames per second."),
    hide_carried: float = typer.Option(
        0.0,
        "--hide-carried",
        min=0.0,
        max=1.0,
        help="Share of each carry, its middle, hidden by the hand, 0-1 (1: the object is seen "
        "only where it rests before and after).",
    ),
    hide_resting: float = typer.Option(
        0.0,
        "--hide-resting",
        min=0.0,
        help="Seconds a resting object is hidden behind another, from the start of another "
        "object's carry (0: never).",
    ),
    hidden_resting: int = typer.Option(
        1, "--hidden-resting", min=0, help="How many resting objects --hide-resting hides."
    ),
    still: str | None = typer.Option(
        None,
        "--still",
        help="initial or final: no moves, the scene standing still at the problem's start or "
        "goal (for `dominfer problem from-log`).",
    ),
) -> None:
    """Generate a human demonstration: objects moved by hand, seen by a pose tracker.

    The objects are lifted, carried with a tilt and a wobble and set down where the task's
    reference plan puts them, with pauses between moves; poses come in the camera frame with
    tracker noise and lost frames, no gripper, no labels; --hide-carried and --hide-resting hide
    objects for longer, as a hand or another object does. The scene file (objects, the fixtures'
    poses) is written beside the recording; read the recording with `--scene` where it has no
    dominfer.scene record (the ROS 2 bag).
    """
    from dominfer.rollout.human import (
        FORMATS,
        HumanConfig,
        MotionConfig,
        TrackerConfig,
        record_human_demo,
    )
    from dominfer.rollout.human_motion import STILLS

    if format not in FORMATS:
        raise typer.BadParameter(f"choose one of {', '.join(FORMATS)}", param_hint="--format")
    if still is not None and still not in STILLS:
        raise typer.BadParameter("choose initial or final", param_hint="--still")
    config = HumanConfig(
        MotionConfig(rate_hz=rate),
        TrackerConfig(
            noise_mm=noise_mm,
            noise_deg=noise_deg,
            drop_rate=drop,
            hide_carried=hide_carried,
            hide_resting_s=hide_resting,
            hidden_resting=hidden_resting,
        ),
    )
    made = record_human_demo(task, objects, seed, out, config, format=format, still=still)
    moves = ", ".join(" ".join(str(a) for a in m.actions) for m in made.moves) or "none"
    typer.echo(
        f"{made.path}: {task}, {objects} objects, seed {seed}; moves: {moves}; "
        f"scene file {made.scene_file}"
    )
