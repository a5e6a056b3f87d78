"""Camera images of a recorded demonstration, with ArUco markers on the objects, for capture tests.

:func:`render_demo` reads a dominfer log (the simulator's ground truth), builds a scene of its
own in a fresh PyBullet DIRECT client (the table, the objects as boxes textured with ArUco
markers on their top and side faces, a few markers lying on the table that fix the world frame;
no robot, as in a video of a person's hands that leave the blocks in view), and renders every
``/tf`` sample with TinyRenderer at 640×480. Beside the images it writes what a person would
have to write for a real capture: ``camera.yaml`` (the intrinsics that match the projection,
without the camera's pose, which capture finds from the table markers) and ``markers.yaml``
(which marker sits where), and it returns the ground truth: each object's pose at each frame and
whether each of its markers could be seen.

The files are written with the capture's own writers
(:meth:`~dominfer.ingest.capture.camera.Camera.to_yaml`,
:meth:`~dominfer.ingest.scene.scene_file.SceneFile.to_yaml`), so they are what capture reads.

This module imports PyBullet; nothing in :mod:`dominfer.ingest` imports it, so real logs still
ingest without the simulator: import it where test data is made.

Textures: PyBullet maps a texture over the whole of a built-in box, so each object is an OBJ
cube written to the output folder, with texture coordinates that put one tile of a 3×2 atlas on
each face; the marker frames of markers.yaml come from the same face table as the OBJ.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
import pybullet as p
from numpy.typing import NDArray

from dominfer.atomic import atomic_path, atomic_write_text
from dominfer.errors import IngestError
from dominfer.ingest.capture.camera import Camera
from dominfer.ingest.scene.scene_file import Marker, SceneEntry, SceneFile
from dominfer.log_format import (
    GRIPPER_FRAME,
    SCENE_METADATA,
    TF_TOPIC,
    SceneInfo,
    SceneObject,
    decode_frame_transforms,
)
from dominfer.logic.geometry import Pose

# Faces of a box: (name, outward normal axis, marker right axis, marker up axis), in the
# object frame. The marker frame is OpenCV's: x right, y up as printed, z out of the face.
FACES: tuple[tuple[str, tuple[int, ...], tuple[int, ...], tuple[int, ...]], ...] = (
    ("top", (0, 0, 1), (1, 0, 0), (0, 1, 0)),
    ("bottom", (0, 0, -1), (1, 0, 0), (0, -1, 0)),
    ("front", (1, 0, 0), (0, 1, 0), (0, 0, 1)),
    ("back", (-1, 0, 0), (0, -1, 0), (0, 0, 1)),
    ("left", (0, 1, 0), (-1, 0, 0), (0, 0, 1)),
    ("right", (0, -1, 0), (1, 0, 0), (0, 0, 1)),
)
_TILE_PX = 256  # texture pixels per face
_ATLAS_COLUMNS = 3


@dataclass(frozen=True)
class RenderCamera:
    """A pinhole camera of the renderer: where it looks from and at, and its image.

    ``fov_y_deg`` is the vertical field of view; pixels are square, the principal point is the
    image centre.
    """

    eye: tuple[float, float, float] = (1.03, -0.05, 0.67)
    target: tuple[float, float, float] = (0.58, -0.05, 0.02)
    fov_y_deg: float = 45.0
    width: int = 640
    height: int = 480
    near: float = 0.02
    far: float = 5.0
    # Render at this many times the resolution and shrink with area averaging: edges then
    # blend into their neighbours as on a real sensor, not in TinyRenderer's hard steps.
    supersample: int = 2

    def __post_init__(self) -> None:
        if not 1.0 < self.fov_y_deg < 170.0:
            raise IngestError(f"fov_y_deg must lie in (1, 170), got {self.fov_y_deg}")
        if self.width < 16 or self.height < 16:
            raise IngestError(
                f"image must be at least 16×16 pixels, got {self.width}×{self.height}"
            )
        if not 1 <= self.supersample <= 4:
            raise IngestError(f"supersample must lie in 1..4, got {self.supersample}")
        if np.linalg.norm(np.subtract(self.target, self.eye)) < 1e-6:
            raise IngestError("the camera's eye and target coincide")

    @property
    def focal(self) -> float:
        """Focal length in pixels (both axes)."""
        return (self.height / 2) / math.tan(math.radians(self.fov_y_deg) / 2)

    def intrinsics(self) -> NDArray[np.float64]:
        """The OpenCV matrix K of the rendered images (pixel centres at integer coordinates).

        The principal point is where TinyRenderer puts the optical axis: column ``W / 2`` and
        row ``H / 2 - 1`` of its ``W × H`` image (it maps NDC to pixel corners and flips rows as
        ``H - 1 - y``), measured from the centroids of rendered spheres to 0.1 px; an image
        rendered ``s`` times larger and shrunk by area averaging maps pixel ``u`` of the large
        one to ``(u + 0.5) / s - 0.5``.
        """
        f, s = self.focal, self.supersample
        cx = (self.width * s / 2 + 0.5) / s - 0.5
        cy = (self.height * s / 2 - 1.0 + 0.5) / s - 0.5
        return np.array([[f, 0.0, cx], [0.0, f, cy], [0.0, 0.0, 1.0]])

    def enlarged(self) -> RenderCamera:
        """The camera TinyRenderer renders with: ``supersample`` times the resolution."""
        s = self.supersample
        return replace(self, width=self.width * s, height=self.height * s, supersample=1)

    def world_from_camera(self) -> NDArray[np.float64]:
        """The 4×4 pose of the OpenCV camera frame (x right, y down, z forward) in the world."""
        forward = np.subtract(self.target, self.eye).astype(np.float64)
        forward /= np.linalg.norm(forward)
        right = np.cross(forward, [0.0, 0.0, 1.0])
        if np.linalg.norm(right) < 1e-6:  # looking straight down: image up is world +x
            right = np.cross(forward, [1.0, 0.0, 0.0])
        right /= np.linalg.norm(right)
        down = np.cross(forward, right)
        t = np.eye(4)
        t[:3, 0], t[:3, 1], t[:3, 2], t[:3, 3] = right, down, forward, self.eye
        return t

    def project(self, points: NDArray[np.float64]) -> NDArray[np.float64]:
        """Pixel coordinates ``(n, 2)`` of world points ``(n, 3)`` (NaN behind the camera)."""
        t = self.world_from_camera()
        local = (np.asarray(points, dtype=np.float64) - t[:3, 3]) @ t[:3, :3]
        z = local[:, 2:3]
        uv = (local[:, :2] / np.where(z > 1e-9, z, np.nan)) @ self.intrinsics()[:2, :2].T
        return uv + self.intrinsics()[:2, 2]

    def _matrices(self) -> tuple[list[float], list[float]]:
        up = self.world_from_camera()[:3, 1] * -1.0
        view = p.computeViewMatrix(list(self.eye), list(self.target), up.tolist())
        proj = p.computeProjectionMatrixFOV(
            self.fov_y_deg, self.width / self.height, self.near, self.far
        )
        return list(view), list(proj)

    def looking_at(
        self, points: NDArray[np.float64], margin_px: float = 24.0, tolerance: float = 0.002
    ) -> RenderCamera:
        """This camera moved along its line of sight, aimed at the centre of ``points``' box, as
        close as it can be with every point at least ``margin_px`` inside the image."""
        pts = np.asarray(points, dtype=np.float64)
        centre = (pts.min(axis=0) + pts.max(axis=0)) / 2
        direction = np.subtract(self.eye, self.target)
        direction /= np.linalg.norm(direction)

        def fits(distance: float) -> bool:
            cam = RenderCamera(
                tuple(centre + direction * distance),
                tuple(centre),
                self.fov_y_deg,
                self.width,
                self.height,
                self.near,
                self.far,
                self.supersample,
            )
            uv = cam.project(pts)
            return bool(
                np.all(np.isfinite(uv))
                and np.all(uv >= margin_px)
                and np.all(uv[:, 0] <= self.width - margin_px)
                and np.all(uv[:, 1] <= self.height - margin_px)
            )

        low, high = 0.05, 0.5
        while not fits(high):
            high *= 2
            if high > 100:
                raise IngestError("no camera distance shows every point: widen the field of view")
        while high - low > tolerance:
            mid = (low + high) / 2
            low, high = (low, mid) if fits(mid) else (mid, high)
        eye = centre + direction * high
        return RenderCamera(
            (float(eye[0]), float(eye[1]), float(eye[2])),
            (float(centre[0]), float(centre[1]), float(centre[2])),
            self.fov_y_deg,
            self.width,
            self.height,
            self.near,
            self.far,
            self.supersample,
        )


@dataclass(frozen=True)
class RenderConfig:
    """What the renderer puts in the scene and how it writes the images."""

    # The camera; its eye-to-target direction is kept and it is moved to fit the demo when
    # ``fit_camera`` is set.
    camera: RenderCamera = field(default_factory=RenderCamera)
    fit_camera: bool = True
    # OpenCV ArUco dictionary of the markers.
    dictionary: str = "DICT_4X4_50"
    # Marker side over the face side (the rest is the white margin the detector needs).
    marker_ratio: float = 0.8
    # Faces that carry a marker (names of FACES); object markers get ids from first_object_id.
    faces: tuple[str, ...] = ("top", "front", "back", "left", "right")
    first_object_id: int = 10
    # World markers lying on the table, ids 0, 1, …, at the corners of the demo's area.
    world_marker_size: float = 0.06
    world_markers: int = 4
    # Light direction (towards the light) for TinyRenderer's diffuse shading.
    light_direction: tuple[float, float, float] = (0.4, -0.3, 1.0)

    def __post_init__(self) -> None:
        if not 0.2 <= self.marker_ratio <= 0.95:
            raise IngestError(f"marker_ratio must lie in [0.2, 0.95], got {self.marker_ratio}")
        known = {f[0] for f in FACES}
        bad = sorted(set(self.faces) - known)
        if bad:
            raise IngestError(f"unknown face(s) {bad} (faces: {', '.join(sorted(known))})")
        if not 0 <= self.world_markers <= 4:
            raise IngestError(f"world_markers must lie in 0..4, got {self.world_markers}")


@dataclass(frozen=True)
class MarkerTruth:
    """Where one rendered marker is: its owner (an object or ``world``), id, side and pose of the
    marker frame in the owner's frame."""

    owner: str
    id: int
    size: float
    pose: Pose
    face: str


@dataclass(frozen=True)
class RenderedDemo:
    """What :func:`render_demo` wrote and the ground truth it rendered.

    ``times_ns[i]`` is frame ``i``'s time; ``poses[i]`` each object's world pose there (box
    centre, xyzw); ``visible[i]`` the ids of the markers fully in view and not hidden at frame
    ``i``; ``frames`` the image files (or the video) and ``timestamps`` the file of frame times.
    """

    folder: Path
    frames: tuple[Path, ...]
    video: Path | None
    camera_file: Path
    markers_file: Path
    timestamps: Path
    camera: RenderCamera
    markers: tuple[MarkerTruth, ...]
    times_ns: tuple[int, ...]
    poses: tuple[Mapping[str, Pose], ...]
    visible: tuple[frozenset[int], ...]

    def object_visible(self, frame: int, name: str) -> bool:
        """Whether at least one marker of object ``name`` is visible at ``frame``."""
        ids = {m.id for m in self.markers if m.owner == name}
        return bool(ids & self.visible[frame])


def read_ground_truth(log: str | Path) -> tuple[SceneInfo, list[tuple[int, dict[str, Pose]]]]:
    """The scene and the ``/tf`` samples of a dominfer log (time, object → world pose); the
    arm's own ``/tf`` messages (its links, in their parents' frames) are not samples."""
    from mcap.reader import make_reader
    from mcap_protobuf.decoder import DecoderFactory

    path = Path(log)
    if not path.is_file():
        raise IngestError(f"{path}: no such log")
    samples: list[tuple[int, dict[str, Pose]]] = []
    with path.open("rb") as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        metadata = {m.name: dict(m.metadata) for m in reader.iter_metadata()}
        if SCENE_METADATA not in metadata:
            raise IngestError(f"{path}: no {SCENE_METADATA} metadata record")
        scene = SceneInfo.from_metadata(metadata[SCENE_METADATA])
        tracked = {*scene.names, GRIPPER_FRAME}
        for _, _, message, decoded in reader.iter_decoded_messages(topics=[TF_TOPIC]):
            poses = {t.child: t.pose for t in decode_frame_transforms(decoded)}
            if tracked.intersection(poses):
                samples.append((int(message.log_time), poses))
    if not samples:
        raise IngestError(f"{path}: no {TF_TOPIC} samples to render")
    return scene, samples


def render_demo(
    log: str | Path,
    out_dir: str | Path,
    config: RenderConfig | None = None,
    *,
    every: int = 1,
    video: bool = False,
    depth: bool = False,
) -> RenderedDemo:
    """Render every ``every``-th ``/tf`` sample of the log at ``log`` into ``out_dir``.

    Writes ``frames/<index>.png`` and ``frames/timestamps.txt`` (one frame time in integer
    nanoseconds per line) or, with ``video``, ``demo.avi`` (lossless FFV1) and
    ``timestamps.txt`` beside it, and ``camera.yaml``,
    ``markers.yaml`` and the textures and OBJ meshes of the objects (``assets/<name>.obj``,
    centred on the box, which markers.yaml may name as ``mesh``). With ``depth`` it also writes
    ``depth/<index>.png``: the distance along the optical axis in millimetres, 16-bit, as a
    depth camera registered to the colour camera delivers it (0 where nothing is in range).
    """
    import cv2

    cfg = config or RenderConfig()
    if every < 1:
        raise IngestError(f"every must be at least 1, got {every}")
    scene, samples = read_ground_truth(log)
    samples = samples[::every]
    folder = Path(out_dir)
    folder.mkdir(parents=True, exist_ok=True)
    movables = [o for o in scene.objects if not o.fixture]
    fixed = {o.name: o for o in scene.objects if o.fixture}
    area = _demo_area(movables, samples)
    world_markers = _world_markers(area, cfg)
    camera = cfg.camera
    if cfg.fit_camera:
        corners = [np.asarray(m.pose[0]) + d for m in world_markers for d in _square(m.size)]
        points = np.vstack([area, *corners]) if corners else area
        camera = camera.looking_at(points)

    client = p.connect(p.DIRECT)
    if client < 0:
        raise IngestError("could not start a PyBullet DIRECT client for rendering")
    try:
        bodies, markers = _build_scene(client, folder, scene, world_markers, samples[0][1], cfg)
        big = camera.enlarged()
        view, proj = big._matrices()
        frames: list[Path] = []
        poses: list[dict[str, Pose]] = []
        visible: list[frozenset[int]] = []
        last: dict[str, Pose] = {}
        writer = None
        video_path = folder / "demo.avi" if video else None
        if video_path is not None:
            fourcc = cv2.VideoWriter_fourcc(*"FFV1")  # type: ignore[attr-defined]
            fps = 1e9 / max(1, samples[1][0] - samples[0][0]) if len(samples) > 1 else 10.0
            writer = cv2.VideoWriter(str(video_path), fourcc, fps, (camera.width, camera.height))
            if not writer.isOpened():
                raise IngestError(f"{video_path}: OpenCV cannot write an FFV1 video here")
        else:
            (folder / "frames").mkdir(exist_ok=True)
        if depth:
            (folder / "depth").mkdir(exist_ok=True)
        for sub in ("frames", "depth"):  # frames of an earlier rendering into this folder
            for stale in (folder / sub).glob("[0-9][0-9][0-9][0-9][0-9][0-9].png"):
                stale.unlink()
        for index, (_, sample) in enumerate(samples):
            last.update({k: v for k, v in sample.items() if k in bodies})
            for name, body in bodies.items():
                if name in last:
                    pos, quat = last[name]
                    p.resetBasePositionAndOrientation(body, pos, quat, physicsClientId=client)
            _, _, rgba, zbuffer, seg = p.getCameraImage(
                big.width,
                big.height,
                view,
                proj,
                lightDirection=list(cfg.light_direction),
                shadow=0,
                renderer=p.ER_TINY_RENDERER,
                physicsClientId=client,
            )
            rgb = np.asarray(rgba, dtype=np.uint8).reshape(big.height, big.width, 4)
            bgr = cv2.cvtColor(rgb[:, :, :3], cv2.COLOR_RGB2BGR)
            if big.width != camera.width:
                bgr = cv2.resize(bgr, (camera.width, camera.height), interpolation=cv2.INTER_AREA)
            segmentation = np.asarray(seg).reshape(big.height, big.width)
            if depth:
                _write_depth(folder / "depth" / f"{index:06d}.png", zbuffer, big, camera)
            poses.append({n: last[n] for n in (o.name for o in movables) if n in last})
            visible.append(_visible(big, markers, bodies, last, fixed, segmentation))
            if writer is not None:
                writer.write(bgr)
            else:
                frame = folder / "frames" / f"{index:06d}.png"
                if not cv2.imwrite(str(frame), bgr):
                    raise IngestError(f"{frame}: could not write the image")
                frames.append(frame)
        if writer is not None:
            writer.release()
    finally:
        p.disconnect(client)

    times = tuple(t for t, _ in samples)
    timestamps = (folder if video_path is not None else folder / "frames") / "timestamps.txt"
    atomic_write_text(timestamps, "".join(f"{t}\n" for t in times))
    camera_file = folder / "camera.yaml"
    atomic_write_text(camera_file, render_camera(camera).to_yaml())
    markers_file = folder / "markers.yaml"
    fixtures = {n: samples[0][1][n] for n in fixed if n in samples[0][1]}
    layout = render_layout(scene, markers, cfg.dictionary, fixtures)
    atomic_write_text(markers_file, layout.to_yaml())
    return RenderedDemo(
        folder,
        tuple(frames),
        video_path,
        camera_file,
        markers_file,
        timestamps,
        camera,
        tuple(markers),
        times,
        tuple(poses),
        tuple(visible),
    )


# --- the scene ---------------------------------------------------------------------------------


def _demo_area(
    movables: Sequence[SceneObject], samples: Sequence[tuple[int, Mapping[str, Pose]]]
) -> NDArray[np.float64]:
    """The corners of every movable object's box at every sample, as points ``(n, 3)``."""
    names = {o.name: o for o in movables}
    points = []
    for _, sample in samples:
        for name, (pos, _) in sample.items():
            if name in names:
                half = np.asarray(names[name].size) / 2
                points.append(np.asarray(pos) + half * [1, 1, 1])
                points.append(np.asarray(pos) - half * [1, 1, 1])
    if not points:
        raise IngestError("the log has no poses of movable objects to render")
    return np.vstack(points)


def _square(size: float) -> list[NDArray[np.float64]]:
    h = size / 2
    return [np.array([sx * h, sy * h, 0.0]) for sx in (-1, 1) for sy in (-1, 1)]


def _world_markers(area: NDArray[np.float64], cfg: RenderConfig) -> list[MarkerTruth]:
    """Markers on the table top at the corners of the demo's area, clear of the objects."""
    gap = 0.02 + cfg.world_marker_size / 2
    low, high = area.min(axis=0)[:2] - gap, area.max(axis=0)[:2] + gap
    corners = [(low[0], low[1]), (high[0], high[1]), (low[0], high[1]), (high[0], low[1])]
    out = []
    for i, (x, y) in enumerate(corners[: cfg.world_markers]):
        pose: Pose = ((float(x), float(y), 0.001), (0.0, 0.0, 0.0, 1.0))
        out.append(MarkerTruth("world", i, cfg.world_marker_size, pose, "top"))
    return out


def _face_frames(
    size: Sequence[float],
) -> dict[str, tuple[NDArray[np.float64], NDArray[np.float64], float, float]]:
    """Per face: centre, rotation (columns right, up, normal), width and height."""
    half = np.asarray(size, dtype=np.float64) / 2
    out = {}
    for name, normal, right, up in FACES:
        n, r, u = (np.asarray(v, dtype=np.float64) for v in (normal, right, up))
        out[name] = (
            n * half,
            np.column_stack([r, u, n]),
            float(2 * abs(r @ half)),
            float(2 * abs(u @ half)),
        )
    return out


def _write_box(
    folder: Path,
    stem: str,
    size: Sequence[float],
    marker_faces: Mapping[str, int],
    dictionary: str,
    ratio: float,
    color: Sequence[float],
) -> tuple[Path, Path, list[tuple[str, int, float, Pose]]]:
    """An OBJ box of ``size`` with a texture atlas: markers on ``marker_faces`` (face → id)."""
    import cv2

    faces = _face_frames(size)
    rows = math.ceil(len(FACES) / _ATLAS_COLUMNS)
    atlas = np.zeros((rows * _TILE_PX, _ATLAS_COLUMNS * _TILE_PX, 3), np.uint8)
    body = tuple(int(255 * c) for c in color[:3])[::-1]  # BGR
    aruco = cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, dictionary))
    lines = [f"mtllib {stem}.mtl", f"usemtl {stem}"]
    placed: list[tuple[str, int, float, Pose]] = []
    vertex = 1
    for index, (name, *_rest) in enumerate(FACES):
        centre, rotation, width, height = faces[name]
        col, row = index % _ATLAS_COLUMNS, index // _ATLAS_COLUMNS
        tile = atlas[row * _TILE_PX : (row + 1) * _TILE_PX, col * _TILE_PX : (col + 1) * _TILE_PX]
        if name in marker_faces:
            tile[:] = 255
            side = ratio * min(width, height)
            w_px = round(_TILE_PX * side / width)
            h_px = round(_TILE_PX * side / height)
            image = cv2.aruco.generateImageMarker(aruco, marker_faces[name], 240)
            image = cv2.resize(image, (w_px, h_px), interpolation=cv2.INTER_NEAREST)
            x0, y0 = (_TILE_PX - w_px) // 2, (_TILE_PX - h_px) // 2
            tile[y0 : y0 + h_px, x0 : x0 + w_px] = image[:, :, None]
            # the marker's centre sits off the face centre by the rounding of the pixel layout
            du = ((x0 + w_px / 2) / _TILE_PX - 0.5) * width
            dv = (0.5 - (y0 + h_px / 2) / _TILE_PX) * height
            side_u, side_v = w_px / _TILE_PX * width, h_px / _TILE_PX * height
            origin = centre + rotation[:, 0] * du + rotation[:, 1] * dv
            pos = (float(origin[0]), float(origin[1]), float(origin[2]))
            placed.append(
                (name, marker_faces[name], (side_u + side_v) / 2, (pos, _quaternion(rotation)))
            )
        else:
            tile[:] = body
        right, up = rotation[:, 0] * width / 2, rotation[:, 1] * height / 2
        corners = [
            centre - right + up,
            centre + right + up,
            centre + right - up,
            centre - right - up,
        ]
        # texture corners: top-left, top-right, bottom-right, bottom-left of the tile
        u0, u1 = col / _ATLAS_COLUMNS, (col + 1) / _ATLAS_COLUMNS
        v_top, v_bottom = 1 - row / rows, 1 - (row + 1) / rows
        uvs = [(u0, v_top), (u1, v_top), (u1, v_bottom), (u0, v_bottom)]
        for c in corners:
            lines.append(f"v {c[0]:.6f} {c[1]:.6f} {c[2]:.6f}")
        for u, v in uvs:
            lines.append(f"vt {u:.6f} {v:.6f}")
        out_normal = rotation[:, 2]
        lines.append(f"vn {out_normal[0]:.1f} {out_normal[1]:.1f} {out_normal[2]:.1f}")
        vn = index + 1
        i0, i1, i2, i3 = (vertex + k for k in range(4))
        lines.append(f"f {i0}/{i0}/{vn} {i3}/{i3}/{vn} {i2}/{i2}/{vn}")
        lines.append(f"f {i0}/{i0}/{vn} {i2}/{i2}/{vn} {i1}/{i1}/{vn}")
        vertex += 4
    texture = folder / f"{stem}.png"
    if not cv2.imwrite(str(texture), atlas):
        raise IngestError(f"{texture}: could not write the texture")
    (folder / f"{stem}.mtl").write_text(
        f"newmtl {stem}\nKa 1 1 1\nKd 1 1 1\nmap_Kd {stem}.png\n", encoding="utf-8"
    )
    mesh = folder / f"{stem}.obj"
    with atomic_path(mesh) as tmp:
        tmp.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return mesh, texture, placed


def _textured_body(client: int, mesh: Path, texture: Path, pose: Pose) -> int:
    visual = p.createVisualShape(
        p.GEOM_MESH, fileName=str(mesh), meshScale=[1, 1, 1], physicsClientId=client
    )
    if visual < 0:
        raise IngestError(f"{mesh}: PyBullet could not load the mesh")
    body = int(
        p.createMultiBody(
            baseMass=0,
            baseVisualShapeIndex=visual,
            basePosition=list(pose[0]),
            baseOrientation=list(pose[1]),
            physicsClientId=client,
        )
    )
    tex = p.loadTexture(str(texture), physicsClientId=client)
    if tex < 0:
        raise IngestError(f"{texture}: PyBullet could not load the texture")
    p.changeVisualShape(
        body, -1, textureUniqueId=tex, rgbaColor=[1, 1, 1, 1], physicsClientId=client
    )
    return body


def _build_scene(
    client: int,
    folder: Path,
    scene: SceneInfo,
    world_markers: Sequence[MarkerTruth],
    first: Mapping[str, Pose],
    cfg: RenderConfig,
) -> tuple[dict[str, int], list[MarkerTruth]]:
    """The bodies (object name → body id, world markers as ``world<i>``) and every marker."""
    bodies: dict[str, int] = {}
    markers: list[MarkerTruth] = []
    assets = folder / "assets"
    assets.mkdir(exist_ok=True)
    next_id = cfg.first_object_id
    for obj in scene.objects:
        pose = first.get(obj.name, ((0.0, 0.0, -10.0), (0.0, 0.0, 0.0, 1.0)))
        color = obj.color or (0.7, 0.7, 0.7, 1.0)
        if obj.fixture:
            half = [s / 2 for s in obj.size]
            visual = p.createVisualShape(
                p.GEOM_BOX, halfExtents=half, rgbaColor=list(color), physicsClientId=client
            )
            bodies[obj.name] = int(
                p.createMultiBody(
                    baseMass=0,
                    baseVisualShapeIndex=visual,
                    basePosition=list(pose[0]),
                    baseOrientation=list(pose[1]),
                    physicsClientId=client,
                )
            )
            continue
        faces = {f: next_id + i for i, f in enumerate(cfg.faces)}
        next_id += len(cfg.faces)
        mesh, texture, placed = _write_box(
            assets, obj.name, obj.size, faces, cfg.dictionary, cfg.marker_ratio, color
        )
        bodies[obj.name] = _textured_body(client, mesh, texture, pose)
        markers.extend(MarkerTruth(obj.name, i, s, pm, f) for f, i, s, pm in placed)
    for k, marker in enumerate(world_markers):
        plate = (marker.size / cfg.marker_ratio,) * 2 + (0.002,)
        mesh, texture, placed = _write_box(
            assets,
            f"world{k}",
            plate,
            {"top": marker.id},
            cfg.dictionary,
            cfg.marker_ratio,
            (1.0, 1.0, 1.0, 1.0),
        )
        (x, y, _), quat = marker.pose
        centre: Pose = ((x, y, marker.pose[0][2] - plate[2] / 2), quat)
        bodies[f"world{k}"] = _textured_body(client, mesh, texture, centre)
        _, _, side, (offset, _) = placed[0]
        top = (x + offset[0], y + offset[1], centre[0][2] + offset[2])
        markers.append(MarkerTruth("world", marker.id, side, (top, quat), "top"))
    return bodies, markers


def _visible(
    camera: RenderCamera,
    markers: Sequence[MarkerTruth],
    bodies: Mapping[str, int],
    poses: Mapping[str, Pose],
    fixed: Mapping[str, SceneObject],
    segmentation: NDArray[np.int_],
) -> frozenset[int]:
    """Ids of the markers whose corners are in the image, facing the camera and not hidden
    (the object's own body is seen at points just inside each corner and at the centre)."""
    eye = np.asarray(camera.eye)
    seen = set()
    for m in markers:
        if m.owner == "world":
            body = next((b for n, b in bodies.items() if n.startswith("world")), None)
            t_world = np.eye(4)
            bodies_ok: set[int] = {b for n, b in bodies.items() if n.startswith("world")}
        else:
            if m.owner not in poses:
                continue
            body = bodies[m.owner]
            t_world = _matrix(poses[m.owner])
            bodies_ok = {body}
        if body is None:
            continue
        t = t_world @ _matrix(m.pose)
        centre, normal = t[:3, 3], t[:3, 2]
        if normal @ (eye - centre) <= 0.2 * np.linalg.norm(eye - centre):  # under ~78° off
            continue
        h = m.size / 2 * 0.85
        local = np.array([[-h, h, 0], [h, h, 0], [h, -h, 0], [-h, -h, 0], [0, 0, 0]], float)
        points = local @ t[:3, :3].T + t[:3, 3]
        uv = camera.project(points)
        if not np.all(np.isfinite(uv)):
            continue
        px = np.round(uv).astype(int)
        inside = (
            (px[:, 0] >= 2)
            & (px[:, 0] < camera.width - 2)
            & (px[:, 1] >= 2)
            & (px[:, 1] < camera.height - 2)
        )
        if not inside.all():
            continue
        ids = segmentation[px[:, 1], px[:, 0]] & ((1 << 24) - 1)
        if all(int(i) in bodies_ok for i in ids):
            seen.add(m.id)
    del fixed
    return frozenset(seen)


def _write_depth(path: Path, zbuffer: object, big: RenderCamera, camera: RenderCamera) -> None:
    """The OpenGL depth buffer of ``big`` as metric depth in mm at ``camera``'s resolution."""
    import cv2

    d = np.asarray(zbuffer, dtype=np.float64).reshape(big.height, big.width)
    z = big.far * big.near / (big.far - (big.far - big.near) * d)
    z[d >= 1.0] = 0.0
    # the large pixel nearest each small pixel's centre (no blending across depth edges)
    s = camera.supersample
    z = z[s // 2 :: s, s // 2 :: s][: camera.height, : camera.width]
    millimetres = np.clip(np.round(z * 1000), 0, 65535).astype(np.uint16)
    if not cv2.imwrite(str(path), millimetres):
        raise IngestError(f"{path}: could not write the depth image")


def _matrix(pose: Pose) -> NDArray[np.float64]:
    """The 4×4 transform of a pose (position, quaternion xyzw)."""
    t = np.eye(4)
    t[:3, :3] = np.asarray(p.getMatrixFromQuaternion(list(pose[1]))).reshape(3, 3)
    t[:3, 3] = pose[0]
    return t


def _quaternion(r: NDArray[np.float64]) -> tuple[float, float, float, float]:
    """The quaternion (x, y, z, w) of a rotation matrix whose axes are signed unit vectors."""
    w = math.sqrt(max(0.0, 1 + r[0, 0] + r[1, 1] + r[2, 2])) / 2
    x = math.copysign(math.sqrt(max(0.0, 1 + r[0, 0] - r[1, 1] - r[2, 2])) / 2, r[2, 1] - r[1, 2])
    y = math.copysign(math.sqrt(max(0.0, 1 - r[0, 0] + r[1, 1] - r[2, 2])) / 2, r[0, 2] - r[2, 0])
    z = math.copysign(math.sqrt(max(0.0, 1 - r[0, 0] - r[1, 1] + r[2, 2])) / 2, r[1, 0] - r[0, 1])
    n = math.sqrt(w * w + x * x + y * y + z * z)
    return (x / n, y / n, z / n, w / n)


# --- the files a person would write ------------------------------------------------------------


def render_camera(camera: RenderCamera) -> Camera:
    """The capture's :class:`Camera` of the rendered images: intrinsics, no distortion, no pose
    (capture finds it from the table markers)."""
    return Camera(camera.intrinsics(), np.zeros(5), camera.width, camera.height)


def render_layout(
    scene: SceneInfo,
    markers: Iterable[MarkerTruth],
    dictionary: str,
    fixtures: Mapping[str, Pose] | None = None,
) -> SceneFile:
    """The marker layout of the rendered scene: world markers, objects and their markers, and
    the fixed pose of each fixture in ``fixtures`` (the table: it carries no marker)."""
    by_owner: dict[str, list[Marker]] = {}
    for m in markers:
        by_owner.setdefault(m.owner, []).append(Marker(m.id, m.size, m.pose))
    objects = tuple(
        SceneEntry(obj, tuple(by_owner.get(obj.name, ())), pose=(fixtures or {}).get(obj.name))
        for obj in scene.objects
    )
    return SceneFile(
        objects, scene.task, dictionary=dictionary, world=tuple(by_owner.get("world", ()))
    )
