"""``dominfer ingest``: robot logs (MCAP, ROS 1 bags, rosbag2) into pose tables, atom intervals
and logical trajectories."""

from __future__ import annotations

import os
import traceback
from pathlib import Path
from typing import TYPE_CHECKING

import typer
from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

from dominfer.cli.output import failure, print_error
from dominfer.cli.scene_option import FRAME_NAME, GRIPPER_FRAME, POSE_TOPIC, SCENE, log_reader
from dominfer.errors import DominferError

if TYPE_CHECKING:
    from dominfer.ingest.pipeline import IngestConfig


def _one(
    paths: tuple[Path, ...],
    config: IngestConfig,
    out: Path | None,
    several: bool,
    print_only: bool,
    absolute_times: bool,
) -> None:
    """Ingest one log (a file or folder, or the split files of one recording) and print or
    write what it gave; IngestError (after the output) when it holds no action."""
    from dominfer.ingest.pipeline import ingest, write_outputs

    result = ingest(paths[0] if len(paths) == 1 else paths, config)
    if print_only:
        from dominfer.inference.gaps import find_gaps
        from dominfer.logic.vocabulary import Vocabulary

        start = None if absolute_times else result.log.start_ns
        typer.echo(result.trajectory.to_text(start), nl=False)
        typer.echo(f"  {result.read_line()}")
        unknown = result.unknown_summary()
        if unknown:
            typer.echo(f"  {unknown}")
        for gap in find_gaps([result], Vocabulary.default()):
            typer.echo(f"  gap: {gap.describe()}")
    else:
        target = out or Path()
        written = write_outputs(result, target / _name(paths) if several else target)
        typer.echo(result.summary())
        typer.echo(f"  wrote {', '.join(str(p) for p in written)}")
    result.require_actions()  # a trajectory without actions is a failure, said with why


def _name(paths: tuple[Path, ...]) -> str:
    """The output folder of a log: its file's or folder's name without the suffix; of split
    files, what their names share (``demo`` of ``demo_0.bag``, ``demo_1.bag``)."""
    if len(paths) == 1:
        return paths[0].stem
    stems = [p.stem for p in paths]
    shared = os.path.commonprefix(stems).rstrip("_-. ")  # noqa: RUF071 - names, not paths
    return shared or paths[0].stem


def _unexpected(path: Path, exc: Exception) -> str:
    """The report of an exception dominfer did not raise on purpose."""
    frames = traceback.extract_tb(exc.__traceback__)
    at = f" (in {Path(frames[-1].filename).name}:{frames[-1].lineno})" if frames else ""
    return (
        f"{path}: unexpected {type(exc).__name__}: {exc}{at}; this is a bug in dominfer: "
        "please report it, with this log and this message"
    )


def ingest(
    logs: list[Path] = typer.Argument(
        ...,
        help="Logs (MCAP files, ROS 1 bags, rosbag2 folders, .db3 files), or folders of them. "
        "ROS 1 bags given together, or in one folder, are the split bags of one recording.",
        exists=True,
    ),
    out: Path | None = typer.Option(
        None,
        "--out",
        "-o",
        help="Output folder (one subfolder per log for several logs); required unless --print.",
        show_default=False,
    ),
    print_only: bool = typer.Option(
        False, "--print", help="Print the logical trajectory; write nothing."
    ),
    absolute_times: bool = typer.Option(
        False,
        "--absolute-times",
        help="--print times as the log stamps them (Unix time for a real log) instead of "
        "seconds from its first pose.",
    ),
    rate: float = typer.Option(30.0, "--rate", help="Clock of the predicate series, Hz."),
    min_duration: float = typer.Option(
        0.1, "--min-duration", help="Changes shorter than this (s) are tracker flicker."
    ),
    ignore_labels: bool = typer.Option(
        False, "--ignore-labels", help="Segment from the data even where labels exist."
    ),
    max_unseen_frames: float = typer.Option(
        15.0,
        "--max-unseen-frames",
        min=1.0,
        help="An object (or the gripper) not seen for longer than this many of its median "
        "frame periods is lost there: the atoms that depend on it are unknown. Shorter dropouts "
        "are bridged.",
    ),
    keep_last_pose: bool = typer.Option(
        False,
        "--keep-last-pose",
        help="Never unknown: a lost object keeps its last pose for as long as it is gone.",
    ),
    scene: Path | None = SCENE,
    pose_topic: list[str] = POSE_TOPIC,
    frame_name: list[str] = FRAME_NAME,
    gripper_frame: str | None = GRIPPER_FRAME,
) -> None:
    """Read logs, evaluate every predicate over time, extract the logical trajectories.

    A log's container is found by its content: an MCAP file (Foxglove protobuf or JSON, ROS 1 or
    ROS 2 messages), a ROS 1 bag (or the split bags of one recording, read as one log), a
    rosbag2 folder (metadata.yaml with .db3 or .mcap files) or a bare .db3 file. For each log it
    writes poses.parquet, atoms.parquet (atom intervals: true, and unknown where the tracker lost
    an object for longer than --max-unseen-frames) and trajectory.json, and
    prints a summary. The scene (the log's own, or --scene) is checked against the log first:
    an object without a pose, an unknown type, sizes in another unit than metres, no table or
    a scene pose that the log's frame contradicts stops the log, with the fix. A bad log is
    reported and skipped, and so is a log that makes dominfer fail unexpectedly (a bug: the
    message says so); a log in which no action is found is written or printed, then reported
    with why (what never moved, what never rested). The exit code is then 1.
    """
    from dominfer.ingest.atoms.series import SeriesConfig
    from dominfer.ingest.pipeline import IngestConfig
    from dominfer.ingest.read.containers import find_logs

    if out is None and not print_only:
        raise typer.BadParameter("give --out DIR, or --print to write nothing", param_hint="--out")
    try:
        files = find_logs(logs)
    except DominferError as exc:
        raise typer.BadParameter(str(exc), param_hint="LOGS") from None
    if not files:
        raise typer.BadParameter(
            "no logs found (MCAP files, ROS 1 bags, rosbag2 folders, .db3 files)",
            param_hint="LOGS",
        )
    try:
        config = IngestConfig(
            reader=log_reader(scene, pose_topic, frame_name, gripper_frame),
            series=SeriesConfig(
                rate_hz=rate,
                min_duration_s=min_duration,
                max_unseen_frames=None if keep_last_pose else max_unseen_frames,
            ),
            ignore_labels=ignore_labels,
        )
    except DominferError as exc:
        raise typer.BadParameter(str(exc)) from None
    console = Console(stderr=True)
    failed = 0
    several = len(files) > 1
    with Progress(
        TextColumn("[bold]ingesting"),
        BarColumn(),
        MofNCompleteColumn(),
        TimeElapsedColumn(),
        console=console,
        disable=not several,
    ) as progress:
        bar = progress.add_task("ingest", total=len(files))
        for paths in files:
            try:
                _one(paths, config, out, several, print_only, absolute_times)
            except DominferError as exc:
                failed += 1
                print_error(exc, console=console)
            except OSError as exc:  # the output could not be written
                failed += 1
                print_error(f"{paths[0]}: {exc}", console=console)
            except Exception as exc:  # a bug: report it and go on with the other logs
                failed += 1
                print_error(_unexpected(paths[0], exc), console=console)
            progress.advance(bar)
    if failed:
        raise failure(f"{failed} of {len(files)} logs failed")
