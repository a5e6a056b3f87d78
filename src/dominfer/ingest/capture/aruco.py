"""Marker capture: 6D object poses from the ArUco markers in a video, written as a dominfer log.

Per frame: OpenCV's ``ArucoDetector`` finds the markers (sub-pixel corners); each marker's pose
in the camera comes from ``solvePnP`` with ``SOLVEPNP_IPPE_SQUARE``, which gives both poses a
square can have; the candidate object pose that best reprojects all of the object's seen
markers is kept (a second marker on another face settles the flip a single small marker can
suffer; with one marker a close call goes to the candidate nearest the previous pose), then
refined by Levenberg-Marquardt on every corner of them at once: several markers of one object
are fused into one pose. A light temporal filter takes out jitter: a pose that moved less than
``ArucoConfig.filter_position_m`` and ``filter_angle_deg`` from the previous filtered one is
averaged with it, a larger move is taken as it is (no lag while an object is carried).

The world frame is fixed by the world markers (on the table, or a board) of markers.yaml: the
camera's pose in the world is estimated once, from the first frames that show them
(``world_frames``), and written to ``/tf_static``; object poses go on ``/tf`` relative to the
camera (parent ``camera``), which ingest chains into the world frame. A frame where an object
is not seen has no pose of it: nothing is invented. Fixtures without markers (the table) get
their fixed pose from markers.yaml on ``/tf_static``.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from dominfer.errors import IngestError
from dominfer.ingest.capture.camera import Camera
from dominfer.ingest.capture.frames import Frame, FrameSource
from dominfer.ingest.capture.rigid import (
    invert,
    matrix_to_pose,
    matrix_to_rodrigues,
    pose_to_matrix,
    rodrigues_to_matrix,
    rotation_angle_deg,
)
from dominfer.ingest.capture.writer import CAMERA_FRAME, CaptureWriter
from dominfer.ingest.scene.scene_file import Marker, SceneEntry, SceneFile
from dominfer.log_format import WORLD_FRAME
from dominfer.logic.geometry import Pose

Matrix = NDArray[np.float64]
Progress = Callable[[int, int], None]
"""Called with (frames done, frames in all; 0 if unknown) after each frame."""

_REFINEMENTS = {"none": 0, "subpix": 1, "contour": 2, "apriltag": 3}


@dataclass(frozen=True)
class ArucoConfig:
    """How markers are detected, fused and filtered."""

    # Corner refinement of the detector: none, subpix, contour or apriltag; then, with
    # edge_refinement, each side is re-found at sub-pixel precision (see refine_edges).
    corner_refinement: str = "contour"
    edge_refinement: bool = True
    # Of an object's markers, those seen more obliquely than this (shortest over longest side)
    # are left out of its pose while a less oblique one is seen: they pose it poorly.
    min_aspect: float = 0.5
    # Markers whose shortest side is below this many pixels are too small to pose: skipped.
    min_marker_px: float = 10.0
    # A fused pose whose RMS reprojection error exceeds this many pixels is rejected (counted).
    max_reprojection_px: float = 3.0
    # With one marker, its two IPPE poses count as a close call when the worse one's error is
    # within this factor of the better one's; the pose nearest the previous one is then kept.
    ambiguity_ratio: float = 2.0
    # The camera's pose in the world is the average over this many first frames with world
    # markers.
    world_frames: int = 10
    # The jitter filter: moves below both thresholds are averaged with weight filter_alpha on
    # the new pose; 1.0 turns the filter off.
    filter_position_m: float = 0.003
    filter_angle_deg: float = 2.0
    filter_alpha: float = 0.5
    # The filter restarts after an object was unseen for more than this many frames.
    filter_max_gap: int = 2
    # JPEG quality of the images written with ``images``.
    jpeg_quality: int = 85

    def __post_init__(self) -> None:
        if self.corner_refinement not in _REFINEMENTS:
            raise IngestError(
                f"corner_refinement must be one of {', '.join(_REFINEMENTS)}, "
                f"got {self.corner_refinement!r}"
            )
        for name in ("min_marker_px", "max_reprojection_px", "filter_position_m"):
            if not getattr(self, name) >= 0:
                raise IngestError(f"{name} must be ≥ 0, got {getattr(self, name)}")
        if not self.ambiguity_ratio >= 1:
            raise IngestError(f"ambiguity_ratio must be ≥ 1, got {self.ambiguity_ratio}")
        if not 0 < self.filter_alpha <= 1:
            raise IngestError(f"filter_alpha must lie in (0, 1], got {self.filter_alpha}")
        if self.world_frames < 1 or self.filter_max_gap < 0:
            raise IngestError("world_frames must be ≥ 1 and filter_max_gap ≥ 0")
        if not 1 <= self.jpeg_quality <= 100:
            raise IngestError(f"jpeg_quality must lie in 1..100, got {self.jpeg_quality}")


@dataclass(frozen=True)
class CaptureSummary:
    """What a capture found and wrote.

    ``seen`` counts the frames each tracked object was posed in; ``rejected`` the poses dropped
    for a large reprojection error; ``unknown_ids`` the frames each marker id not in
    markers.yaml was seen in; ``warnings`` says in words what went wrong but did not stop it.
    """

    path: Path
    frames: int
    seen: Mapping[str, int]
    camera_in_world: Pose
    camera_source: str  # "markers (N frames)" or "camera file"
    rejected: Mapping[str, int] = field(default_factory=dict)
    unknown_ids: Mapping[int, int] = field(default_factory=dict)
    images: int = 0
    warnings: tuple[str, ...] = ()


# --- one frame ---------------------------------------------------------------------------------


@dataclass(frozen=True)
class Observation:
    """An object posed in one frame: ``matrix`` is the object (box centre) in the camera, from
    ``markers`` markers, with an RMS reprojection error of ``error_px``."""

    matrix: Matrix
    markers: int
    error_px: float


class MarkerPoser:
    """Detects the markers of a layout in images and poses their owners in the camera frame."""

    def __init__(
        self, camera: Camera, layout: SceneFile, config: ArucoConfig | None = None
    ) -> None:
        import cv2

        self.camera = camera
        self.layout = layout
        self.config = config or ArucoConfig()
        parameters = cv2.aruco.DetectorParameters()
        parameters.cornerRefinementMethod = _REFINEMENTS[self.config.corner_refinement]
        dictionary = cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, layout.dictionary))
        self.detector = cv2.aruco.ArucoDetector(dictionary, parameters)
        self.owner = layout.owner()
        # per owner: marker id → its 4 corners in the owner's frame
        self.corners: dict[str, dict[int, NDArray[np.float64]]] = {}
        self.markers: dict[int, Marker] = {}
        for m in layout.world:
            self.corners.setdefault(WORLD_FRAME, {})[m.id] = m.corners_in_parent()
            self.markers[m.id] = m
        for obj in layout.objects:
            for m in obj.markers:
                self.corners.setdefault(obj.name, {})[m.id] = m.corners_in_parent()
                self.markers[m.id] = m

    def detect(self, image: NDArray[np.uint8]) -> tuple[dict[int, NDArray[np.float64]], list[int]]:
        """The corners ``(4, 2)`` of each known marker found in ``image``, and the unknown ids."""
        import cv2

        gray = image if image.ndim == 2 else cv2.cvtColor(image, cv2.COLOR_BGR2GRAY)
        corners, found_ids, _ = self.detector.detectMarkers(gray)
        ids: Any = found_ids  # None when nothing is found, whatever the stubs say
        found: dict[int, NDArray[np.float64]] = {}
        unknown: list[int] = []
        intensity: NDArray[np.float32] | None = None
        if ids is None:
            return found, unknown
        for c, marker_id in zip(corners, ids.reshape(-1).tolist(), strict=True):
            if marker_id not in self.owner:
                unknown.append(int(marker_id))
                continue
            quad = np.asarray(c, dtype=np.float64).reshape(4, 2)
            sides = np.linalg.norm(quad - np.roll(quad, 1, axis=0), axis=1)
            if sides.min() < self.config.min_marker_px:
                continue
            if self.config.edge_refinement:
                if intensity is None:  # once per image, not once per marker
                    intensity = np.asarray(gray, dtype=np.float32)
                quad = refine_edges(intensity, quad)
            found[int(marker_id)] = quad
        return found, unknown

    def pose(
        self,
        owner: str,
        detections: Mapping[int, NDArray[np.float64]],
        previous: Matrix | None = None,
    ) -> Observation | None:
        """The pose in the camera of ``owner`` (an object or ``world``) from the detected
        markers it carries, or None if none of them was detected."""
        import cv2

        mine = {i: c for i, c in detections.items() if self.owner.get(i) == owner}
        if not mine:
            return None
        aspects = {i: _aspect(c) for i, c in mine.items()}
        square = {i: c for i, c in mine.items() if aspects[i] >= self.config.min_aspect}
        if square:
            mine = square
        else:
            best_id = max(aspects, key=lambda i: aspects[i])
            mine = {best_id: mine[best_id]}
        k, dist = self.camera.matrix, self.camera.distortion
        object_points = np.vstack([self.corners[owner][i] for i in mine])
        image_points = np.vstack(list(mine.values()))
        candidates: list[Matrix] = []
        for marker_id, quad in mine.items():
            marker = self.markers[marker_id]
            n, rvecs, tvecs, _ = cv2.solvePnPGeneric(
                marker.corners(), quad, k, dist, flags=cv2.SOLVEPNP_IPPE_SQUARE
            )
            t_owner_marker = pose_to_matrix(marker.pose)
            for j in range(int(n)):
                t_cam_marker = rodrigues_to_matrix(
                    np.asarray(rvecs[j], dtype=np.float64), np.asarray(tvecs[j], dtype=np.float64)
                )
                candidates.append(t_cam_marker @ invert(t_owner_marker))
        if not candidates:
            return None
        scores = [_rms(self._reproject(object_points, c), image_points) for c in candidates]
        order = np.argsort(scores)
        best = candidates[int(order[0])]
        if (
            previous is not None
            and len(candidates) > 1
            and scores[int(order[1])]
            <= self.config.ambiguity_ratio * max(scores[int(order[0])], 1e-3)
        ):
            close = [candidates[int(i)] for i in order[:2]]
            best = min(close, key=lambda c: rotation_angle_deg(c, previous))
        start_r, start_t = matrix_to_rodrigues(best)
        # (3, 1) arrays: OpenCV leaves flat ones unrefined
        rvec, tvec = cv2.solvePnPRefineLM(
            object_points, image_points, k, dist, start_r.reshape(3, 1), start_t.reshape(3, 1)
        )
        refined = rodrigues_to_matrix(
            np.asarray(rvec, dtype=np.float64), np.asarray(tvec, dtype=np.float64)
        )
        error = _rms(self._reproject(object_points, refined), image_points)
        if refined[2, 3] <= 0 or not np.all(np.isfinite(refined)):
            return None
        return Observation(refined, len(mine), error)

    def _reproject(self, points: NDArray[np.float64], t: Matrix) -> NDArray[np.float64]:
        import cv2

        rvec, tvec = matrix_to_rodrigues(t)
        projected, _ = cv2.projectPoints(
            points, rvec, tvec, self.camera.matrix, self.camera.distortion
        )
        return np.asarray(projected, dtype=np.float64).reshape(-1, 2)


def _aspect(quad: NDArray[np.float64]) -> float:
    sides = np.linalg.norm(quad - np.roll(quad, 1, axis=0), axis=1)
    return float(sides.min() / max(sides.max(), 1e-9))


def refine_edges(
    gray: NDArray[np.uint8] | NDArray[np.float32],
    quad: NDArray[np.float64],
    reach: float = 2.0,
    samples: int = 12,
) -> NDArray[np.float64]:
    """The corners of a detected marker, re-found from its four sides at sub-pixel precision.

    Contour corners lie on the centres of the boundary's dark pixels, half a pixel inside the
    true edge, which shrinks a small marker and puts it too far away (a 30-pixel marker by 3%).
    Here each side is sampled across, ``reach`` pixels either way, at ``samples`` points; the
    edge is where the intensity crosses halfway from the dark inside to the bright margin; a line
    is fitted to those points and the corners are where the lines meet. Where a side has too few
    clear edge points, the quad is returned as it was.
    """
    import cv2

    image = gray if gray.dtype == np.float32 else gray.astype(np.float32)
    centre = quad.mean(axis=0)
    offsets = np.linspace(-reach, reach, 21)
    lines = []
    for i in range(4):
        a, b = quad[i], quad[(i + 1) % 4]
        length = float(np.linalg.norm(b - a))
        if length < 1e-6:
            return quad
        along = (b - a) / length
        normal = np.array([along[1], -along[0]])
        if normal @ (a - centre) < 0:
            normal = -normal
        base = a + np.linspace(0.15, 0.85, samples)[:, None] * (b - a)
        points = base[:, None, :] + offsets[None, :, None] * normal
        profiles = cv2.remap(
            image,
            points[..., 0].astype(np.float32),
            points[..., 1].astype(np.float32),
            cv2.INTER_LINEAR,
            borderMode=cv2.BORDER_REPLICATE,
        )
        dark = profiles[:, :3].mean(axis=1)
        bright = profiles[:, -3:].mean(axis=1)
        half = (dark + bright) / 2
        above = profiles >= half[:, None]
        k = np.argmax(above, axis=1)
        ok = (bright - dark >= 20) & above.any(axis=1) & (k > 0)
        if ok.sum() < 3:
            return quad
        rows = np.flatnonzero(ok)
        k = k[ok]
        lo, hi = profiles[rows, k - 1], profiles[rows, k]
        frac = (half[ok] - lo) / np.where(hi > lo, hi - lo, 1.0)
        offset = offsets[k - 1] + frac * (offsets[k] - offsets[k - 1])
        edge = base[rows] + offset[:, None] * normal
        pts = np.asarray(edge)
        mean = pts.mean(axis=0)
        direction = np.linalg.svd(pts - mean)[2][0]
        lines.append((mean, direction))
    corners = []
    for i in range(4):
        (p1, d1), (p2, d2) = lines[i - 1], lines[i]
        system = np.array([d1, -d2]).T
        if abs(np.linalg.det(system)) < 1e-6:
            return quad
        s = np.linalg.solve(system, p2 - p1)
        corners.append(p1 + d1 * s[0])
    out = np.asarray(corners)
    if np.max(np.linalg.norm(out - quad, axis=1)) > reach * 1.5:  # the fit went astray
        return quad
    return out


def _rms(a: NDArray[np.float64], b: NDArray[np.float64]) -> float:
    return float(np.sqrt(np.mean(np.sum((a - b) ** 2, axis=1))))


# --- the filter --------------------------------------------------------------------------------


class JitterFilter:
    """Averages small moves of one object's pose; takes large ones as they are."""

    def __init__(self, config: ArucoConfig) -> None:
        self.config = config
        self.last: Matrix | None = None
        self.last_index = -(10**9)

    def __call__(self, index: int, measured: Matrix) -> Matrix:
        """The filtered pose at frame ``index`` given the measured one."""
        cfg = self.config
        last = self.last
        gap = index - self.last_index - 1
        self.last_index = index
        if (
            last is None
            or gap > cfg.filter_max_gap
            or cfg.filter_alpha >= 1
            or np.linalg.norm(measured[:3, 3] - last[:3, 3]) > cfg.filter_position_m
            or rotation_angle_deg(measured, last) > cfg.filter_angle_deg
        ):
            self.last = measured
            return measured
        a = cfg.filter_alpha
        out = np.eye(4)
        out[:3, 3] = (1 - a) * last[:3, 3] + a * measured[:3, 3]
        mixed = (1 - a) * last[:3, :3] + a * measured[:3, :3]
        u, _, vt = np.linalg.svd(mixed)  # the nearest rotation to the blend
        out[:3, :3] = u @ np.diag([1.0, 1.0, float(np.linalg.det(u @ vt))]) @ vt
        self.last = out
        return out


def average_pose(matrices: Sequence[Matrix]) -> Matrix:
    """The mean of rigid transforms: mean translation, rotation nearest the mean matrix."""
    stack = np.asarray(matrices, dtype=np.float64)
    out = np.eye(4)
    out[:3, 3] = stack[:, :3, 3].mean(axis=0)
    u, _, vt = np.linalg.svd(stack[:, :3, :3].mean(axis=0))
    out[:3, :3] = u @ np.diag([1.0, 1.0, float(np.linalg.det(u @ vt))]) @ vt
    return out


# --- the capture -------------------------------------------------------------------------------


def capture_aruco(
    source: str | Path | FrameSource,
    camera: Camera,
    layout: SceneFile,
    out: str | Path,
    config: ArucoConfig | None = None,
    *,
    images: bool = False,
    depth: str | Path | None = None,
    depth_scale: float = 0.001,
    progress: Progress | None = None,
) -> CaptureSummary:
    """Capture the objects of ``layout`` from the video or frames folder ``source`` into the
    dominfer log ``out`` (see the module docstring), and say what was found.

    ``images`` also writes every frame as a JPEG ``foxglove.CompressedImage``. ``depth`` is a
    folder of depth images named like the frames (16-bit PNG in units of ``depth_scale``
    metres): objects with a mesh then have their pose refined by ICP
    (:func:`~dominfer.ingest.capture.geometry.refine_pose`).

    IngestError for input that cannot be read, for a world frame that is never seen (no world
    marker in any frame and no ``camera_in_world`` in the camera file), and when no tracked
    object is seen at all; ``out`` is then not written. Unknown marker ids, rejected poses and
    objects never seen are counted in the summary's warnings.
    """
    import cv2

    cfg = config or ArucoConfig()
    frames = source if isinstance(source, FrameSource) else FrameSource(source)
    poser = MarkerPoser(camera, layout, cfg)
    tracked = layout.tracked()
    if not tracked:
        raise IngestError(f"{layout.source}: no object carries a marker: nothing to capture")
    depth_folder = Path(depth) if depth is not None else None
    if depth_folder is not None and not depth_folder.is_dir():
        raise IngestError(f"{depth_folder}: no such folder of depth images")
    filters = {o.name: JitterFilter(cfg) for o in tracked}
    seen: Counter[str] = Counter()
    rejected: Counter[str] = Counter()
    unknown: Counter[int] = Counter()
    world_views: list[Matrix] = []
    first_t: int | None = None
    images_written = 0
    size_checked = False
    total = len(frames)
    scene = layout.scene_info({"capture": "aruco", "source": str(frames.path)})
    writer = CaptureWriter(out, scene, metadata={"method": "aruco", "source": str(frames.path)})
    with writer:
        for done, frame in enumerate(frames, 1):
            if not size_checked:
                _check_size(frame, camera, frames.path)
                size_checked = True
            if first_t is None:
                first_t = frame.t_ns
                if images:
                    writer.write_calibration(frame.t_ns, camera)
            found, strangers = poser.detect(frame.image)
            for marker_id in set(strangers):
                unknown[marker_id] += 1
            if camera.in_world is None and len(world_views) < cfg.world_frames:
                view = poser.pose(WORLD_FRAME, found)
                if view is not None and view.error_px <= cfg.max_reprojection_px:
                    world_views.append(view.matrix)
            poses: dict[str, Pose] = {}
            depth_image = _depth_for(depth_folder, frame) if depth_folder is not None else None
            for obj in tracked:
                flt = filters[obj.name]
                observed = poser.pose(obj.name, found, flt.last)
                if observed is None:
                    continue
                if observed.error_px > cfg.max_reprojection_px:
                    rejected[obj.name] += 1
                    continue
                matrix = observed.matrix
                if depth_image is not None and obj.mesh is not None:
                    matrix = _refined(obj, matrix, depth_image, camera, depth_scale)
                poses[obj.name] = matrix_to_pose(flt(frame.index, matrix))
                seen[obj.name] += 1
            if poses:
                writer.write_poses(frame.t_ns, poses, parent=CAMERA_FRAME)
            if images:
                ok, jpeg = cv2.imencode(
                    ".jpg", frame.image, [cv2.IMWRITE_JPEG_QUALITY, cfg.jpeg_quality]
                )
                if ok:
                    writer.write_image(frame.t_ns, jpeg.tobytes(), "jpeg")
                    images_written += 1
            if progress is not None:
                progress(done, total)
        if first_t is None:
            raise IngestError(f"{frames.path}: no frames to capture")
        if camera.in_world is not None:
            world_from_camera = pose_to_matrix(camera.in_world)
            camera_source = "camera file"
        elif world_views:
            world_from_camera = invert(average_pose(world_views))
            camera_source = f"world markers ({len(world_views)} frames)"
        else:
            ids = ", ".join(str(m.id) for m in layout.world) or "none listed"
            raise IngestError(
                f"{frames.path}: the world frame is never seen: no frame shows a world marker "
                f"(ids {ids} in {layout.source}); put the table marker in view, or give "
                "camera_in_world in the camera file"
            )
        if not seen:
            listed = ", ".join(o.name for o in tracked)
            raise IngestError(
                f"{frames.path}: none of the objects ({listed}) was seen in any of the "
                f"{total or 'read'} frames: are the markers' ids and dictionary "
                f"({layout.dictionary}) those in the video?"
            )
        camera_pose = matrix_to_pose(world_from_camera)
        writer.write_static_transform(first_t, CAMERA_FRAME, camera_pose)
        for obj in layout.objects:
            if obj.pose is not None:
                writer.write_static_transform(first_t, obj.name, obj.pose)
    frame_count = total or done
    warnings = _warnings(tracked, seen, rejected, unknown, layout)
    return CaptureSummary(
        Path(out),
        frame_count,
        dict(seen),
        camera_pose,
        camera_source,
        dict(rejected),
        dict(unknown),
        images_written,
        warnings,
    )


def _check_size(frame: Frame, camera: Camera, path: Path) -> None:
    height, width = frame.image.shape[:2]
    if camera.width and camera.height and (width, height) != (camera.width, camera.height):
        raise IngestError(
            f"{path}: the images are {width}×{height} but the camera file is calibrated for "
            f"{camera.width}×{camera.height}; use the calibration of this resolution"
        )


def _depth_for(folder: Path, frame: Frame) -> NDArray[Any] | None:
    import cv2

    stem = Path(frame.name).stem if "#" not in frame.name else f"{frame.index:06d}"
    for suffix in (".png", ".tif", ".tiff", ".exr"):
        candidate = folder / f"{stem}{suffix}"
        if candidate.is_file():
            image = cv2.imread(str(candidate), cv2.IMREAD_ANYDEPTH)
            if image is None:
                raise IngestError(f"{candidate}: not a depth image OpenCV can read")
            return np.asarray(image)
    return None


def _refined(
    obj: SceneEntry, matrix: Matrix, depth: NDArray[Any], camera: Camera, scale: float
) -> Matrix:
    from dominfer.ingest.capture.geometry import mesh_geometry, refine_pose

    if obj.mesh is None:
        return matrix
    centre = mesh_geometry(obj.mesh).center
    result = refine_pose(obj.mesh, matrix, depth, camera, depth_scale=scale, box_offset=centre)
    return result.matrix if result.accepted else matrix


def _warnings(
    tracked: Sequence[SceneEntry],
    seen: Mapping[str, int],
    rejected: Mapping[str, int],
    unknown: Mapping[int, int],
    layout: SceneFile,
) -> tuple[str, ...]:
    out = []
    never = [o.name for o in tracked if not seen.get(o.name)]
    if never:
        out.append(
            f"never seen, so without any pose in the log: {', '.join(never)} "
            "(are their markers in view and listed with the right ids?)"
        )
    for name, count in sorted(rejected.items()):
        out.append(f"{name}: {count} pose(s) rejected for a reprojection error above the limit")
    if unknown:
        listed = ", ".join(f"{i} ({n} frames)" for i, n in sorted(unknown.items()))
        out.append(f"marker id(s) not in {layout.source} were seen and ignored: {listed}")
    return tuple(out)
