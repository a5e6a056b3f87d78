"""The scene file: which objects a recording shows. One format for every command that needs one.

A log written by dominfer carries its scene in the ``dominfer.scene`` metadata record; a log from
elsewhere (a ROS 2 bag of a tracker, a pose table) does not, and neither does a capture before it
is made. The scene file says what the record would: each object's name (its frame), type and
size, and what no frame of the log says: where the fixtures stand that nothing tracks (the table).
``dominfer ingest``, ``viz``, ``infer``, ``problem from-log`` and dataset builds read it with
``--scene``; ``capture poses`` reads it as ``DIR/scene.yaml``; ``capture aruco`` reads the same
format as its markers file, with the markers listed.

scene.yaml (YAML, or the same keys as JSON in a ``.json`` file)::

    format_version: 1                # optional; this dominfer reads 1
    task: stacking                   # optional: the task the log shows (`infer` takes it)
    seed: 3                          # optional: the seed of a simulated problem
    objects:
      - name: block0                 # the object's frame in the log
        type: block                  # an object type (`dominfer vocab` lists them: block, food, …)
        size: [0.04, 0.04, 0.04]     # box extent in the object frame, metres; or a mesh:
        origin: bottom               # optional: where the frame sits on the box (see below)
      - name: mug
        type: food
        mesh: meshes/mug.obj         # OBJ/PLY/STL (relative to this file): the size is its box
        color: [0.9, 0.6, 0.3, 1.0]  # optional RGBA in [0, 1]
      - name: table                  # a fixture: it never moves
        type: table
        size: [0.9, 1.2, 0.05]
        fixture: true                # optional: a table, sink, stove, … is one anyway
        pose: {position: [0.6, 0.0, -0.025]}   # where it stands: no frame tracks it
    # for `capture aruco` only (see dominfer.ingest.capture.markers):
    dictionary: DICT_4X4_50          # the OpenCV ArUco dictionary of the markers
    world:                           # markers fixed on the table: the world frame
      - {id: 0, size: 0.08, position: [0.45, 0.25, 0.0], rpy_deg: [0, 0, 0]}
    # and, on an object, `markers: [{id: 10, size: 0.032, position: [0, 0, 0.02]}, …]`
    # for `dataset build --from-lerobot` only (see dominfer.datasets.lerobot_import): where each
    # object's pose is in a LeRobot dataset's vectors, by column index or by the column's name
    lerobot_columns:
      block0: {position: [0, 1, 2], quaternion: [3, 4, 5, 6]}         # of observation.state
      mug: {feature: observation.environment_state, position: [x, y, z]}  # no turn: identity
      gripper: {position: [14, 15, 16], quaternion: [17, 18, 19, 20], width: 21}
      # a property (temperature, dirt, ink, label) of an object by its column: `dirt: 22`

A pose is ``{position: [x, y, z], quaternion: [x, y, z, w]}``, ``rpy_deg: [roll, pitch, yaw]``
instead of the quaternion, or a 4×4 matrix as 16 numbers. It places an object that no frame of
the log poses (the table, which nothing tracks), in the world frame; for an object the log does
pose, the log's frame is used, and the scene's pose is checked against it (ingest says so when
they agree, and stops when they do not: :mod:`dominfer.ingest.scene.checks`).

**Frame conventions.** The classifiers take an object's pose to be the pose of its box's
*centre*, with the box's axes. A real tracker's frame often sits elsewhere: on the base of the
object, on a face, at a mesh's origin. ``origin`` says where the object's frame (the one the
log, its ``pose`` and its markers give) sits on its box, in the box's axes:

- ``center`` (the default): the frame is the box centre;
- ``bottom``: the centre of the box's bottom face (z up through the box), as a pose tracker that
  puts objects' frames on the surface they stand on gives it;
- ``top``: the centre of the top face;
- ``[x, y, z]``: the frame's origin in metres from the box centre, along the box's axes
  (``bottom`` of a 4 cm cube is ``[0, 0, -0.02]``).

Ingest moves every pose of the object from its frame to its box centre before anything reads
it (:class:`~dominfer.ingest.read.mcap_reader.ReaderConfig`'s ``box_offsets``). With a mesh and
no ``origin``, the frame is the mesh's own (its origin need not be its box centre). Logs written
by dominfer (simulated, captured: those with a ``dominfer.scene`` record) hold box-centre poses
already, so a scene file's offsets are not applied to them again (ingest warns). The JSON that
older versions of ``ingest --scene`` took (``objects`` with ``name``, ``type``, ``size``,
``color`` and ``fixture``, and ``task`` and ``seed``) is this format too.

:class:`SceneFile` is the one type of the format: :func:`read_scene` reads it,
:meth:`SceneFile.to_yaml` / :meth:`SceneFile.to_json` / :func:`write_scene` write it, and
:func:`reader_config` hands it to the log reader.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path
from types import MappingProxyType
from typing import Any

import numpy as np

from dominfer.atomic import atomic_write_text
from dominfer.errors import IngestError
from dominfer.ingest.read.mcap_reader import ReaderConfig
from dominfer.ingest.scene.checks import check_types
from dominfer.ingest.scene.config_files import (
    check_keys,
    expect_map,
    expect_numbers,
    pose_text,
    read_config,
    read_pose,
)
from dominfer.log_format import SceneInfo, SceneObject, as_pose
from dominfer.logic.decision import property_names
from dominfer.logic.geometry import Pose, Vec3

FORMAT_VERSION = 1
"""The version of the scene file format this dominfer writes and reads."""
DEFAULT_DICTIONARY = "DICT_4X4_50"
IDENTITY: Pose = ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0))

_TOP_KEYS = {"format_version", "task", "seed", "objects", "dictionary", "world", "lerobot_columns"}
# The keys of a lerobot_columns entry beside one per property (property_names(), plugins'
# included): the vector it reads, the pose's columns, the gripper's opening.
COLUMN_KEYS = frozenset({"feature", "position", "quaternion", "width"})
_OBJECT_KEYS = {"name", "type", "size", "mesh", "color", "fixture", "pose", "markers", "origin"}
ORIGINS = ("center", "bottom", "top")
"""The named values of an object's ``origin`` (or a list of three numbers)."""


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
class SceneEntry:
    """One object of a scene file: what the scene record holds of it (``object``), and what only
    the file can say: the markers on it, its mesh, and its fixed world pose (``pose``, for a
    fixture that no frame tracks).

    ``box_offset`` is the position of the box centre in the object's own frame (the frame the
    log, ``pose`` and the markers give): minus the file's ``origin``, or, without one, the box
    centre in the frame of the mesh the size came from; zero when the frame is the box centre.
    """

    object: SceneObject
    markers: tuple[Marker, ...] = ()
    mesh: Path | None = None
    pose: Pose | None = None
    box_offset: Vec3 = (0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        if not isinstance(self.object, SceneObject):
            raise IngestError(f"a scene entry needs a SceneObject, got {self.object!r}")
        object.__setattr__(self, "markers", tuple(self.markers))
        if self.pose is not None:
            object.__setattr__(self, "pose", as_pose(self.pose, f"object {self.name!r}: pose"))

    @property
    def name(self) -> str:
        """The object's name, its frame in the log."""
        return self.object.name

    def object_markers(self) -> tuple[Marker, ...]:
        """The markers with their poses in the object's own frame, as the file gives them
        (``markers`` holds them in the box frame)."""
        if not any(self.box_offset):
            return self.markers
        shift = np.asarray(self.box_offset)
        return tuple(
            Marker(m.id, m.size, (tuple(np.asarray(m.pose[0]) + shift), m.pose[1]))
            for m in self.markers
        )


@dataclass(frozen=True)
class SceneFile:
    """A scene file (see the module docstring): the objects, the task and seed, and for marker
    capture the ArUco dictionary and the world markers. ``source`` names the file in messages."""

    objects: tuple[SceneEntry, ...]
    task: str | None = None
    seed: int | None = None
    dictionary: str = DEFAULT_DICTIONARY
    world: tuple[Marker, ...] = ()
    source: str = "scene file"
    # object (or "gripper") → where its pose is in a LeRobot dataset's vectors (module docstring)
    lerobot_columns: Mapping[str, Mapping[str, Any]] = field(default_factory=dict)

    def __post_init__(self) -> None:
        objects, world = tuple(self.objects), tuple(self.world)
        object.__setattr__(self, "objects", objects)
        object.__setattr__(self, "world", world)
        names = [o.name for o in objects]
        if len(set(names)) != len(names):
            raise IngestError(f"{self.source}: an object name is listed twice: {names}")
        columns = _columns(self.lerobot_columns, f"{self.source}: lerobot_columns", names)
        object.__setattr__(self, "lerobot_columns", columns)
        seen: dict[int, str] = {}
        for owner, marker in [("world", m) for m in world] + [
            (o.name, m) for o in objects for m in o.markers
        ]:
            if marker.id in seen:
                raise IngestError(
                    f"{self.source}: marker id {marker.id} is used twice "
                    f"({seen[marker.id]} and {owner}); every marker needs its own id"
                )
            seen[marker.id] = owner
        if seen:  # only a marker capture needs OpenCV's dictionaries
            from dominfer.ingest.capture.markers import dictionary_size

            dictionary_size(self.dictionary, self.source, max(seen))
        self.scene_info()  # the task and seed must be what the scene record can hold

    def scene_info(self, extra: Mapping[str, str] | None = None) -> SceneInfo:
        """The ``dominfer.scene`` record of the scene, with ``extra`` facts."""
        try:
            return SceneInfo(
                tuple(o.object for o in self.objects), self.task, self.seed, dict(extra or {})
            )
        except IngestError as exc:
            raise IngestError(f"{self.source}: {exc}") from None

    def fixed_poses(self) -> dict[str, Pose]:
        """The world pose of each object the file places (the fixtures no frame tracks)."""
        return {o.name: o.pose for o in self.objects if o.pose is not None}

    def box_offsets(self) -> dict[str, Vec3]:
        """The box centre in the frame of each object whose frame is not its box centre."""
        return {o.name: o.box_offset for o in self.objects if any(o.box_offset)}

    def entry(self, name: str) -> SceneEntry:
        """The object called ``name``; IngestError listing the known names if there is none."""
        for o in self.objects:
            if o.name == name:
                return o
        known = ", ".join(o.name for o in self.objects) or "none"
        raise IngestError(f"{self.source}: no object {name!r} (objects: {known})")

    def owner(self) -> dict[int, str]:
        """Marker id → the object it sits on, or ``world``."""
        out = {m.id: "world" for m in self.world}
        out.update({m.id: o.name for o in self.objects for m in o.markers})
        return out

    def tracked(self) -> tuple[SceneEntry, ...]:
        """The objects that carry markers."""
        return tuple(o for o in self.objects if o.markers)

    @classmethod
    def from_info(
        cls,
        info: SceneInfo,
        poses: Mapping[str, Pose] | None = None,
        *,
        markers: Mapping[str, tuple[Marker, ...]] | None = None,
        world: tuple[Marker, ...] = (),
        dictionary: str = DEFAULT_DICTIONARY,
        source: str = "scene file",
    ) -> SceneFile:
        """The scene file of a scene record, placing the objects of ``poses`` there (and with
        the ``markers`` of each object and the ``world`` markers for a marker capture)."""
        unknown = sorted(set(poses or {}) - set(info.names))
        if unknown:
            raise IngestError(f"{source}: poses of objects the scene does not list: {unknown}")
        entries = tuple(
            SceneEntry(o, (markers or {}).get(o.name, ()), pose=(poses or {}).get(o.name))
            for o in info.objects
        )
        return cls(entries, info.task, info.seed, dictionary, world, source)

    # --- writing -------------------------------------------------------------------------------

    def to_dict(self) -> dict[str, Any]:
        """The file's keys as JSON values (what :meth:`to_json` writes).

        Sizes are written as numbers, also where they came from a mesh, and an object whose
        frame is not its box centre gets its ``origin`` (markers in its own frame, as read), so
        the file reads back the same without the mesh.
        """
        data: dict[str, Any] = {"format_version": FORMAT_VERSION}
        if self.task is not None:
            data["task"] = self.task
        if self.seed is not None:
            data["seed"] = self.seed
        if self.world or any(o.markers for o in self.objects):
            data["dictionary"] = self.dictionary
            data["world"] = [_marker_dict(m) for m in self.world]
        objects = []
        for o in self.objects:
            s = o.object
            item: dict[str, Any] = {"name": s.name, "type": s.type, "size": list(s.size)}
            if any(o.box_offset):
                item["origin"] = [-v for v in o.box_offset]
            if s.color is not None:
                item["color"] = list(s.color)
            item["fixture"] = s.fixture
            if o.pose is not None:
                item["pose"] = {"position": list(o.pose[0]), "quaternion": list(o.pose[1])}
            if o.markers:
                item["markers"] = [_marker_dict(m) for m in o.object_markers()]
            objects.append(item)
        data["objects"] = objects
        if self.lerobot_columns:
            data["lerobot_columns"] = {
                name: {k: list(v) if isinstance(v, tuple) else v for k, v in spec.items()}
                for name, spec in self.lerobot_columns.items()
            }
        return data

    def to_json(self) -> str:
        """The scene as the text of a JSON scene file."""
        return json.dumps(self.to_dict(), indent=2) + "\n"

    def to_yaml(self) -> str:
        """The scene as the text of a YAML scene file that :func:`read_scene` reads back."""

        def marker_line(m: Marker) -> str:
            return f"{{id: {m.id}, size: {m.size!r}, {pose_text(m.pose)}}}"

        lines = [f"format_version: {FORMAT_VERSION}"]
        if self.task is not None:
            lines.append(f"task: {self.task}")
        if self.seed is not None:
            lines.append(f"seed: {self.seed}")
        if self.world or any(o.markers for o in self.objects):
            lines.append(f"dictionary: {self.dictionary}")
            lines.append("world:" if self.world else "world: []")
            lines.extend(f"  - {marker_line(m)}" for m in self.world)
        lines.append("objects:")
        for o in self.objects:
            s = o.object
            lines.append(f"  - name: {s.name}")
            lines.append(f"    type: {s.type}")
            lines.append(f"    size: [{', '.join(map(repr, s.size))}]")
            if any(o.box_offset):
                lines.append(f"    origin: [{', '.join(repr(-v) for v in o.box_offset)}]")
            if s.color is not None:
                lines.append(f"    color: [{', '.join(map(repr, s.color))}]")
            lines.append(f"    fixture: {'true' if s.fixture else 'false'}")
            if o.pose is not None:
                lines.append(f"    pose: {{{pose_text(o.pose)}}}")
            if o.markers:
                lines.append("    markers:")
                lines.extend(f"      - {marker_line(m)}" for m in o.object_markers())
        if self.lerobot_columns:
            lines.append("lerobot_columns:")
            for name, spec in self.lerobot_columns.items():
                items = ", ".join(f"{k}: {_flow(v)}" for k, v in spec.items())
                lines.append(f"  {name}: {{{items}}}")
        return "\n".join(lines) + "\n"


def _flow(value: Any) -> str:
    """A column spec's value as YAML flow: a name, an index or a list of them."""
    if isinstance(value, list | tuple):
        return "[" + ", ".join(str(v) for v in value) + "]"
    return str(value)


def _columns(value: object, where: str, names: list[str]) -> Mapping[str, Mapping[str, Any]]:
    """The ``lerobot_columns`` map, checked for its shape (the LeRobot import checks the
    columns against the dataset it reads), read-only."""
    data = expect_map(dict(value) if isinstance(value, Mapping) else value, where) if value else {}
    out: dict[str, Mapping[str, Any]] = {}
    for name, raw in data.items():
        here = f"{where}: {name}"
        if name not in names and name != "gripper":
            known = ", ".join([*names, "gripper"])
            raise IngestError(f"{here}: not an object of the scene (objects: {known})")
        spec = expect_map(dict(raw) if isinstance(raw, Mapping) else raw, here)
        check_keys(spec, {*COLUMN_KEYS, *property_names()}, here)
        if "position" not in spec:
            raise IngestError(f"{here}: needs 'position', the columns of x, y and z")
        checked: dict[str, Any] = {}
        for key, item in spec.items():
            if key == "feature":
                if not isinstance(item, str) or not item:
                    raise IngestError(f"{here}: feature must name a feature, got {item!r}")
                checked[key] = item
                continue
            size = {"position": 3, "quaternion": 4}.get(key)
            items = item if size is not None else [item]
            if not isinstance(items, list | tuple) or len(items) != (size or 1):
                raise IngestError(f"{here}: {key} takes {size or 1} column(s), got {item!r}")
            for column in items:
                bad = isinstance(column, bool) or not isinstance(column, int | str)
                if bad or (isinstance(column, int) and column < 0):
                    raise IngestError(
                        f"{here}: {key}: a column is an index (0, 1, …) or a name, got {column!r}"
                    )
            checked[key] = tuple(items) if size is not None else item
        out[str(name)] = MappingProxyType(checked)
    return MappingProxyType(out)


def _marker_dict(m: Marker) -> dict[str, Any]:
    return {"id": m.id, "size": m.size, "position": list(m.pose[0]), "quaternion": list(m.pose[1])}


def write_scene(scene: SceneFile, path: str | Path) -> Path:
    """Write ``scene`` to ``path`` atomically: JSON for a ``.json`` name, else YAML."""
    target = Path(path)
    if target.suffix.lower() not in (".yaml", ".yml", ".json"):
        raise IngestError(f"{target}: a scene file's name ends in .yaml, .yml or .json")
    text = scene.to_json() if target.suffix.lower() == ".json" else scene.to_yaml()
    atomic_write_text(target, text)
    return target


# --- reading -----------------------------------------------------------------------------------


def read_scene(
    path: str | Path,
    *,
    require_markers: bool = False,
    meshes: Mapping[str, Path] | None = None,
) -> SceneFile:
    """The scene file at ``path`` (YAML or JSON, see the module docstring).

    With ``require_markers`` (a marker capture) every object needs markers or a fixed pose.
    ``meshes`` gives a mesh for objects the file names neither a size nor a mesh for (a tracker
    run that brought its mesh). IngestError naming the file, the object and the key for
    anything malformed.
    """
    source = Path(path)
    data = read_config(source, "scene file")
    where = str(source)
    check_keys(data, _TOP_KEYS, where)
    version = data.get("format_version", FORMAT_VERSION)
    if isinstance(version, bool) or not isinstance(version, int) or version < 1:
        raise IngestError(f"{where}: format_version must be a whole number, got {version!r}")
    if version > FORMAT_VERSION:
        raise IngestError(
            f"{where}: scene file format version {version}; this dominfer reads up to "
            f"{FORMAT_VERSION} (upgrade dominfer)"
        )
    dictionary = data.get("dictionary", DEFAULT_DICTIONARY)
    if not isinstance(dictionary, str):
        raise IngestError(f"{where}: dictionary must be a name, got {dictionary!r}")
    world_raw: Any = data.get("world", [])
    objects_raw: Any = data.get("objects", [])
    if not isinstance(world_raw, list) or not isinstance(objects_raw, list):
        raise IngestError(f"{where}: 'world' and 'objects' must be lists")
    if not objects_raw:
        raise IngestError(f"{where}: no objects: list the objects of the scene under 'objects'")
    world = tuple(_marker(m, f"{where}: world[{i}]") for i, m in enumerate(world_raw))
    objects = tuple(
        _entry(o, f"{where}: objects[{i}]", source.parent, require_markers, meshes or {})
        for i, o in enumerate(objects_raw)
    )
    task = data.get("task")
    if task is not None and not isinstance(task, str):
        raise IngestError(f"{where}: task must be a name, got {task!r}")
    seed = data.get("seed")
    if seed is not None and (isinstance(seed, bool) or not isinstance(seed, int)):
        raise IngestError(f"{where}: seed must be a whole number, got {seed!r}")
    columns = data.get("lerobot_columns") or {}
    check_types([o.object for o in objects], where)
    return SceneFile(objects, task, seed, dictionary, world, where, columns)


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


def _entry(
    value: object,
    where: str,
    folder: Path,
    require_markers: bool,
    meshes: Mapping[str, Path],
) -> SceneEntry:
    data = expect_map(value, where)
    check_keys(data, _OBJECT_KEYS, where)
    for key in ("name", "type"):
        if not isinstance(data.get(key), str):
            raise IngestError(f"{where}: an object needs a '{key}' (a name)")
    name = data["name"]
    where = f"{where} ({name})"
    mesh: Path | None = None
    if "mesh" in data:
        if not isinstance(data["mesh"], str):
            raise IngestError(f"{where}: mesh must be a file name, got {data['mesh']!r}")
        if "size" in data:
            raise IngestError(f"{where}: give size or mesh, not both (the mesh gives the size)")
        mesh = (folder / data["mesh"]).resolve()
    elif "size" not in data and name in meshes:
        mesh = Path(meshes[name]).resolve()
    box_offset = np.zeros(3)
    if mesh is not None:
        from dominfer.ingest.capture.geometry import mesh_geometry

        geometry = mesh_geometry(mesh)
        size = list(geometry.extents)
        box_offset = np.asarray(geometry.center)
    elif "size" in data:
        size = expect_numbers(data["size"], 3, f"{where}: size")
    else:
        raise IngestError(f"{where}: an object needs a size [x, y, z] in metres, or a mesh")
    if "origin" in data:  # given, it wins over the mesh's own frame
        box_offset = -np.asarray(_origin(data["origin"], size, f"{where}: origin"))
    color: tuple[float, float, float, float] | None = None
    if data.get("color") is not None:
        r, g, b, a = expect_numbers(data["color"], 4, f"{where}: color")
        color = (r, g, b, a)
    fixture = data.get("fixture", _fixture_type(data["type"]))
    if fixture not in (0, 1, "true", "false", True, False):
        raise IngestError(f"{where}: fixture must be true or false, got {fixture!r}")
    fixture = fixture in (1, "true", True)
    raw_markers = data.get("markers", [])
    if not isinstance(raw_markers, list):
        raise IngestError(f"{where}: markers must be a list")
    markers = tuple(_marker(m, f"{where} markers[{i}]") for i, m in enumerate(raw_markers))
    if np.any(box_offset):  # marker poses are given in the object's frame: move them to the box's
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
        scene = SceneObject(name, data["type"], (size[0], size[1], size[2]), color, fixture)
    except IngestError as exc:
        raise IngestError(f"{where}: {exc}") from None
    offset = (float(box_offset[0]), float(box_offset[1]), float(box_offset[2]))
    return SceneEntry(scene, markers, mesh, pose, offset)


def _fixture_type(type_name: str) -> bool:
    """Whether objects of ``type_name`` are fixtures when the file does not say (a table is)."""
    from dominfer.logic.registry import registry

    known = registry().object_types.get(type_name)
    return known is not None and known.fixture


def _origin(value: object, size: list[float], where: str) -> tuple[float, float, float]:
    """The frame's origin from the box centre, in the box's axes: ``center``, ``bottom``,
    ``top`` or three numbers (metres)."""
    if isinstance(value, str):
        named = {"center": 0.0, "bottom": -size[2] / 2, "top": size[2] / 2}
        if value not in named:
            raise IngestError(
                f"{where}: unknown origin {value!r}; give {', '.join(ORIGINS)}, or [x, y, z]: "
                "the frame's origin in metres from the box centre, along the box's axes"
            )
        return (0.0, 0.0, named[value])
    x, y, z = expect_numbers(value, 3, where)
    half = [s / 2 for s in size]
    if any(abs(v) > h + 1e-9 for v, h in zip((x, y, z), half, strict=True)):
        raise IngestError(
            f"{where}: origin [{x:g}, {y:g}, {z:g}] lies outside the box of size "
            f"[{', '.join(f'{s:g}' for s in size)}]: it is the frame's origin from the box "
            "centre, in metres (at most half the size along each axis)"
        )
    return (x, y, z)


# --- using it ----------------------------------------------------------------------------------


def reader_config(scene: SceneFile, base: ReaderConfig | None = None) -> ReaderConfig:
    """``base`` (default :class:`~dominfer.ingest.read.mcap_reader.ReaderConfig`) reading logs with
    ``scene``: its objects instead of the log's scene record, its fixed poses for the frames
    the log does not pose."""
    config = base or ReaderConfig()
    return replace(
        config,
        scene=scene.scene_info(),
        fixed_poses=scene.fixed_poses(),
        box_offsets=scene.box_offsets(),
    )
