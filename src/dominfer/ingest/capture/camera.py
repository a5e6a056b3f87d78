"""The camera of a capture: intrinsics, lens distortion and, if known, its pose in the world.

camera.yaml (or .json) holds, in OpenCV's or ROS's calibration layout::

    image_width: 640
    image_height: 480
    camera_matrix: {rows: 3, cols: 3, data: [fx, 0, cx, 0, fy, cy, 0, 0, 1]}
    distortion_coefficients: [k1, k2, p1, p2, k3]     # optional, default none
    camera_in_world:                                   # optional: else found from the
      position: [x, y, z]                              # world markers of markers.yaml
      quaternion: [qx, qy, qz, qw]

``camera_matrix`` may also be a list of 9 numbers, 3 rows of 3, or an ``!!opencv-matrix`` node
(as OpenCV's calibration sample writes it); ``K`` and ``distortion``/``dist_coeffs``/``D`` are
accepted as other names. The camera frame is OpenCV's: x right, y down, z forward.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from dominfer.errors import IngestError
from dominfer.ingest.scene.config_files import check_keys, expect_numbers, read_config, read_pose
from dominfer.log_format import as_pose
from dominfer.logic.geometry import Pose

_MATRIX_KEYS = ("camera_matrix", "K")
_DISTORTION_KEYS = ("distortion_coefficients", "distortion", "dist_coeffs", "D")
_KNOWN = {
    *_MATRIX_KEYS,
    *_DISTORTION_KEYS,
    "image_width",
    "image_height",
    "camera_in_world",
    "camera_name",
    "distortion_model",
    "rectification_matrix",
    "projection_matrix",
    "calibration_time",
    "avg_reprojection_error",
}


@dataclass(frozen=True)
class Camera:
    """A pinhole camera with lens distortion, as OpenCV models it.

    ``matrix`` is the 3×3 intrinsic matrix K; ``distortion`` the OpenCV coefficients
    (k1, k2, p1, p2[, k3, …]); ``width``/``height`` the image size in pixels (0 if unknown);
    ``in_world`` the camera's pose in the world frame, or None to find it from world markers.
    """

    matrix: NDArray[np.float64]
    distortion: NDArray[np.float64] = field(default_factory=lambda: np.zeros(5))
    width: int = 0
    height: int = 0
    in_world: Pose | None = None

    def __post_init__(self) -> None:
        k = np.asarray(self.matrix, dtype=np.float64)
        if k.shape != (3, 3) or not np.all(np.isfinite(k)):
            raise IngestError(f"camera matrix must be 3×3 finite numbers, got {self.matrix!r}")
        fx, fy = k[0, 0], k[1, 1]
        if fx <= 0 or fy <= 0 or k[2, 2] != 1.0 or np.any(k[1:, 0] != 0) or k[2, 1] != 0:
            raise IngestError(
                f"camera matrix {k.tolist()} is not an intrinsic matrix "
                "[[fx, s, cx], [0, fy, cy], [0, 0, 1]] with fx, fy > 0"
            )
        d = np.asarray(self.distortion, dtype=np.float64).reshape(-1)
        if d.size not in (0, 4, 5, 8, 12, 14) or not np.all(np.isfinite(d)):
            raise IngestError(
                f"distortion must be 4, 5, 8, 12 or 14 finite OpenCV coefficients, got {d.tolist()}"
            )
        if self.width < 0 or self.height < 0:
            raise IngestError(f"image size must not be negative, got {self.width}×{self.height}")
        object.__setattr__(self, "matrix", k)
        object.__setattr__(self, "distortion", d if d.size else np.zeros(5))
        if self.in_world is not None:
            object.__setattr__(self, "in_world", as_pose(self.in_world, "camera_in_world"))

    def __hash__(self) -> int:
        return hash((self.matrix.tobytes(), self.distortion.tobytes(), self.width, self.height))

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Camera):
            return NotImplemented
        return (
            np.array_equal(self.matrix, other.matrix)
            and np.array_equal(self.distortion, other.distortion)
            and (self.width, self.height, self.in_world)
            == (other.width, other.height, other.in_world)
        )

    def to_dict(self) -> dict[str, Any]:
        """The camera as camera.yaml's keys (what :func:`load_camera` reads back)."""
        data: dict[str, Any] = {
            "image_width": self.width,
            "image_height": self.height,
            "camera_matrix": {"rows": 3, "cols": 3, "data": self.matrix.reshape(-1).tolist()},
            "distortion_coefficients": self.distortion.tolist(),
        }
        if self.in_world is not None:
            data["camera_in_world"] = {
                "position": list(self.in_world[0]),
                "quaternion": list(self.in_world[1]),
            }
        return data

    def to_yaml(self) -> str:
        """The camera as the text of a camera.yaml file."""
        lines = []
        for key, value in self.to_dict().items():
            if isinstance(value, dict):
                lines.append(f"{key}:")
                lines.extend(f"  {k}: {_flow(v)}" for k, v in value.items())
            else:
                lines.append(f"{key}: {_flow(value)}")
        return "\n".join(lines) + "\n"


def _flow(value: object) -> str:
    if isinstance(value, list):
        return "[" + ", ".join(repr(float(v)) for v in value) + "]"
    return str(value)


def load_camera(path: str | Path) -> Camera:
    """The camera described by the YAML or JSON file at ``path`` (see the module docstring).

    IngestError naming the file for a file without intrinsics, or with malformed ones.
    """
    source = Path(path)
    data = read_config(source, "camera file")
    where = str(source)
    check_keys(data, _KNOWN, where)
    key = next((k for k in _MATRIX_KEYS if k in data), None)
    if key is None:
        raise IngestError(
            f"{source}: the camera file has no intrinsics: it needs a 'camera_matrix' "
            "(3×3 K = [fx, 0, cx, 0, fy, cy, 0, 0, 1]); calibrate the camera with OpenCV "
            "(cv2.calibrateCamera) or take K from its driver's camera_info"
        )
    matrix = np.array(_matrix_data(data[key], 9, f"{where}: {key}")).reshape(3, 3)
    dkey = next((k for k in _DISTORTION_KEYS if k in data), None)
    distortion = (
        np.zeros(5)
        if dkey is None
        else np.array(_matrix_data(data[dkey], None, f"{where}: {dkey}"))
    )
    size = []
    for name in ("image_width", "image_height"):
        value = data.get(name, 0)
        if isinstance(value, bool) or not isinstance(value, int) or value < 0:
            raise IngestError(f"{where}: {name} must be a whole number of pixels, got {value!r}")
        size.append(value)
    in_world = None
    if "camera_in_world" in data:
        in_world = read_pose(data["camera_in_world"], f"{where}: camera_in_world")
    try:
        return Camera(matrix, distortion, size[0], size[1], in_world)
    except IngestError as exc:
        raise IngestError(f"{where}: {exc}") from None


def _matrix_data(value: object, n: int | None, where: str) -> list[float]:
    """A matrix given as a list, nested lists, or a ``{rows, cols, data}`` map."""
    if isinstance(value, dict):
        if "data" not in value:
            raise IngestError(f"{where} must be a list of numbers or a map with 'data'")
        value = value["data"]
    return expect_numbers(value, n, where)
