"""``dominfer viz``: Rerun recordings of logs and of inference results, offline."""

from __future__ import annotations

from pathlib import Path

import typer
from rich.console import Console

from dominfer.cli.scene_option import FRAME_NAME, GRIPPER_FRAME, POSE_TOPIC, SCENE, log_reader
from dominfer.errors import DominferError


def viz(
    log: Path = typer.Argument(..., help="The MCAP log the recording shows or annotates."),
    out: Path = typer.Option(..., "--out", "-o", help="The .rrd file to write."),
    inference: Path | None = typer.Option(
        None,
        "--inference",
        "-i",
        help="report.json of `dominfer infer`: write an overlay of its results for LOG instead "
        "(the domain, the scores, the search trace, the validation plans run in simulation).",
    ),
    with_import: bool = typer.Option(
        False,
        "--with-import",
        help="Also merge Rerun's own import of the MCAP file (`rerun mcap convert`) into OUT.",
    ),
    replay: bool = typer.Option(
        True, "--replay/--no-replay", help="Run the report's validation plans in simulation."
    ),
    rate: float = typer.Option(30.0, "--rate", help="Clock of the predicate series, Hz."),
    min_duration: float = typer.Option(
        0.1, "--min-duration", help="Changes shorter than this (s) are tracker flicker."
    ),
    spawn: bool = typer.Option(
        False, "--spawn", help="Open the Rerun viewer on OUT when it is written."
    ),
    urdf: Path | None = typer.Option(
        None,
        "--urdf",
        help="The robot's URDF, to draw a real robot's log (a bag) from its joint states; "
        "their joint names must be the URDF's. A dominfer log carries its own.",
    ),
    scene: Path | None = SCENE,
    pose_topic: list[str] = POSE_TOPIC,
    frame_name: list[str] = FRAME_NAME,
    gripper_frame: str | None = GRIPPER_FRAME,
) -> None:
    """Write a Rerun recording (.rrd) of LOG, or with --inference an overlay of an inference run.

    A log's recording shows the world in 3D (objects as boxes with their sizes and colours, the
    gripper, the table, the robot arm drawn from its URDF and moved by the log's joint states),
    one 0/1 series per ground atom that changes, grouped by predicate, and
    the action segments with their pre- and post-images, all on the log's clock
    (`message_log_time`, as Rerun's own MCAP import names it). Both kinds of recording carry the
    log's application id and recording id, so opening them together, or `rerun rrd merge`, shows
    one recording. Nothing is sent over the network; no viewer is started unless --spawn.
    """
    from dominfer.ingest.atoms.series import SeriesConfig
    from dominfer.ingest.pipeline import IngestConfig
    from dominfer.viz.recording import VizConfig, write_log_recording, write_overlay
    from dominfer.viz.rerun_tool import open_viewer

    try:
        config = VizConfig(
            ingest=IngestConfig(
                reader=log_reader(scene, pose_topic, frame_name, gripper_frame),
                series=SeriesConfig(rate_hz=rate, min_duration_s=min_duration),
            ),
            replay=replay,
            urdf=urdf,
        )
    except DominferError as exc:
        raise typer.BadParameter(str(exc)) from None
    if not log.is_file():
        raise typer.BadParameter(f"{log}: no such file", param_hint="LOG")
    if out.suffix != ".rrd":
        raise typer.BadParameter(f"{out}: the recording must end in .rrd", param_hint="--out")
    console = Console(stderr=True)
    with console.status("") as status:

        def progress(text: str) -> None:
            status.update(text)

        if inference is None:
            made = write_log_recording(log, out, config, progress, with_import=with_import)
            s = made.summary
            ids = made.ids
            lines = [
                f"{s.frames} frames ({s.pose_samples} transforms), {s.atoms} changing atoms "
                f"({s.switches} switches), {s.actions} action segments",
                *([f"robot {s.robot}, {s.robot_joints} joints moved"] if s.robot else []),
                *(f"note: {n}" for n in s.notes),
            ]
        else:
            overlay = write_overlay(log, inference, out, config, progress, with_import=with_import)
            from dominfer.viz.recording_ids import recording_ids

            ids = recording_ids(log)
            lines = [
                f"{overlay.elements} scored elements, {overlay.candidates} search candidates, "
                f"{overlay.replays} validation plans replayed in simulation",
                *(f"note: {n}" for n in overlay.notes),
            ]
    typer.echo(
        f"wrote {out} (application id {ids.application_id}, recording id {ids.recording_id})"
    )
    for line in lines:
        typer.echo(f"  {line}")
    if spawn:
        open_viewer([out])
        typer.echo("  opened the Rerun viewer")
