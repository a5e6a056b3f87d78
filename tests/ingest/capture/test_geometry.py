"""Object geometry from meshes, and ICP refinement of a pose against a rendered depth image."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import open3d as o3d
import pytest

from dominfer.errors import IngestError
from dominfer.ingest.capture import Camera, mesh_geometry, refine_pose
from dominfer.ingest.capture.obj_file import read_obj
from dominfer.ingest.capture.rigid import pose_to_matrix, rotation_angle_deg, rpy_to_quaternion

CAMERA = Camera(np.array([[580.0, 0, 320], [0, 580.0, 240], [0, 0, 1]]), width=640, height=480)


def box_mesh(path: Path, size: tuple[float, float, float], centred: bool = True) -> Path:
    mesh = o3d.geometry.TriangleMesh.create_box(*size)
    if centred:
        mesh.translate(-np.asarray(size) / 2)
    mesh.compute_triangle_normals()
    o3d.io.write_triangle_mesh(str(path), mesh)
    return path


@pytest.mark.parametrize("suffix", [".obj", ".ply", ".stl"])
def test_box_geometry_from_each_mesh_format(tmp_path: Path, suffix: str) -> None:
    geometry = mesh_geometry(box_mesh(tmp_path / f"box{suffix}", (0.06, 0.04, 0.02), False))
    assert np.allclose(geometry.extents, (0.06, 0.04, 0.02))
    assert np.allclose(geometry.center, (0.03, 0.02, 0.01))
    assert sorted(np.round(geometry.obb_extents, 6)) == [0.02, 0.04, 0.06]
    assert geometry.support_height == pytest.approx(0.0)
    assert geometry.support_area == pytest.approx(0.06 * 0.04)
    assert np.allclose(geometry.support_center, (0.03, 0.02))


def test_a_cone_stands_on_its_base(tmp_path: Path) -> None:
    cone = o3d.geometry.TriangleMesh.create_cone(radius=0.03, height=0.1, resolution=40)
    path = tmp_path / "cone.ply"
    o3d.io.write_triangle_mesh(str(path), cone)
    geometry = mesh_geometry(path)
    assert np.allclose(geometry.extents, (0.06, 0.06, 0.1), atol=1e-3)
    assert geometry.support_area == pytest.approx(np.pi * 0.03**2, rel=0.02)


def test_bad_meshes(tmp_path: Path) -> None:
    with pytest.raises(IngestError, match="mesh file not found"):
        mesh_geometry(tmp_path / "none.obj")
    (tmp_path / "junk.obj").write_text("this is not a mesh\n")
    with pytest.raises(IngestError, match="could not be read or has no triangles"):
        mesh_geometry(tmp_path / "junk.obj")
    with pytest.raises(IngestError, match="in millimetres"):
        mesh_geometry(box_mesh(tmp_path / "mm.stl", (60.0, 40.0, 20.0)))


def depth_image(mesh_path: Path, t_cam_obj: np.ndarray) -> np.ndarray:
    """The depth (mm, uint16) the camera sees of the mesh at ``t_cam_obj`` over a back plane."""
    mesh = o3d.io.read_triangle_mesh(str(mesh_path))
    mesh.transform(t_cam_obj)
    plane = o3d.geometry.TriangleMesh.create_box(1.0, 1.0, 0.001).translate((-0.5, -0.5, 0.0))
    plane.translate((0.0, 0.0, t_cam_obj[2, 3] + 0.1))
    scene = o3d.t.geometry.RaycastingScene()
    scene.add_triangles(o3d.t.geometry.TriangleMesh.from_legacy(mesh))
    scene.add_triangles(o3d.t.geometry.TriangleMesh.from_legacy(plane))
    rays = scene.create_rays_pinhole(
        o3d.core.Tensor(CAMERA.matrix), o3d.core.Tensor(np.eye(4)), CAMERA.width, CAMERA.height
    )
    hits = scene.cast_rays(rays)
    t_hit = hits["t_hit"].numpy()
    direction_z = rays.numpy()[..., 5]
    depth = np.where(np.isfinite(t_hit), t_hit * direction_z, 0.0)
    return np.round(depth * 1000).astype(np.uint16)


def test_icp_corrects_a_marker_pose(tmp_path: Path) -> None:
    mesh = box_mesh(tmp_path / "cube.obj", (0.05, 0.05, 0.05))
    truth = pose_to_matrix(((0.02, -0.01, 0.45), rpy_to_quaternion(40, -35, 10)))
    depth = depth_image(mesh, truth)
    initial = pose_to_matrix(((0.024, -0.013, 0.447), rpy_to_quaternion(42, -37, 12)))
    before = np.linalg.norm(initial[:3, 3] - truth[:3, 3])
    result = refine_pose(mesh, initial, depth, CAMERA)
    assert result.accepted and result.points > 200
    after = np.linalg.norm(result.matrix[:3, 3] - truth[:3, 3])
    assert before > 0.005 and after < 0.0015
    assert rotation_angle_deg(result.matrix, truth) < 1.0 < rotation_angle_deg(initial, truth)


def test_icp_does_not_slide_along_a_lone_face(tmp_path: Path) -> None:
    """Face on, only one face is seen: depth fixes the distance, not the slide across it."""
    mesh = box_mesh(tmp_path / "cube.obj", (0.05, 0.05, 0.05))
    truth = pose_to_matrix(((0.0, 0.0, 0.45), (0.0, 0.0, 0.0, 1.0)))
    initial = truth.copy()
    initial[:3, 3] += (0.003, 0.002, 0.004)
    result = refine_pose(mesh, initial, depth_image(mesh, truth), CAMERA)
    assert result.accepted and result.constrained == 1
    assert abs(result.matrix[2, 3] - truth[2, 3]) < 0.001  # along the face normal: corrected
    assert np.allclose(result.matrix[:2, 3], initial[:2, 3], atol=1e-4)  # across: left as it was
    assert np.allclose(result.matrix[:3, :3], initial[:3, :3])


def test_icp_keeps_the_pose_without_depth_near_it(tmp_path: Path) -> None:
    mesh = box_mesh(tmp_path / "cube.obj", (0.05, 0.05, 0.05))
    initial = pose_to_matrix(((0.0, 0.0, 0.5), (0.0, 0.0, 0.0, 1.0)))
    result = refine_pose(mesh, initial, np.zeros((480, 640), np.uint16), CAMERA)
    assert not result.accepted and np.array_equal(result.matrix, initial)


def test_obj_quads_and_polygons_are_triangulated(tmp_path: Path) -> None:
    """Blender writes quads; open3d alone would read them as no triangles at all."""
    cube = ["v 0 0 0", "v .04 0 0", "v .04 .04 0", "v 0 .04 0"]
    cube += ["v 0 0 .04", "v .04 0 .04", "v .04 .04 .04", "v 0 .04 .04"]
    quads = ["f 1 4 3 2", "f 5 6 7 8", "f 1 2 6 5", "f 2 3 7 6", "f 3 4 8 7", "f 4 1 5 8"]
    path = tmp_path / "quads.obj"
    path.write_text("\n".join([*cube, *quads]) + "\n")
    geometry = mesh_geometry(path)
    assert geometry.triangles == 12 and geometry.vertices == 8
    assert np.allclose(geometry.extents, 0.04)
    # an L-shaped prism: two concave hexagons (n-gons) and six quads, negative indices too
    l_shape = [(0, 0), (0.06, 0), (0.06, 0.02), (0.02, 0.02), (0.02, 0.05), (0, 0.05)]
    lines = [f"v {x} {y} 0" for x, y in l_shape] + [f"v {x} {y} 0.01" for x, y in l_shape]
    lines.append("f 6 5 4 3 2 1")  # bottom, facing down
    lines.append("f -6 -5 -4 -3 -2 -1")  # top, counted back from the last vertex
    lines += [f"f {i + 1} {(i + 1) % 6 + 1} {(i + 1) % 6 + 7} {i + 7}" for i in range(6)]
    path = tmp_path / "l.obj"
    path.write_text("\n".join(lines) + "\n")
    points, triangles = read_obj(path)
    mesh_l = o3d.geometry.TriangleMesh(
        o3d.utility.Vector3dVector(points), o3d.utility.Vector3iVector(triangles)
    )
    assert len(mesh_l.triangles) == 2 * 4 + 6 * 2
    assert mesh_l.is_watertight() and mesh_l.get_volume() == pytest.approx(
        (0.06 * 0.02 + 0.02 * 0.03) * 0.01
    )
    assert mesh_geometry(path).support_area == pytest.approx(0.06 * 0.05 - 0.04 * 0.03 / 2)  # hull


def test_a_malformed_obj_says_where(tmp_path: Path) -> None:
    path = tmp_path / "bad.obj"
    path.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n")
    with pytest.raises(IngestError, match=r"bad\.obj:4: a face names a vertex"):
        mesh_geometry(path)
