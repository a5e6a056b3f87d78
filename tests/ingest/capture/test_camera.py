"""camera.yaml: OpenCV, ROS and JSON layouts, and clear errors for files without intrinsics."""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import numpy as np
import pytest

from dominfer.errors import IngestError
from dominfer.ingest.capture import Camera, load_camera

K = [[600.0, 0.0, 320.0], [0.0, 610.0, 240.0], [0.0, 0.0, 1.0]]


def test_ros_style_camera_file_with_pose(tmp_path: Path) -> None:
    path = tmp_path / "camera.yaml"
    path.write_text(
        "# a comment\n"
        "image_width: 640\nimage_height: 480\n"
        "camera_name: test\n"
        "camera_matrix:\n  rows: 3\n  cols: 3\n  data: [600, 0, 320, 0, 610, 240, 0, 0, 1]\n"
        "distortion_coefficients: {rows: 1, cols: 5, data: [0.1, -0.05, 0, 0, 0.01]}\n"
        "camera_in_world:\n  position: [1, 2, 3]\n  rpy_deg: [180, 0, 90]\n"
    )
    camera = load_camera(path)
    assert np.array_equal(camera.matrix, np.array(K))
    assert camera.distortion.tolist() == [0.1, -0.05, 0.0, 0.0, 0.01]
    assert (camera.width, camera.height) == (640, 480)
    assert camera.in_world is not None
    position, quaternion = camera.in_world
    assert position == (1.0, 2.0, 3.0)
    assert np.allclose(np.abs(quaternion), [np.sqrt(0.5), np.sqrt(0.5), 0, 0], atol=1e-9)


def test_opencv_calibration_file_is_read(tmp_path: Path) -> None:
    """What cv2.FileStorage writes after cv2.calibrateCamera (!!opencv-matrix nodes)."""
    path = tmp_path / "calib.yml"
    fs = cv2.FileStorage(str(path), cv2.FILE_STORAGE_WRITE)
    fs.write("image_width", 640)
    fs.write("image_height", 480)
    fs.write("camera_matrix", np.array(K))
    fs.write("distortion_coefficients", np.array([[0.01, 0.02, 0.0, 0.0, 0.0]]))
    fs.release()
    camera = load_camera(path)
    assert np.array_equal(camera.matrix, np.array(K))
    assert np.allclose(camera.distortion, [0.01, 0.02, 0, 0, 0])


def test_json_and_round_trip(tmp_path: Path) -> None:
    path = tmp_path / "camera.json"
    path.write_text(json.dumps({"K": [v for row in K for v in row], "D": [0, 0, 0, 0]}))
    camera = load_camera(path)
    assert camera.matrix[1, 1] == 610.0 and camera.width == 0
    placed = Camera(camera.matrix, np.zeros(5), 640, 480, ((0.1, 0.2, 0.3), (0, 0, 0, 1)))
    again = tmp_path / "again.yaml"
    again.write_text(placed.to_yaml())
    assert load_camera(again) == placed


def test_a_file_without_intrinsics_says_so(tmp_path: Path) -> None:
    path = tmp_path / "camera.yaml"
    path.write_text("image_width: 640\nimage_height: 480\ndistortion_coefficients: [0, 0, 0, 0]\n")
    with pytest.raises(IngestError, match=r"camera\.yaml: the camera file has no intrinsics"):
        load_camera(path)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("camera_matrix: [1, 2, 3]\n", "must be 9 numbers"),
        ("camera_matrix: [0, 0, 320, 0, 600, 240, 0, 0, 1]\n", "not an intrinsic matrix"),
        (
            "camera_matrix: [600, 0, 320, 0, 600, 240, 0, 0, 1]\ndistortion: [1, 2, 3]\n",
            "distortion must be",
        ),
        ("camera_matrix: [600, 0, 320, 0, 600, 240, 0, 0, 1]\nimage_widht: 640\n", "unknown key"),
        ("camera_matrix: [600, 0, 320\n", "does not parse"),
    ],
)
def test_malformed_camera_files(tmp_path: Path, text: str, message: str) -> None:
    path = tmp_path / "camera.yaml"
    path.write_text(text)
    with pytest.raises(IngestError, match=message):
        load_camera(path)


def test_missing_and_wrong_kind_of_file(tmp_path: Path) -> None:
    with pytest.raises(IngestError, match="not found"):
        load_camera(tmp_path / "nope.yaml")
    (tmp_path / "camera.txt").write_text("K")
    with pytest.raises(IngestError, match="must be YAML or JSON"):
        load_camera(tmp_path / "camera.txt")
