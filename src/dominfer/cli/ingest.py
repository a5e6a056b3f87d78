"""``dominfer ingest``: MCAP logs into pose tables, atom intervals and logical trajectories."""

from __future__ import annotations

import json
from pathlib import Path
from typing import TYPE_CHECKING

import typer
from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

from dominfer.errors import DominferError

if TYPE_CHECKING:
    from dominfer.log_format import SceneInfo


def _scene_override(path: Path | None) -> SceneInfo | None:
    if path is None:
        return None
    from dominfer.log_format import SceneInfo, SceneObject

    try:
        data = json.loads(path.read_text(encoding="utf-8"))
        objects = tuple(SceneObject.from_dict(o, str(path)) for o in data["objects"])
        return SceneInfo(objects, task=data.get("task"), seed=data.get("seed"))
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise typer.BadParameter(
            f"{path}: not a scene file ({exc})", param_hint="--scene"
        ) from None


def ingest(
    logs: list[Path] = typer.Argument(..., help="MCAP logs, or folders of them.", exists=True),
    out: Path | None = typer.Option(
        None, "--out", "-o", help="Output folder (one subfolder per log for several logs)."
    ),
    print_only: bool = typer.Option(
        False, "--print", help="Print the logical trajectory; write nothing."
    ),
    rate: float = typer.Option(30.0, "--rate", help="Clock of the predicate series, Hz."),
    min_duration: float = typer.Option(
        0.1, "--min-duration", help="Changes shorter than this (s) are tracker flicker."
    ),
    ignore_labels: bool = typer.Option(
        False, "--ignore-labels", help="Segment from the data even where labels exist."
    ),
    scene: Path | None = typer.Option(
        None, "--scene", help="Scene JSON for logs without dominfer.scene metadata."
    ),
) -> None:
    """Read logs, evaluate every predicate over time, extract the logical trajectories.

    For each log it writes poses.parquet, atoms.parquet (atom intervals) and trajectory.json, and
    prints a summary. A bad log is reported and skipped; the exit code is then 1.
    """
    from dominfer.ingest.mcap_reader import ReaderConfig
    from dominfer.ingest.pipeline import IngestConfig, write_outputs
    from dominfer.ingest.pipeline import ingest as run
    from dominfer.ingest.series import SeriesConfig

    if out is None and not print_only:
        raise typer.BadParameter("give --out DIR, or --print to write nothing", param_hint="--out")
    files: list[Path] = []
    for path in logs:
        files.extend(sorted(path.rglob("*.mcap")) if path.is_dir() else [path])
    if not files:
        raise typer.BadParameter("no .mcap files found", param_hint="LOGS")
    try:
        config = IngestConfig(
            reader=ReaderConfig(scene=_scene_override(scene)),
            series=SeriesConfig(rate_hz=rate, min_duration_s=min_duration),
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
        for path in files:
            try:
                result = run(path, config)
            except DominferError as exc:
                failed += 1
                console.print(f"[red]error: {exc}")
                progress.advance(bar)
                continue
            if print_only:
                typer.echo(result.trajectory.to_text(), nl=False)
            else:
                target = out or Path()
                folder = target / path.stem if several else target
                written = write_outputs(result, folder)
                typer.echo(result.summary())
                typer.echo(f"  wrote {', '.join(str(p) for p in written)}")
            progress.advance(bar)
    if failed:
        typer.secho(f"{failed} of {len(files)} logs failed", fg=typer.colors.RED, err=True)
        raise typer.Exit(1)
