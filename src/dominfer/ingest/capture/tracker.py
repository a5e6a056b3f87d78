"""Tracker import: poses another tool already produced, into a dominfer log.

Two kinds of input in a folder ``DIR`` are read:

- **FoundationPose output**, in either layout it is run in:

  - one run for all objects: ``DIR/ob_in_cam/<object>/<frame>.txt`` (FoundationPose's own
    single-object ``DIR/ob_in_cam/<frame>.txt`` is read with ``object=NAME``);
  - one run per object: ``DIR/<object>/ob_in_cam/<frame>.txt``, with the object's mesh beside
    its run (``DIR/<object>/mesh.obj``, ``.ply`` or ``.stl``, or the one mesh in
    ``DIR/<object>/mesh/``), which :func:`run_meshes` finds and the scene file takes as that
    object's mesh when it names none (:func:`~dominfer.ingest.scene.scene_file.read_scene`'s
    ``meshes``).

  Each ``<frame>.txt`` holds the 4×4 object-in-camera matrix of one object in one frame, as
  FoundationPose writes it with ``np.savetxt``; ``cam_K.txt`` the 3×3 intrinsics and
  ``cam_in_world.txt`` the 4×4 camera-in-world matrix, in ``DIR`` or in each run's folder (one
  camera: they must agree). Frame names are integers: nanosecond timestamps (as the frames of
  FoundationPose's demo data are named), or frame numbers when ``fps`` is given. A frame where
  the tracker lost an object simply has no file for it. FoundationPose poses the mesh's frame;
  where the mesh's origin is not its box centre, the pose is moved to the box centre (the
  scene entry's ``box_offset``), which is what the classifiers take an object's pose to be.
  The same holds for the frames of a pose table and the scene's fixed poses, where the scene
  file's ``origin`` puts an object's frame elsewhere on its box (its base, a face).
- **Pose tables**: ``DIR/poses.csv`` or ``DIR/poses.json`` (or the file itself) with columns
  ``t`` (seconds) or ``t_ns`` (integer nanoseconds), ``object``, ``x, y, z, qx, qy, qz, qw``,
  poses in the world frame. JSON is a list of such records.

The scene (types and sizes of the objects, fixture poses) comes from a scene file
(:mod:`dominfer.ingest.scene.scene_file`), by default ``DIR/scene.yaml``.
"""

from __future__ import annotations

import csv
import json
import math
from collections import defaultdict
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from dominfer.errors import IngestError
from dominfer.ingest.capture.rigid import matrix_to_pose, pose_to_matrix
from dominfer.ingest.capture.writer import CAMERA_FRAME, CaptureWriter
from dominfer.ingest.scene.scene_file import SceneFile
from dominfer.log_format import WORLD_FRAME
from dominfer.logic.geometry import Pose

COLUMNS = ("object", "x", "y", "z", "qx", "qy", "qz", "qw")
_MIN_TIMESTAMP_NS = 10**9  # frame names below this are frame numbers, not timestamps


@dataclass(frozen=True)
class ImportSummary:
    """What a tracker import read and wrote: the layout found, frames and samples per object."""

    path: Path
    layout: str  # "foundationpose" or "table"
    frames: int
    samples: dict[str, int]


def read_matrix(path: Path, shape: tuple[int, int]) -> NDArray[np.float64]:
    """The matrix in a whitespace-separated text file (``np.savetxt``), IngestError if not one."""
    try:
        values = np.loadtxt(path, dtype=np.float64, ndmin=2)
    except (ValueError, OSError) as exc:
        raise IngestError(f"{path}: not a matrix of numbers ({exc})") from None
    if values.shape != shape or not np.all(np.isfinite(values)):
        raise IngestError(
            f"{path}: expected a {shape[0]}×{shape[1]} matrix of finite numbers, got shape "
            f"{values.shape}"
        )
    return values


def _rigid(matrix: NDArray[np.float64], path: Path) -> Pose:
    r = matrix[:3, :3]
    if not np.allclose(matrix[3], [0, 0, 0, 1], atol=1e-6) or not np.allclose(
        r @ r.T, np.eye(3), atol=1e-3
    ):
        raise IngestError(f"{path}: not a rigid transform (rotation and translation)")
    return matrix_to_pose(matrix)


def _frame_time(stem: str, fps: float | None, path: Path) -> int:
    try:
        number = int(stem)
    except ValueError:
        raise IngestError(f"{path}: frame name {stem!r} is not an integer") from None
    if fps is not None:
        return round(number * 1e9 / fps)
    if number < _MIN_TIMESTAMP_NS:
        raise IngestError(
            f"{path}: frame name {stem!r} looks like a frame number, not a timestamp in "
            "nanoseconds; give the frame rate (fps / --fps)"
        )
    return number


MESH_NAMES = ("mesh.obj", "mesh.ply", "mesh.stl")
"""The file names of an object's mesh beside its FoundationPose run."""


@dataclass(frozen=True)
class FoundationPoseRun:
    """What a FoundationPose folder holds: per frame time, object → pose in the camera; the
    camera in the world; the intrinsics K; and the mesh of each run that brought one."""

    frames: dict[int, dict[str, Pose]]
    camera: Pose
    intrinsics: NDArray[np.float64]
    meshes: dict[str, Path]


def is_foundationpose(folder: Path) -> bool:
    """Whether ``folder`` holds FoundationPose output in either layout."""
    return (folder / "ob_in_cam").is_dir() or bool(_runs(folder))


def _runs(folder: Path) -> list[Path]:
    """The per-object run folders ``DIR/<object>/`` that hold an ``ob_in_cam/``."""
    if not folder.is_dir():
        return []
    return sorted(p for p in folder.iterdir() if p.is_dir() and (p / "ob_in_cam").is_dir())


def run_meshes(folder: str | Path) -> dict[str, Path]:
    """The mesh of each per-object run in ``folder`` that has one (object → mesh file)."""
    out: dict[str, Path] = {}
    for run in _runs(Path(folder)):
        beside = [run / n for n in MESH_NAMES if (run / n).is_file()]
        inside = sorted(
            p for p in (run / "mesh").glob("*") if p.suffix.lower() in (".obj", ".ply", ".stl")
        )
        if beside:
            out[run.name] = beside[0]
        elif len(inside) == 1:
            out[run.name] = inside[0]
    return out


def _one_matrix(folder: Path, runs: list[Path], name: str, shape: tuple[int, int]) -> Path:
    """The file ``name`` in ``folder`` or, the same in every run that has it, in the runs."""
    if (folder / name).is_file():
        return folder / name
    found = [run / name for run in runs if (run / name).is_file()]
    if not found:
        return folder / name
    first = read_matrix(found[0], shape)
    for other in found[1:]:
        if not np.allclose(read_matrix(other, shape), first, atol=1e-6):
            raise IngestError(
                f"{other}: differs from {found[0]}; the runs of one recording share one camera "
                f"(put one {name} in {folder})"
            )
    return found[0]


def read_foundationpose(
    folder: Path, fps: float | None = None, object_name: str | None = None
) -> FoundationPoseRun:
    """The FoundationPose output in ``folder``, in either layout (see the module docstring)."""
    runs = _runs(folder)
    k_file = _one_matrix(folder, runs, "cam_K.txt", (3, 3))
    if not k_file.is_file():
        raise IngestError(f"{folder}: no cam_K.txt (the 3×3 camera intrinsics)")
    k = read_matrix(k_file, (3, 3))
    world_file = _one_matrix(folder, runs, "cam_in_world.txt", (4, 4))
    if not world_file.is_file():
        raise IngestError(
            f"{folder}: no cam_in_world.txt: the 4×4 pose of the camera in the world frame is "
            "needed to put the objects in the world (measure it, or capture a table marker)"
        )
    camera = _rigid(read_matrix(world_file, (4, 4)), world_file)
    per_object: dict[str, list[Path]] = {}
    root = folder / "ob_in_cam"
    if root.is_dir():
        loose = sorted(root.glob("*.txt"))
        if loose:
            if object_name is None:
                raise IngestError(
                    f"{root}: the matrices lie directly in ob_in_cam/ (one object): name the "
                    "object (object= / --object)"
                )
            per_object[object_name] = loose
        for sub in sorted(p for p in root.iterdir() if p.is_dir()):
            per_object[sub.name] = sorted(sub.glob("*.txt"))
    for run in runs:
        if run.name in per_object:
            raise IngestError(
                f"{run}: object {run.name!r} has poses both in {root} and in its own run; keep one"
            )
        per_object[run.name] = sorted((run / "ob_in_cam").glob("*.txt"))
    if not any(per_object.values()):
        raise IngestError(f"{folder}: no pose matrices (ob_in_cam/ holds no <frame>.txt files)")
    frames: dict[int, dict[str, Pose]] = defaultdict(dict)
    for name, files in per_object.items():
        for file in files:
            t = _frame_time(file.stem, fps, file)
            frames[t][name] = _rigid(read_matrix(file, (4, 4)), file)
    return FoundationPoseRun(dict(frames), camera, k, run_meshes(folder))


def read_table(path: Path) -> dict[int, dict[str, Pose]]:
    """Per time: object → world pose, from a CSV or JSON pose table."""
    rows: list[dict[str, object]]
    if path.suffix.lower() == ".json":
        try:
            data = json.loads(path.read_text(encoding="utf-8"))
        except (json.JSONDecodeError, UnicodeDecodeError) as exc:
            raise IngestError(f"{path}: not JSON ({exc})") from None
        if not isinstance(data, list) or not all(isinstance(r, dict) for r in data):
            raise IngestError(f"{path}: expected a JSON list of pose records")
        rows = data
    else:
        with path.open(newline="", encoding="utf-8") as stream:
            rows = list(csv.DictReader(stream))
    if not rows:
        raise IngestError(f"{path}: the pose table is empty")
    frames: dict[int, dict[str, Pose]] = defaultdict(dict)
    for number, row in enumerate(rows, 2 if path.suffix.lower() != ".json" else 0):
        where = f"{path}:{number}" if path.suffix.lower() != ".json" else f"{path} record {number}"
        missing = [c for c in COLUMNS if c not in row] + (
            [] if "t" in row or "t_ns" in row else ["t or t_ns"]
        )
        if missing:
            raise IngestError(f"{where}: missing column(s) {', '.join(missing)}")
        try:
            if "t_ns" in row and row["t_ns"] not in (None, ""):
                t = int(str(row["t_ns"]))
            else:
                seconds = float(str(row["t"]))
                if not math.isfinite(seconds):
                    raise ValueError(seconds)
                t = round(seconds * 1e9)
            values = [float(str(row[c])) for c in COLUMNS[1:]]
        except ValueError:
            raise IngestError(f"{where}: a time or pose value is not a number") from None
        if t < 0 or not all(math.isfinite(v) for v in values):
            raise IngestError(f"{where}: negative time or a pose value that is not finite")
        x, y, z, qx, qy, qz, qw = values
        norm = math.sqrt(qx * qx + qy * qy + qz * qz + qw * qw)
        if not 0.9 < norm < 1.1:
            raise IngestError(f"{where}: quaternion {values[3:]} is not a unit quaternion")
        frames[t][str(row["object"])] = ((x, y, z), (qx / norm, qy / norm, qz / norm, qw / norm))
    return dict(frames)


def import_poses(
    source: str | Path,
    out: str | Path,
    scene: SceneFile,
    *,
    fps: float | None = None,
    object_name: str | None = None,
) -> ImportSummary:
    """Write the tracker output at ``source`` (see the module docstring) as the log ``out``."""
    path = Path(source)
    if path.is_file():
        table: Path | None = path
    elif path.is_dir():
        table = next((path / n for n in ("poses.csv", "poses.json") if (path / n).is_file()), None)
    else:
        raise IngestError(f"{path}: no such folder or pose table")
    camera: Pose | None = None
    if table is not None:
        frames, kind, parent = _box_centres(read_table(table), scene), "table", WORLD_FRAME
    elif is_foundationpose(path):
        run = read_foundationpose(path, fps, object_name)
        frames, camera = _box_centres(run.frames, scene), run.camera
        kind, parent = "foundationpose", CAMERA_FRAME
    else:
        raise IngestError(
            f"{path}: neither a pose table (poses.csv, poses.json) nor FoundationPose output "
            "(ob_in_cam/, or <object>/ob_in_cam/ per object) is in the folder"
        )
    names = {n for poses in frames.values() for n in poses}
    known = set(scene.scene_info().names)
    unknown = sorted(names - known)
    if unknown:
        raise IngestError(
            f"{path}: poses of object(s) {', '.join(unknown)}, which the scene file "
            f"{scene.source} does not list (objects: {', '.join(sorted(known))})"
        )
    counts: dict[str, int] = defaultdict(int)
    times = sorted(frames)
    info = scene.scene_info({"capture": kind, "source": str(path)})
    with CaptureWriter(out, info, metadata={"method": kind, "source": str(path)}) as writer:
        for t in times:
            writer.write_poses(t, frames[t], parent=parent)
            for name in frames[t]:
                counts[name] += 1
        if camera is not None:
            writer.write_static_transform(times[0], CAMERA_FRAME, camera)
        for obj in scene.objects:
            if obj.pose is not None and obj.name not in names:
                fixed = _box_centres({0: {obj.name: obj.pose}}, scene)[0][obj.name]
                writer.write_static_transform(times[0], obj.name, fixed)
    return ImportSummary(Path(out), kind, len(times), dict(counts))


def _box_centres(
    frames: dict[int, dict[str, Pose]], scene: SceneFile
) -> dict[int, dict[str, Pose]]:
    """Poses of the objects' own frames moved to their box centres, for each object whose frame
    is not its box centre (a scene file's ``origin``, or a mesh whose origin is elsewhere)."""
    offsets = {o.name: o.box_offset for o in scene.objects if any(o.box_offset)}
    if not offsets:
        return frames
    shift = {}
    for name, offset in offsets.items():
        t = np.eye(4)
        t[:3, 3] = offset
        shift[name] = t
    return {
        t: {
            name: matrix_to_pose(pose_to_matrix(pose) @ shift[name]) if name in shift else pose
            for name, pose in poses.items()
        }
        for t, poses in frames.items()
    }
