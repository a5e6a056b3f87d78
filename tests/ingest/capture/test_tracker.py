"""Tracker import round trips: matrices and tables written from known poses come back the same."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import polars as pl
import pytest

from dominfer.errors import IngestError
from dominfer.ingest import read_log
from dominfer.ingest.capture import import_poses, load_markers
from dominfer.ingest.capture.rigid import (
    invert,
    matrix_to_pose,
    pose_to_matrix,
    rotation_angle_deg,
    rpy_to_quaternion,
)

SCENE = """\
objects:
  - {name: mug, type: block, size: [0.08, 0.08, 0.1]}
  - {name: box, type: block, size: [0.05, 0.05, 0.05]}
  - name: table
    type: table
    size: [0.9, 1.2, 0.05]
    fixture: true
    pose: {position: [0.6, 0.0, -0.025]}
"""
T0 = 1_700_000_000_000_000_000  # nanosecond timestamps, as FoundationPose's demo frames


def known_poses() -> dict[int, dict[str, np.ndarray]]:
    """World poses of two objects over 5 frames, turning and moving."""
    out: dict[int, dict[str, np.ndarray]] = {}
    for i in range(5):
        t = T0 + i * 33_333_333
        out[t] = {
            "mug": pose_to_matrix(((0.5 + 0.01 * i, 0.1, 0.05), rpy_to_quaternion(0, 0, 10 * i))),
            "box": pose_to_matrix(((0.4, -0.1, 0.025 + 0.02 * i), rpy_to_quaternion(5 * i, 0, 0))),
        }
    return out


WORLD_FROM_CAMERA = pose_to_matrix(((1.0, 0.0, 0.6), rpy_to_quaternion(-140, 0, 90)))


def write_scene(folder: Path) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "scene.yaml").write_text(SCENE)
    return folder


def check(log_path: Path, poses: dict[int, dict[str, np.ndarray]]) -> None:
    table = read_log(log_path).poses
    for t, objects in poses.items():
        for name, want in objects.items():
            row = table.filter((pl.col("frame") == name) & (pl.col("t_ns") == t)).row(0, named=True)
            got = pose_to_matrix(
                ((row["x"], row["y"], row["z"]), (row["qx"], row["qy"], row["qz"], row["qw"]))
            )
            assert np.allclose(got[:3, 3], want[:3, 3], atol=1e-9)
            assert rotation_angle_deg(got, want) < 1e-5


def test_foundationpose_matrices_round_trip(tmp_path: Path) -> None:
    folder = write_scene(tmp_path / "fp")
    poses = known_poses()
    camera_from_world = invert(WORLD_FROM_CAMERA)
    for t, objects in poses.items():
        for name, world_pose in objects.items():
            (folder / "ob_in_cam" / name).mkdir(parents=True, exist_ok=True)
            np.savetxt(folder / "ob_in_cam" / name / f"{t}.txt", camera_from_world @ world_pose)
    np.savetxt(folder / "cam_K.txt", np.array([[600.0, 0, 320], [0, 600.0, 240], [0, 0, 1]]))
    np.savetxt(folder / "cam_in_world.txt", WORLD_FROM_CAMERA)
    out = tmp_path / "fp.mcap"
    summary = import_poses(folder, out, load_markers(folder / "scene.yaml", require_markers=False))
    assert summary.layout == "foundationpose" and summary.frames == 5
    assert summary.samples == {"mug": 5, "box": 5}
    check(out, poses)
    assert "table" in read_log(out).frames  # the fixture's pose from the scene file


def test_single_object_foundationpose_folder_with_frame_numbers(tmp_path: Path) -> None:
    folder = write_scene(tmp_path / "fp")
    (folder / "ob_in_cam").mkdir()
    mug = pose_to_matrix(((0.5, 0.1, 0.05), rpy_to_quaternion(0, 0, 30)))
    for i in range(3):
        np.savetxt(folder / "ob_in_cam" / f"{i:06d}.txt", invert(WORLD_FROM_CAMERA) @ mug)
    np.savetxt(folder / "cam_K.txt", np.eye(3))
    np.savetxt(folder / "cam_in_world.txt", WORLD_FROM_CAMERA)
    scene = load_markers(folder / "scene.yaml", require_markers=False)
    with pytest.raises(IngestError, match="name the object"):
        import_poses(folder, tmp_path / "a.mcap", scene)
    with pytest.raises(IngestError, match="looks like a frame number"):
        import_poses(folder, tmp_path / "a.mcap", scene, object_name="mug")
    import_poses(folder, tmp_path / "a.mcap", scene, object_name="mug", fps=10)
    check(tmp_path / "a.mcap", {100_000_000 * i: {"mug": mug} for i in range(3)})


@pytest.mark.parametrize("kind", ["csv", "json"])
def test_pose_tables_round_trip(tmp_path: Path, kind: str) -> None:
    folder = write_scene(tmp_path / kind)
    poses = known_poses()
    rows = []
    for t, objects in poses.items():
        for name, matrix in objects.items():
            (x, y, z), (qx, qy, qz, qw) = matrix_to_pose(matrix)
            rows.append(
                {
                    "t_ns": t,
                    "object": name,
                    "x": x,
                    "y": y,
                    "z": z,
                    "qx": qx,
                    "qy": qy,
                    "qz": qz,
                    "qw": qw,
                }
            )
    if kind == "csv":
        with (folder / "poses.csv").open("w", newline="") as stream:
            writer = csv.DictWriter(stream, fieldnames=list(rows[0]))
            writer.writeheader()
            writer.writerows(
                {k: repr(v) if isinstance(v, float) else v for k, v in r.items()} for r in rows
            )
    else:
        (folder / "poses.json").write_text(json.dumps(rows))
    out = tmp_path / f"{kind}.mcap"
    summary = import_poses(folder, out, load_markers(folder / "scene.yaml", require_markers=False))
    assert summary.layout == "table" and summary.frames == 5
    check(out, poses)


def test_seconds_column_and_bad_tables(tmp_path: Path) -> None:
    folder = write_scene(tmp_path)
    scene = load_markers(folder / "scene.yaml", require_markers=False)
    table = folder / "poses.csv"
    table.write_text("t,object,x,y,z,qx,qy,qz,qw\n0.5,mug,0.5,0.1,0.05,0,0,0,1\n")
    import_poses(table, tmp_path / "a.mcap", scene)
    assert read_log(tmp_path / "a.mcap").poses.filter(pl.col("frame") == "mug")["t_ns"][0] == 5e8
    bad = {
        "t,object,x,y,z,qx,qy,qz,qw\n0.5,cat,0.5,0.1,0.05,0,0,0,1\n": "cat, which the scene",
        "t,object,x,y,z,qx,qy,qz\n0.5,mug,0.5,0.1,0.05,0,0,0\n": "missing column",
        "t,object,x,y,z,qx,qy,qz,qw\n0.5,mug,0.5,0.1,0.05,0,0,0,3\n": "not a unit quaternion",
        "t,object,x,y,z,qx,qy,qz,qw\nsoon,mug,0.5,0.1,0.05,0,0,0,1\n": r"poses\.csv:2: a time",
    }
    for text, message in bad.items():
        table.write_text(text)
        with pytest.raises(IngestError, match=message):
            import_poses(table, tmp_path / "b.mcap", scene)
    assert not (tmp_path / "b.mcap").exists()


def test_foundationpose_without_camera_in_world(tmp_path: Path) -> None:
    folder = write_scene(tmp_path)
    (folder / "ob_in_cam" / "mug").mkdir(parents=True)
    np.savetxt(folder / "ob_in_cam" / "mug" / f"{T0}.txt", np.eye(4))
    np.savetxt(folder / "cam_K.txt", np.eye(3))
    scene = load_markers(folder / "scene.yaml", require_markers=False)
    with pytest.raises(IngestError, match=r"no cam_in_world\.txt"):
        import_poses(folder, tmp_path / "a.mcap", scene)
    np.savetxt(folder / "cam_in_world.txt", np.ones((4, 4)))
    with pytest.raises(IngestError, match="not a rigid transform"):
        import_poses(folder, tmp_path / "a.mcap", scene)
    np.savetxt(folder / "cam_in_world.txt", np.ones((3, 3)))
    with pytest.raises(IngestError, match="expected a 4×4 matrix"):
        import_poses(folder, tmp_path / "a.mcap", scene)


QUAD_BOX = """\
# a box exported the way Blender does: quads, corner at the origin (not centred)
o Box
v 0 0 0
v 0.08 0 0
v 0.08 0.08 0
v 0 0.08 0
v 0 0 0.1
v 0.08 0 0.1
v 0.08 0.08 0.1
v 0 0.08 0.1
vt 0 0
vn 0 0 1
f 1/1/1 4/1/1 3/1/1 2/1/1
f 5/1/1 6/1/1 7/1/1 8/1/1
f 1/1/1 2/1/1 6/1/1 5/1/1
f 2/1/1 3/1/1 7/1/1 6/1/1
f 3/1/1 4/1/1 8/1/1 7/1/1
f 4/1/1 1/1/1 5/1/1 8/1/1
"""


def write_runs(folder: Path, poses: dict[int, dict[str, np.ndarray]]) -> None:
    """One FoundationPose run per object: <object>/ob_in_cam/<t>.txt, the camera in each run."""
    camera_from_world = invert(WORLD_FROM_CAMERA)
    for t, objects in poses.items():
        for name, world_pose in objects.items():
            (folder / name / "ob_in_cam").mkdir(parents=True, exist_ok=True)
            np.savetxt(folder / name / "ob_in_cam" / f"{t}.txt", camera_from_world @ world_pose)
    for name in {n for objects in poses.values() for n in objects}:
        np.savetxt(folder / name / "cam_in_world.txt", WORLD_FROM_CAMERA)
    np.savetxt(folder / "cam_K.txt", np.array([[600.0, 0, 320], [0, 600.0, 240], [0, 0, 1]]))


def test_one_foundationpose_run_per_object_round_trips(tmp_path: Path) -> None:
    folder = write_scene(tmp_path / "runs")
    poses = known_poses()
    write_runs(folder, poses)
    scene = load_markers(folder / "scene.yaml", require_markers=False)
    summary = import_poses(folder, tmp_path / "runs.mcap", scene)
    assert summary.layout == "foundationpose" and summary.samples == {"mug": 5, "box": 5}
    check(tmp_path / "runs.mcap", poses)
    # a lost frame is a missing file: the object has no pose there, the others do
    (folder / "box" / "ob_in_cam" / f"{T0}.txt").unlink()
    again = import_poses(folder, tmp_path / "lost.mcap", scene)
    assert again.samples == {"mug": 5, "box": 4} and again.frames == 5


def test_a_run_brings_its_mesh_for_an_object_the_scene_gives_no_size(tmp_path: Path) -> None:
    from dominfer.ingest.capture.tracker import run_meshes
    from dominfer.ingest.scene.scene_file import read_scene

    folder = tmp_path / "runs"
    folder.mkdir()
    (folder / "scene.yaml").write_text(
        SCENE.replace("size: [0.08, 0.08, 0.1]", "color: [1, 1, 1, 1]")
    )
    poses = known_poses()
    write_runs(folder, poses)
    (folder / "mug" / "mesh.obj").write_text(QUAD_BOX)
    with pytest.raises(IngestError, match=r"\(mug\): an object needs a size"):
        read_scene(folder / "scene.yaml")
    assert run_meshes(folder) == {"mug": folder / "mug" / "mesh.obj"}
    scene = read_scene(folder / "scene.yaml", meshes=run_meshes(folder))
    mug = scene.entry("mug")
    assert mug.mesh == (folder / "mug" / "mesh.obj").resolve()
    assert np.allclose(mug.object.size, (0.08, 0.08, 0.1))  # read from the quads
    assert np.allclose(mug.box_offset, (0.04, 0.04, 0.05))
    out = tmp_path / "mesh.mcap"
    import_poses(folder, out, scene)
    # FoundationPose posed the mesh frame; the log holds the box centre, as the classifiers read it
    centre = np.eye(4)
    centre[:3, 3] = (0.04, 0.04, 0.05)
    moved = {t: {"mug": o["mug"] @ centre, "box": o["box"]} for t, o in poses.items()}
    check(out, moved)


def test_both_layouts_at_once_must_not_pose_an_object_twice(tmp_path: Path) -> None:
    folder = write_scene(tmp_path / "both")
    write_runs(folder, known_poses())
    (folder / "ob_in_cam" / "mug").mkdir(parents=True)
    np.savetxt(folder / "ob_in_cam" / "mug" / f"{T0}.txt", np.eye(4))
    scene = load_markers(folder / "scene.yaml", require_markers=False)
    with pytest.raises(IngestError, match="both in"):
        import_poses(folder, tmp_path / "a.mcap", scene)
    np.savetxt(folder / "box" / "cam_in_world.txt", np.eye(4))
    (folder / "ob_in_cam" / "mug" / f"{T0}.txt").unlink()
    (folder / "ob_in_cam" / "mug").rmdir()
    (folder / "ob_in_cam").rmdir()
    with pytest.raises(IngestError, match="share one camera"):
        import_poses(folder, tmp_path / "a.mcap", scene)
