"""The renderer: ArUco-textured boxes where the log says they are, with matching intrinsics."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest

from dominfer.errors import IngestError
from dominfer.ingest.capture import load_camera, load_markers
from dominfer.rollout.demonstrator import DemoConfig, DemoResult, record_demo
from dominfer.rollout.render import (
    RenderCamera,
    RenderConfig,
    RenderedDemo,
    _matrix,
    render_demo,
)


@pytest.fixture(scope="module")
def rendered(tmp_path_factory: pytest.TempPathFactory) -> tuple[DemoResult, RenderedDemo]:
    folder = tmp_path_factory.mktemp("render")
    demo = record_demo("stacking", 2, 2, folder / "sim.mcap", DemoConfig(rate_hz=10))
    return demo, render_demo(demo.path, folder / "out", every=8)


def test_files_and_ground_truth(rendered: tuple[DemoResult, RenderedDemo]) -> None:
    demo, r = rendered
    assert len(r.frames) == len(r.times_ns) == len(r.poses) == len(r.visible) >= 4
    assert r.times_ns[1] - r.times_ns[0] == 800_000_000  # every 8th sample of a 10 Hz log
    assert r.timestamps.read_text().split() == [str(t) for t in r.times_ns]
    image = cv2.imread(str(r.frames[0]))
    assert image.shape == (480, 640, 3)
    assert {m.owner for m in r.markers} == {"world", "block0", "block1"}
    # the camera files load with dominfer's own readers
    camera, layout = load_camera(r.camera_file), load_markers(r.markers_file)
    assert np.allclose(camera.matrix, r.camera.intrinsics())
    assert layout.scene_info().names == tuple(o.name for o in demo.problem.objects)


def test_markers_are_detected_where_the_intrinsics_project_them(
    rendered: tuple[DemoResult, RenderedDemo],
) -> None:
    _, r = rendered
    detector = cv2.aruco.ArucoDetector(
        cv2.aruco.getPredefinedDictionary(cv2.aruco.DICT_4X4_50), cv2.aruco.DetectorParameters()
    )
    errors = []
    for frame, path in enumerate(r.frames):
        corners, ids, _ = detector.detectMarkers(cv2.imread(str(path)))
        assert ids is not None
        found = dict(zip(ids.reshape(-1).tolist(), corners, strict=True))
        tops = {m.id for m in r.markers if m.face == "top" and m.owner != "world"}
        # every visible top marker is found (the world ones too)
        assert (r.visible[frame] & tops) - set(found) == set()
        for m in r.markers:
            if m.id not in found:
                continue
            owner = np.eye(4) if m.owner == "world" else _matrix(r.poses[frame][m.owner])
            t = owner @ _matrix(m.pose)
            h = m.size / 2
            local = np.array([[-h, h, 0], [h, h, 0], [h, -h, 0], [-h, -h, 0]])
            projected = r.camera.project(local @ t[:3, :3].T + t[:3, 3])
            errors.append(np.abs(found[m.id].reshape(4, 2) - projected).max())
    assert len(errors) > 20
    assert np.median(errors) < 1.0 and max(errors) < 2.5  # pixels: same corner order, same K


def test_hidden_markers_are_not_visible(rendered: tuple[DemoResult, RenderedDemo]) -> None:
    """Once block0 stands on block1, block1's top marker is covered."""
    demo, r = rendered
    top = {m.owner: m.id for m in r.markers if m.face == "top"}
    assert top["block1"] in r.visible[0]
    lower = demo.transitions[-1].action.objects[1]
    assert top[lower] not in r.visible[-1]


def test_camera_fit_and_bad_settings() -> None:
    camera = RenderCamera()
    points = np.array([[0.5, -0.1, 0.0], [0.7, 0.1, 0.1]])
    fitted = camera.looking_at(points)
    uv = fitted.project(points)
    assert np.all(uv >= 23) and np.all(uv[:, 0] <= 640 - 23) and np.all(uv[:, 1] <= 480 - 23)
    closer = fitted.looking_at(points, margin_px=100)
    assert np.linalg.norm(np.subtract(closer.eye, closer.target)) > np.linalg.norm(
        np.subtract(fitted.eye, fitted.target)
    )
    with pytest.raises(IngestError, match="fov_y_deg"):
        RenderCamera(fov_y_deg=0.5)
    with pytest.raises(IngestError, match="unknown face"):
        RenderConfig(faces=("top", "inside"))


def test_a_log_without_poses_is_an_error(tmp_path: Path) -> None:
    with pytest.raises(IngestError, match="no such log"):
        render_demo(tmp_path / "none.mcap", tmp_path / "out")
