"""Tracker import: poses another tool already produced, into a dominfer log.

Two layouts of a folder ``DIR`` are read:

- **FoundationPose output**: ``DIR/ob_in_cam/<object>/<frame>.txt`` holds the 4×4
  object-in-camera matrix of one object in one frame, as FoundationPose writes it with
  ``np.savetxt`` (a folder per object; FoundationPose's own single-object ``ob_in_cam/<frame>.txt``
  is read with ``object=NAME``), ``DIR/cam_K.txt`` the 3×3 intrinsics and ``DIR/cam_in_world.txt``
  the 4×4 camera-in-world matrix. Frame names are integers: nanosecond timestamps (as the
  frames of FoundationPose's demo data are named), or frame numbers when ``fps`` is given.
- **Pose tables**: ``DIR/poses.csv`` or ``DIR/poses.json`` (or the file itself) with columns
  ``t`` (seconds) or ``t_ns`` (integer nanoseconds), ``object``, ``x, y, z, qx, qy, qz, qw``,
  poses in the world frame. JSON is a list of such records.

The scene (types and sizes of the objects) comes from a markers.yaml-style file, by default
``DIR/scene.yaml``, whose objects need no markers (fixtures need their ``pose``).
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
from dominfer.ingest.capture.rigid import matrix_to_pose
from dominfer.ingest.capture.writer import CAMERA_FRAME, CaptureWriter
from dominfer.ingest.scene_file import SceneFile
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


def read_foundationpose(
    folder: Path, fps: float | None = None, object_name: str | None = None
) -> tuple[dict[int, dict[str, Pose]], Pose, NDArray[np.float64]]:
    """Per frame time: object → pose in the camera; the camera in the world; K."""
    root = folder / "ob_in_cam"
    k = read_matrix(folder / "cam_K.txt", (3, 3)) if (folder / "cam_K.txt").is_file() else None
    if k is None:
        raise IngestError(f"{folder}: no cam_K.txt (the 3×3 camera intrinsics)")
    world_file = folder / "cam_in_world.txt"
    if not world_file.is_file():
        raise IngestError(
            f"{folder}: no cam_in_world.txt: the 4×4 pose of the camera in the world frame is "
            "needed to put the objects in the world (measure it, or capture a table marker)"
        )
    camera = _rigid(read_matrix(world_file, (4, 4)), world_file)
    per_object: dict[str, list[Path]] = {}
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
    if not any(per_object.values()):
        raise IngestError(f"{root}: no pose matrices (<frame>.txt files)")
    frames: dict[int, dict[str, Pose]] = defaultdict(dict)
    for name, files in per_object.items():
        for file in files:
            t = _frame_time(file.stem, fps, file)
            frames[t][name] = _rigid(read_matrix(file, (4, 4)), file)
    return dict(frames), camera, k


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
        frames, kind, parent = read_table(table), "table", WORLD_FRAME
    elif (path / "ob_in_cam").is_dir():
        frames, camera, _ = read_foundationpose(path, fps, object_name)
        kind, parent = "foundationpose", CAMERA_FRAME
    else:
        raise IngestError(
            f"{path}: neither a pose table (poses.csv, poses.json) nor FoundationPose output "
            "(ob_in_cam/) is in the folder"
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
                writer.write_static_transform(times[0], obj.name, obj.pose)
    return ImportSummary(Path(out), kind, len(times), dict(counts))
