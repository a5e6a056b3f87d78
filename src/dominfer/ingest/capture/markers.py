"""Which ArUco markers sit where: markers.yaml, the scene of a marker capture.

markers.yaml (or .json)::

    dictionary: DICT_4X4_50          # an OpenCV predefined ArUco dictionary
    task: stacking                   # optional, stored in the scene metadata
    world:                           # markers fixed on the table (or a board): the world frame
      - {id: 0, size: 0.08, position: [0.45, 0.25, 0.0], rpy_deg: [0, 0, 0]}
    objects:
      - name: block0
        type: block
        size: [0.04, 0.04, 0.04]     # box extent in the object frame, metres; or a mesh:
        mesh: meshes/block0.obj      # OBJ/PLY/STL, size from it (relative to this file)
        markers:
          - {id: 10, size: 0.032, position: [0, 0, 0.02]}          # on the top face
          - {id: 11, size: 0.032, position: [0.02, 0, 0], rpy_deg: [90, 0, 90]}
      - name: table                  # a fixture without markers: its pose is given
        type: table
        size: [0.9, 1.2, 0.05]
        fixture: true
        pose: {position: [0.6, 0.0, -0.025]}

A marker's ``size`` is the side of its black square (without the white margin); its pose
(``position`` and ``quaternion`` or ``rpy_deg``) is that of the marker frame in the object frame
(or in the world, for world markers). The marker frame is OpenCV's: origin at the square's centre,
x to the right and y up as the marker is printed, z out of the face. The object frame is the
centre of the object's box, which is what dominfer's classifiers take an object's pose to be.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from dominfer.errors import IngestError
from dominfer.ingest.capture.camera import read_pose
from dominfer.ingest.capture.config_files import check_keys, expect_map, expect_numbers, read_config
from dominfer.log_format import SceneInfo, SceneObject
from dominfer.logic.geometry import Pose

IDENTITY: Pose = ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0))


@dataclass(frozen=True)
class Marker:
    """One square ArUco marker: its id, side length (metres) and pose in its parent frame."""

    id: int
    size: float
    pose: Pose = IDENTITY

    def __post_init__(self) -> None:
        if isinstance(self.id, bool) or not isinstance(self.id, int) or self.id < 0:
            raise IngestError(f"marker id must be a whole number ≥ 0, got {self.id!r}")
        if not (isinstance(self.size, int | float) and 0 < self.size < 10):
            raise IngestError(
                f"marker {self.id}: size must be a side length in metres, got {self.size!r}"
            )

    def corners(self) -> np.ndarray:
        """The 4 corners in the marker frame, in ArUco's order: top-left, top-right,
        bottom-right, bottom-left (what ``SOLVEPNP_IPPE_SQUARE`` expects)."""
        h = self.size / 2
        return np.array([[-h, h, 0.0], [h, h, 0.0], [h, -h, 0.0], [-h, -h, 0.0]])

    def corners_in_parent(self) -> np.ndarray:
        """The 4 corners in the parent frame (object or world), same order."""
        from dominfer.ingest.capture.rigid import pose_to_matrix

        t = pose_to_matrix(self.pose)
        return self.corners() @ t[:3, :3].T + t[:3, 3]


@dataclass(frozen=True)
class TrackedObject:
    """One object of the scene, with the markers on it (none for a fixture posed by hand).

    ``box_offset`` is the position of the box centre in the mesh's frame when the size came
    from a mesh whose origin is not its box centre (zero otherwise); ``pose`` is the fixed world
    pose of a fixture without markers.
    """

    scene: SceneObject
    markers: tuple[Marker, ...] = ()
    mesh: Path | None = None
    pose: Pose | None = None

    @property
    def name(self) -> str:
        """The object's name, its frame on /tf."""
        return self.scene.name


@dataclass(frozen=True)
class MarkerLayout:
    """All of markers.yaml: the dictionary, the world markers and the objects."""

    dictionary: str
    world: tuple[Marker, ...]
    objects: tuple[TrackedObject, ...]
    task: str | None = None
    source: str = "markers.yaml"

    def __post_init__(self) -> None:
        seen: dict[int, str] = {}
        for owner, marker in [("world", m) for m in self.world] + [
            (o.name, m) for o in self.objects for m in o.markers
        ]:
            if marker.id in seen:
                raise IngestError(
                    f"{self.source}: marker id {marker.id} is used twice "
                    f"({seen[marker.id]} and {owner}); every marker needs its own id"
                )
            seen[marker.id] = owner
        dictionary_size(self.dictionary, self.source, max(seen, default=0))
        names = [o.name for o in self.objects]
        if len(set(names)) != len(names):
            raise IngestError(f"{self.source}: an object name is listed twice: {names}")

    def owner(self) -> dict[int, str]:
        """Marker id → the object it sits on, or ``world``."""
        out = {m.id: "world" for m in self.world}
        out.update({m.id: o.name for o in self.objects for m in o.markers})
        return out

    def scene_info(self, extra: Mapping[str, str] | None = None) -> SceneInfo:
        """The ``dominfer.scene`` metadata of the capture."""
        return SceneInfo(tuple(o.scene for o in self.objects), self.task, None, dict(extra or {}))

    def tracked(self) -> tuple[TrackedObject, ...]:
        """The objects that carry markers."""
        return tuple(o for o in self.objects if o.markers)


def dictionary_size(name: str, source: str, largest_id: int) -> int:
    """The number of markers in the OpenCV dictionary ``name``; IngestError for an unknown one
    or one too small for ``largest_id``."""
    import cv2

    known = sorted(n for n in dir(cv2.aruco) if n.startswith("DICT_"))
    if not isinstance(name, str) or name not in known:
        raise IngestError(
            f"{source}: unknown ArUco dictionary {name!r} (known: {', '.join(known)})"
        )
    size = int(cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, name)).bytesList.shape[0])
    if largest_id >= size:
        raise IngestError(
            f"{source}: marker id {largest_id} is not in {name}, which has ids 0..{size - 1}"
        )
    return size


def _marker(value: object, where: str) -> Marker:
    data = expect_map(value, where)
    check_keys(data, {"id", "size", "position", "quaternion", "rpy_deg"}, where)
    for key in ("id", "size"):
        if key not in data:
            raise IngestError(f"{where}: a marker needs '{key}'")
    marker_id = data["id"]
    if isinstance(marker_id, float) and marker_id.is_integer():
        marker_id = int(marker_id)
    size = expect_numbers(data["size"], 1, f"{where}: size")[0]
    pose = read_pose({k: v for k, v in data.items() if k not in ("id", "size")}, where)
    try:
        return Marker(marker_id, size, pose)
    except IngestError as exc:
        raise IngestError(f"{where}: {exc}") from None


def _object(value: object, where: str, folder: Path, require_markers: bool) -> TrackedObject:
    from dominfer.ingest.capture.geometry import mesh_geometry

    known = {"name", "type", "size", "mesh", "color", "fixture", "pose", "markers"}
    data = expect_map(value, where)
    check_keys(data, known, where)
    for key in ("name", "type"):
        if not isinstance(data.get(key), str):
            raise IngestError(f"{where}: an object needs a '{key}' (a name)")
    where = f"{where} ({data['name']})"
    mesh = None
    box_offset = np.zeros(3)
    if "mesh" in data:
        if not isinstance(data["mesh"], str):
            raise IngestError(f"{where}: mesh must be a file name, got {data['mesh']!r}")
        mesh = (folder / data["mesh"]).resolve()
        geometry = mesh_geometry(mesh)
        size = list(geometry.extents)
        box_offset = np.asarray(geometry.center)
        if "size" in data:
            raise IngestError(f"{where}: give size or mesh, not both (the mesh gives the size)")
    elif "size" in data:
        size = expect_numbers(data["size"], 3, f"{where}: size")
    else:
        raise IngestError(f"{where}: an object needs a size [x, y, z] in metres, or a mesh")
    color: tuple[float, float, float, float] | None = None
    if "color" in data:
        r, g, b, a = expect_numbers(data["color"], 4, f"{where}: color")
        color = (r, g, b, a)
    fixture = data.get("fixture", 0)
    if fixture not in (0, 1, "true", "false", True, False):
        raise IngestError(f"{where}: fixture must be true or false, got {fixture!r}")
    fixture = fixture in (1, "true", True)
    raw_markers = data.get("markers", [])
    if not isinstance(raw_markers, list):
        raise IngestError(f"{where}: markers must be a list")
    markers = tuple(_marker(m, f"{where} markers[{i}]") for i, m in enumerate(raw_markers))
    if np.any(box_offset):  # marker poses are given in the mesh frame: move them to the box's
        markers = tuple(
            Marker(m.id, m.size, (tuple(np.asarray(m.pose[0]) - box_offset), m.pose[1]))
            for m in markers
        )
    pose = read_pose(data["pose"], f"{where}: pose") if "pose" in data else None
    if require_markers and not markers and pose is None:
        raise IngestError(
            f"{where}: the object has no markers and no fixed pose; add markers, or "
            "'pose' for a fixture that never moves"
        )
    try:
        scene = SceneObject(data["name"], data["type"], (size[0], size[1], size[2]), color, fixture)
    except IngestError as exc:
        raise IngestError(f"{where}: {exc}") from None
    return TrackedObject(scene, markers, mesh, pose)


def load_markers(path: str | Path, *, require_markers: bool = True) -> MarkerLayout:
    """The marker layout in the YAML or JSON file at ``path`` (see the module docstring).

    With ``require_markers`` False (a scene file for tracker import) an object needs neither
    markers nor a fixed pose.
    """
    source = Path(path)
    data = read_config(source, "markers file")
    where = str(source)
    check_keys(data, {"dictionary", "world", "objects", "task"}, where)
    dictionary = data.get("dictionary", "DICT_4X4_50")
    world_raw: Any = data.get("world", [])
    objects_raw: Any = data.get("objects", [])
    if not isinstance(world_raw, list) or not isinstance(objects_raw, list):
        raise IngestError(f"{where}: 'world' and 'objects' must be lists")
    if not objects_raw:
        raise IngestError(f"{where}: no objects: list the objects of the scene under 'objects'")
    world = tuple(_marker(m, f"{where}: world[{i}]") for i, m in enumerate(world_raw))
    objects = tuple(
        _object(o, f"{where}: objects[{i}]", source.parent, require_markers)
        for i, o in enumerate(objects_raw)
    )
    task = data.get("task")
    if task is not None and not isinstance(task, str):
        raise IngestError(f"{where}: task must be a name, got {task!r}")
    return MarkerLayout(dictionary, world, objects, task, where)


def layout_to_yaml(layout: MarkerLayout) -> str:
    """The text of a markers.yaml file that :func:`load_markers` reads back as ``layout``.

    An object's size is written as numbers, also where it came from a mesh."""

    def pose_keys(pose: Pose) -> str:
        (x, y, z), q = pose
        return f"position: [{x!r}, {y!r}, {z!r}], quaternion: [{', '.join(map(repr, q))}]"

    def marker_line(m: Marker) -> str:
        return f"{{id: {m.id}, size: {m.size!r}, {pose_keys(m.pose)}}}"

    lines = [f"dictionary: {layout.dictionary}"]
    if layout.task is not None:
        lines.append(f"task: {layout.task}")
    lines.append("world:" if layout.world else "world: []")
    lines.extend(f"  - {marker_line(m)}" for m in layout.world)
    lines.append("objects:")
    for o in layout.objects:
        s = o.scene
        lines.append(f"  - name: {s.name}")
        lines.append(f"    type: {s.type}")
        lines.append(f"    size: [{', '.join(map(repr, s.size))}]")
        if s.color is not None:
            lines.append(f"    color: [{', '.join(map(repr, s.color))}]")
        lines.append(f"    fixture: {'true' if s.fixture else 'false'}")
        if o.pose is not None:
            lines.append(f"    pose: {{{pose_keys(o.pose)}}}")
        if o.markers:
            lines.append("    markers:")
            lines.extend(f"      - {marker_line(m)}" for m in o.markers)
    return "\n".join(lines) + "\n"
