"""Object geometry from meshes, and ICP refinement of a marker pose against a depth image.

Meshes (OBJ, PLY, STL, anything open3d reads) are in the object's own frame, metres; OBJ faces
of any number of corners are triangulated (:mod:`dominfer.ingest.capture.obj_file`). What the
predicate classifiers need of them is a box: :func:`mesh_geometry` gives the axis-aligned extents
in the object frame (the scene's ``size``), the box centre, the oriented bounding box and the
support surface (the part of the mesh it stands on). :func:`refine_pose` corrects an object's
pose in the camera frame by point-to-plane ICP of the depth image's points onto the mesh.

open3d is imported inside the functions that need it.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from dominfer.errors import IngestError
from dominfer.ingest.capture.camera import Camera
from dominfer.ingest.capture.obj_file import read_obj
from dominfer.ingest.capture.rigid import invert

MESH_SUFFIXES = (".obj", ".ply", ".stl", ".off", ".gltf", ".glb")
SUPPORT_TOLERANCE_M = 0.002
"""Vertices within this height of the lowest one form the support surface."""


@dataclass(frozen=True)
class MeshGeometry:
    """The box and support surface of a mesh, in the mesh's frame (metres).

    ``extents``/``center``: the axis-aligned box; ``obb_extents``/``obb_rotation``/``obb_center``:
    the oriented bounding box (smallest box in any orientation); ``support_height``: the lowest
    z; ``support_area`` and ``support_center``: area (m²) and centroid of the convex hull of the
    vertices within :data:`SUPPORT_TOLERANCE_M` of it.
    """

    extents: tuple[float, float, float]
    center: tuple[float, float, float]
    obb_extents: tuple[float, float, float]
    obb_center: tuple[float, float, float]
    obb_rotation: tuple[tuple[float, float, float], ...]
    support_height: float
    support_area: float
    support_center: tuple[float, float]
    vertices: int
    triangles: int


def _read_mesh(path: Path) -> Any:
    import open3d as o3d

    if not path.is_file():
        raise IngestError(f"{path}: mesh file not found")
    if path.suffix.lower() not in MESH_SUFFIXES:
        raise IngestError(
            f"{path}: not a mesh file open3d reads (suffixes: {', '.join(MESH_SUFFIXES)})"
        )
    if path.suffix.lower() == ".obj":  # open3d would drop every face that is not a triangle
        points, triangles = read_obj(path)
        mesh = o3d.geometry.TriangleMesh(
            o3d.utility.Vector3dVector(points), o3d.utility.Vector3iVector(triangles)
        )
    else:
        with o3d.utility.VerbosityContextManager(o3d.utility.VerbosityLevel.Error):
            mesh = o3d.io.read_triangle_mesh(path)
    if len(mesh.vertices) < 4 or len(mesh.triangles) < 1:
        raise IngestError(
            f"{path}: the mesh could not be read or has no triangles "
            f"({len(mesh.vertices)} vertices, {len(mesh.triangles)} triangles)"
        )
    vertices = np.asarray(mesh.vertices)
    if not np.all(np.isfinite(vertices)):
        raise IngestError(f"{path}: the mesh has vertices that are NaN or infinite")
    return mesh


def mesh_geometry(path: str | Path) -> MeshGeometry:
    """The box and support surface of the mesh at ``path`` (see :class:`MeshGeometry`)."""
    source = Path(path)
    mesh = _read_mesh(source)
    vertices = np.asarray(mesh.vertices, dtype=np.float64)
    low, high = vertices.min(axis=0), vertices.max(axis=0)
    extents = high - low
    if np.any(extents <= 0) or np.any(extents > 10):
        raise IngestError(
            f"{source}: the mesh spans {extents.tolist()} m; a tabletop object is a few cm to "
            "a metre across (is it in millimetres? scale it to metres)"
        )
    obb = mesh.get_oriented_bounding_box()
    bottom = vertices[vertices[:, 2] <= low[2] + SUPPORT_TOLERANCE_M][:, :2]
    area, centroid = _hull_area(bottom)

    def triple(v: NDArray[np.float64]) -> tuple[float, float, float]:
        return float(v[0]), float(v[1]), float(v[2])

    rotation = np.asarray(obb.R, dtype=np.float64)
    return MeshGeometry(
        extents=triple(extents),
        center=triple((low + high) / 2),
        obb_extents=triple(np.asarray(obb.extent)),
        obb_center=triple(np.asarray(obb.center)),
        obb_rotation=tuple(triple(r) for r in rotation),
        support_height=float(low[2]),
        support_area=area,
        support_center=centroid,
        vertices=len(vertices),
        triangles=len(mesh.triangles),
    )


def _hull_area(points: NDArray[np.float64]) -> tuple[float, tuple[float, float]]:
    """Area and centroid of the 2D convex hull of ``points (n, 2)`` (0 for fewer than 3)."""
    import cv2

    if len(points) < 3:
        c = points.mean(axis=0) if len(points) else np.zeros(2)
        return 0.0, (float(c[0]), float(c[1]))
    hull = cv2.convexHull(points.astype(np.float32)).reshape(-1, 2).astype(np.float64)
    x, y = hull[:, 0], hull[:, 1]
    cross = x * np.roll(y, -1) - np.roll(x, -1) * y
    area = cross.sum() / 2
    if abs(area) < 1e-12:
        c = hull.mean(axis=0)
        return 0.0, (float(c[0]), float(c[1]))
    cx = ((x + np.roll(x, -1)) * cross).sum() / (6 * area)
    cy = ((y + np.roll(y, -1)) * cross).sum() / (6 * area)
    return float(abs(area)), (float(cx), float(cy))


@dataclass(frozen=True)
class Refinement:
    """The outcome of :func:`refine_pose`: the corrected object-in-camera transform, the share
    of depth points near the object that found a mesh point (``fitness``) and their RMS distance
    (metres). ``accepted`` is False where too few points matched and the input pose was kept.
    ``constrained`` is how many directions of translation the seen surface pins down (3 where
    three faces of a box are seen); where it is fewer, only the translation along those is
    corrected and the rotation is kept, so that the fit cannot slide along a lone face."""

    matrix: NDArray[np.float64]
    fitness: float
    rmse: float
    points: int
    accepted: bool
    constrained: int = 0


def _model_depth(
    mesh: Any, t_cam_mesh: NDArray[np.float64], camera: Camera, shape: tuple[int, ...]
) -> NDArray[np.float64]:
    """The depth image ``shape`` (NaN where it is missed) of ``mesh`` posed at ``t_cam_mesh``,
    by ray casting the pixels of the mesh's projected bounding box."""
    import open3d as o3d

    posed = o3d.geometry.TriangleMesh(mesh)
    posed.transform(t_cam_mesh)
    vertices = np.asarray(posed.vertices)
    height, width = int(shape[0]), int(shape[1])
    out = np.full((height, width), np.nan)
    front = vertices[vertices[:, 2] > 1e-6]
    if not len(front):
        return out
    k = camera.matrix
    uv = (front[:, :2] / front[:, 2:3]) @ k[:2, :2].T + k[:2, 2]
    u0, v0 = np.clip(np.floor(uv.min(axis=0)).astype(int) - 1, 0, [width - 1, height - 1])
    u1, v1 = np.clip(np.ceil(uv.max(axis=0)).astype(int) + 1, 0, [width - 1, height - 1])
    if u1 < u0 or v1 < v0:
        return out
    vs, us = np.mgrid[v0 : v1 + 1, u0 : u1 + 1]
    directions = np.stack(
        [(us - k[0, 2]) / k[0, 0], (vs - k[1, 2]) / k[1, 1], np.ones(us.shape)], axis=-1
    ).reshape(-1, 3)
    rays = np.hstack([np.zeros_like(directions), directions]).astype(np.float32)
    scene = o3d.t.geometry.RaycastingScene()
    with o3d.utility.VerbosityContextManager(o3d.utility.VerbosityLevel.Error):
        scene.add_triangles(o3d.t.geometry.TriangleMesh.from_legacy(posed))
    t_hit = scene.cast_rays(o3d.core.Tensor.from_numpy(rays))["t_hit"].numpy().reshape(us.shape)
    out[v0 : v1 + 1, u0 : u1 + 1] = np.where(np.isfinite(t_hit), t_hit, np.nan)  # z of ray = t
    return out


def depth_points(
    depth: NDArray[Any], camera: Camera, depth_scale: float = 0.001
) -> NDArray[np.float64]:
    """The 3D points ``(n, 3)`` in the camera frame of a depth image (0 = no depth), in
    row-major pixel order.

    ``depth`` is ``(height, width)``, in units of ``depth_scale`` metres (0.001: millimetres, as
    16-bit PNGs store it; 1.0 for float images in metres). Lens distortion is ignored: depth
    cameras deliver registered, undistorted images.
    """
    d = np.asarray(depth, dtype=np.float64) * depth_scale
    if d.ndim != 2:
        raise IngestError(f"a depth image must be one channel, got shape {np.shape(depth)}")
    v, u = np.nonzero(np.isfinite(d) & (d > 0))
    z = d[v, u]
    k = camera.matrix
    x = (u - k[0, 2]) * z / k[0, 0]
    y = (v - k[1, 2]) * z / k[1, 1]
    return np.stack([x, y, z], axis=1)


def refine_pose(
    mesh_path: str | Path,
    initial: NDArray[np.float64],
    depth: NDArray[Any],
    camera: Camera,
    *,
    depth_scale: float = 0.001,
    max_distance: float = 0.01,
    fine_distance: float = 0.004,
    min_points: int = 50,
    box_offset: tuple[float, float, float] = (0.0, 0.0, 0.0),
    erode_px: int = 3,
    min_constraint: float = 0.05,
) -> Refinement:
    """Correct the object-in-camera transform ``initial`` (4×4, of the box centre) by ICP.

    The depth pixels where the mesh, ray-cast at the current pose, is seen (its silhouette,
    eroded by ``erode_px`` so that the table around it stays out) and where the measured depth
    is within the stage's distance of the mesh's (so an object in front of it stays out) are
    aligned, point to point, onto points sampled on the mesh (point to plane is singular where
    only two faces of a box are seen): first within ``max_distance``, then, from there, within
    ``fine_distance``, which keeps out an object touching it (a block stacked on it). Every such
    point lies on the visible part of the surface, so the hidden side does not bias the fit.
    The pose is kept (``accepted`` False) when fewer than ``min_points`` points match. A
    direction of translation counts as constrained when the seen surface's normals give it at
    least ``min_constraint`` of their weight (see :class:`Refinement`).
    """
    import open3d as o3d

    source = Path(mesh_path)
    mesh = _read_mesh(source)
    mesh.compute_triangle_normals()
    o3d.utility.random.seed(0)  # the same samples, the same refinement, run after run
    with o3d.utility.VerbosityContextManager(o3d.utility.VerbosityLevel.Error):
        samples = mesh.sample_points_uniformly(number_of_points=4000, use_triangle_normal=True)
    offset = np.eye(4)
    offset[:3, 3] = box_offset  # mesh frame → box centre frame
    observed = np.asarray(depth, dtype=np.float64) * depth_scale
    start = np.asarray(initial, dtype=np.float64)
    pose = start
    result: _Fit | None = None
    for distance in (max_distance, fine_distance):
        fit = _fit(mesh, samples, pose @ invert(offset), observed, camera, distance, erode_px)
        if fit.matched < min_points:
            break
        pose, result = invert(fit.transformation) @ pose, fit
    if result is None:
        return Refinement(start, 0.0, 0.0, 0, False)
    firm = result.constrained(min_constraint)
    if firm.shape[1] < 3:  # keep the marker's rotation and its unconstrained translation
        shift = firm @ firm.T @ (pose[:3, 3] - start[:3, 3])
        pose = start.copy()
        pose[:3, 3] += shift
    return Refinement(pose, result.fitness, result.rmse, result.matched, True, firm.shape[1])


@dataclass(frozen=True)
class _Fit:
    """One ICP stage: the transform taking the depth points onto the posed mesh, how many
    matched, and the mesh normals at the matched points."""

    transformation: NDArray[np.float64]
    fitness: float
    rmse: float
    matched: int
    normals: NDArray[np.float64]

    def constrained(self, minimum: float) -> NDArray[np.float64]:
        """The directions (columns) of translation the seen surface pins down."""
        if not len(self.normals):
            return np.zeros((3, 0))
        weights, axes = np.linalg.eigh(self.normals.T @ self.normals / len(self.normals))
        return np.asarray(axes[:, weights >= minimum])


def _fit(
    mesh: Any,
    samples: Any,
    t_cam_mesh: NDArray[np.float64],
    observed: NDArray[np.float64],
    camera: Camera,
    distance: float,
    erode_px: int,
) -> _Fit:
    import cv2
    import open3d as o3d

    model = o3d.geometry.PointCloud(samples)
    model.transform(t_cam_mesh)
    expected = _model_depth(mesh, t_cam_mesh, camera, observed.shape[:2])
    # where the mesh at this pose is seen, away from its outline, and the depth camera sees it
    hit = np.isfinite(expected)
    if erode_px > 0:
        kernel = np.ones((2 * erode_px + 1, 2 * erode_px + 1), np.uint8)
        hit = cv2.erode(hit.astype(np.uint8), kernel) > 0
    agree = hit & (observed > 0) & (np.abs(observed - np.where(hit, expected, 0)) <= distance)
    points = depth_points(np.where(agree, observed, 0.0), camera, 1.0)
    empty = _Fit(np.eye(4), 0.0, 0.0, 0, np.zeros((0, 3)))
    if len(points) < 3:
        return empty
    scene = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(points))
    result = o3d.pipelines.registration.registration_icp(
        scene,
        model,
        distance,
        np.eye(4),
        o3d.pipelines.registration.TransformationEstimationPointToPoint(),
        o3d.pipelines.registration.ICPConvergenceCriteria(max_iteration=50),
    )
    transformation = np.asarray(result.transformation, dtype=np.float64)
    scene.transform(transformation)
    tree = o3d.geometry.KDTreeFlann(model)
    normals = np.asarray(model.normals)
    nearest = [tree.search_knn_vector_3d(q, 1)[1][0] for q in np.asarray(scene.points)]
    return _Fit(
        transformation,
        float(result.fitness),
        float(result.inlier_rmse),
        round(result.fitness * len(points)),
        normals[nearest],
    )
