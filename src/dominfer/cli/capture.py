"""``dominfer capture``: human demonstrations into dominfer logs, from video or a pose tracker."""

from __future__ import annotations

from pathlib import Path

import typer
from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

from dominfer.cli.output import print_warning, reports_errors

app = typer.Typer(
    help="Capture human demonstrations: 6D poses from ArUco video, or a pose tracker's output.",
    no_args_is_help=True,
)


@app.command("aruco")
@reports_errors
def aruco(
    source: Path = typer.Argument(..., help="A video file, or a folder of frames (PNG/JPEG)."),
    camera: Path = typer.Option(..., "--camera", "-c", help="camera.yaml: intrinsics K, D."),
    markers: Path = typer.Option(
        ..., "--markers", "-m", help="markers.yaml: the scene file with who wears which marker."
    ),
    out: Path = typer.Option(..., "--out", "-o", help="Output .mcap log."),
    images: bool = typer.Option(
        False, "--images", help="Also write the frames (JPEG) on /camera/image."
    ),
    fps: float | None = typer.Option(
        None, "--fps", help="Frame rate: overrides the video's, or times a folder's frames."
    ),
    depth: Path | None = typer.Option(
        None, "--depth", help="Folder of depth PNGs (mm) named like the frames: ICP refinement."
    ),
) -> None:
    """Find the objects' ArUco markers in every frame and write their 6D poses as a log.

    The camera's pose in the world comes from the world markers of markers.yaml (or from
    camera_in_world in camera.yaml). Frames where an object is not seen carry no pose of it.
    """
    from dominfer.ingest.capture.aruco import capture_aruco
    from dominfer.ingest.capture.camera import load_camera
    from dominfer.ingest.capture.frames import FrameSource
    from dominfer.ingest.capture.markers import load_markers

    cam = load_camera(camera)
    layout = load_markers(markers)
    frames = FrameSource(source, fps)
    console = Console(stderr=True)
    with Progress(
        TextColumn("[bold]{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TimeElapsedColumn(),
        console=console,
        transient=True,
    ) as progress:
        bar = progress.add_task(f"capturing {source.name}", total=len(frames) or None)
        summary = capture_aruco(
            frames,
            cam,
            layout,
            out,
            images=images,
            depth=depth,
            progress=lambda done, _total: progress.update(bar, completed=done),
        )
    seen = ", ".join(f"{name} {count}" for name, count in sorted(summary.seen.items()))
    typer.echo(
        f"{summary.path}: {summary.frames} frames; frames with a pose: {seen}; camera from "
        f"{summary.camera_source}" + (f"; {summary.images} images" if summary.images else "")
    )
    for warning in summary.warnings:
        print_warning(warning)


@app.command("poses")
@reports_errors
def poses(
    source: Path = typer.Argument(
        ...,
        help="FoundationPose output folder (ob_in_cam/<object>/ or one run per object, "
        "<object>/ob_in_cam/ with <object>/mesh.obj; cam_K.txt, cam_in_world.txt), "
        "or a folder with poses.csv / poses.json, or that file.",
    ),
    out: Path = typer.Option(..., "--out", "-o", help="Output .mcap log."),
    scene: Path | None = typer.Option(
        None, "--scene", help="Scene file (objects, sizes, fixture poses); default DIR/scene.yaml."
    ),
    fps: float | None = typer.Option(
        None, "--fps", help="Frame names are frame numbers at this rate (else nanoseconds)."
    ),
    object_name: str | None = typer.Option(
        None, "--object", help="The object of a single-object ob_in_cam/ folder."
    ),
) -> None:
    """Bring in the poses a tracker already produced, as a dominfer log."""
    from dominfer.errors import IngestError
    from dominfer.ingest.capture.tracker import import_poses, run_meshes
    from dominfer.ingest.scene.scene_file import read_scene

    scene_file = scene
    if scene_file is None:
        folder = source if source.is_dir() else source.parent
        scene_file = folder / "scene.yaml"
        if not scene_file.is_file():
            raise IngestError(
                f"{scene_file}: no scene file: list the objects (name, type, size) in "
                "scene.yaml beside the poses, or pass --scene"
            )
    layout = read_scene(scene_file, meshes=run_meshes(source))  # FoundationPose's per-run meshes
    summary = import_poses(source, out, layout, fps=fps, object_name=object_name)
    counts = ", ".join(f"{name} {n}" for name, n in sorted(summary.samples.items()))
    typer.echo(f"{summary.path}: {summary.layout}, {summary.frames} frames; samples: {counts}")
