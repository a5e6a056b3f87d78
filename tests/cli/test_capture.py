"""``dominfer capture aruco|poses``: a rendered demo and a pose table into logs; clear failures."""

from __future__ import annotations

from pathlib import Path

import pytest
from typer.testing import CliRunner

from dominfer.cli.main import app
from dominfer.ingest import read_log
from tests.ingest.capture.conftest import Rendered, render_stacking

runner = CliRunner()


@pytest.fixture(scope="module")
def small(tmp_path_factory: pytest.TempPathFactory) -> Rendered:
    return render_stacking(tmp_path_factory.mktemp("cli"), every=10)


def test_capture_aruco_writes_a_log(small: Rendered, tmp_path: Path) -> None:
    r = small.render
    out = tmp_path / "demo.mcap"
    args = [
        "capture",
        "aruco",
        str(r.folder / "frames"),
        "--camera",
        str(r.camera_file),
        "--markers",
        str(r.markers_file),
        "--out",
        str(out),
        "--images",
    ]
    result = runner.invoke(app, args)
    assert result.exit_code == 0, result.output
    assert f"{len(r.frames)} frames" in result.output
    assert "camera from world markers" in result.output and "images" in result.output
    log = read_log(out)
    assert {"block0", "block1", "block2", "camera", "table"} <= set(log.frames)


def test_capture_aruco_bad_input_exits_1(small: Rendered, tmp_path: Path) -> None:
    r = small.render
    no_k = tmp_path / "camera.yaml"
    no_k.write_text("image_width: 640\nimage_height: 480\n")
    out = tmp_path / "demo.mcap"
    base = [
        "capture",
        "aruco",
        str(r.folder / "frames"),
        "--markers",
        str(r.markers_file),
        "--out",
        str(out),
    ]
    result = runner.invoke(app, [*base, "--camera", str(no_k)])
    assert result.exit_code == 1
    assert "error:" in result.output and "has no intrinsics" in result.output
    junk = tmp_path / "clip.mp4"
    junk.write_bytes(b"\x00" * 100)
    result = runner.invoke(
        app,
        [
            "capture",
            "aruco",
            str(junk),
            "--camera",
            str(r.camera_file),
            "--markers",
            str(r.markers_file),
            "--out",
            str(out),
        ],
    )
    assert result.exit_code == 1 and "not a video OpenCV can read" in result.output
    assert not out.exists()


def test_capture_poses_from_a_table(tmp_path: Path) -> None:
    (tmp_path / "scene.yaml").write_text(
        "objects:\n  - {name: mug, type: block, size: [0.08, 0.08, 0.1]}\n"
    )
    (tmp_path / "poses.csv").write_text(
        "t,object,x,y,z,qx,qy,qz,qw\n0.0,mug,0.5,0.1,0.05,0,0,0,1\n0.1,mug,0.5,0.1,0.06,0,0,0,1\n"
    )
    out = tmp_path / "demo.mcap"
    result = runner.invoke(app, ["capture", "poses", str(tmp_path), "--out", str(out)])
    assert result.exit_code == 0, result.output
    assert "table, 2 frames; samples: mug 2" in result.output
    assert read_log(out).poses.height == 2


def test_capture_poses_without_a_scene_exits_1(tmp_path: Path) -> None:
    (tmp_path / "poses.csv").write_text("t,object,x,y,z,qx,qy,qz,qw\n")
    result = runner.invoke(app, ["capture", "poses", str(tmp_path), "--out", str(tmp_path / "a")])
    assert result.exit_code == 1 and "no scene file" in result.output


def test_capture_poses_from_one_foundationpose_run_per_object(tmp_path: Path) -> None:
    """<object>/ob_in_cam/ per object, the mug's size from the quad-face mesh beside its run."""
    import numpy as np

    from tests.ingest.capture.test_tracker import QUAD_BOX

    (tmp_path / "scene.yaml").write_text(
        "objects:\n  - {name: mug, type: block}\n"
        "  - {name: box, type: block, size: [0.05, 0.05, 0.05]}\n"
    )
    for name in ("mug", "box"):
        (tmp_path / name / "ob_in_cam").mkdir(parents=True)
        for i in range(3):
            pose = np.eye(4)
            pose[:3, 3] = (0.1 * i, 0.0, 0.6)
            np.savetxt(tmp_path / name / "ob_in_cam" / f"{i:06d}.txt", pose)
    (tmp_path / "mug" / "mesh.obj").write_text(QUAD_BOX)
    np.savetxt(tmp_path / "cam_K.txt", np.eye(3))
    np.savetxt(tmp_path / "cam_in_world.txt", np.eye(4))
    out = tmp_path / "demo.mcap"
    args = ["capture", "poses", str(tmp_path), "--fps", "30", "--out", str(out)]
    result = runner.invoke(app, args)
    assert result.exit_code == 0, result.output
    assert "foundationpose, 3 frames; samples: box 3, mug 3" in result.output
    assert read_log(out).scene.object_named("mug").size == (0.08, 0.08, 0.1)
