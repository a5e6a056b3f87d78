"""Build a dataset version from a LeRobot v3.0 dataset whose state holds object poses.

``build_from_lerobot(root, name, folder, LeRobotImportConfig(scene=...))`` turns each episode of
the LeRobot dataset in ``folder`` into a dominfer MCAP log (:func:`lerobot_logs`: the poses on
``/tf``, the gripper's opening and the objects' properties on ``/properties``, the scene in the
``dominfer.scene`` record) and builds the version from those logs with
:func:`~dominfer.datasets.build.build`, the path of every other log: each episode is ingested,
segmented into actions (or read from its action labels) and, when its scene names a known task
and seed whose problem it shows, labelled by the TAMP check.

**Which columns are which object.**

- A dataset that dominfer exported (``info.json`` has a ``dominfer`` block) says it itself: the
  episode's ``dominfer/objects`` fill the slots of ``observation.state``
  (:mod:`~dominfer.datasets.lerobot_format`), ``observation.object_mask`` says where each was
  seen, ``dominfer.t_ns`` gives the source clock; task, seed, object types and sizes come from
  the ``dominfer/…`` columns, and the action segments that came from labels are written as
  labels again (``action_labels=False`` segments them from the poses instead).
- Any other dataset needs a scene file (``--scene``, :mod:`dominfer.ingest.scene.scene_file`)
  naming the objects, with the key ``lerobot_columns``: per object (and ``gripper``) the
  ``feature`` it is read from (``observation.state`` by default), the columns of its
  ``position`` (x, y, z, metres, world frame) and optionally of its ``quaternion`` (x, y, z, w;
  identity without), of the gripper's opening ``width``, and of an object's properties (``dirt:
  22``); a column is an index into the vector or one of ``info.json``'s names of it. Every
  frame poses every mapped object, at ``timestamp``. The scene's ``task`` and ``seed`` apply to
  every episode, its fixtures' ``pose`` is written as a fixed transform. Frame ``k`` is at
  ``k / fps`` (its ``timestamp`` where that is further than 0.1 ms from it).
"""

from __future__ import annotations

import json
import tempfile
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import polars as pl

from dominfer.datasets.lerobot_format import (
    CODEBASE_VERSION,
    INFO_PATH,
    MASK,
    PROPERTIES,
    STATE,
    T_NS,
    TASKS_PATH,
    ExportInfo,
    StateLayout,
)
from dominfer.errors import DatasetError, IngestError
from dominfer.log_format import (
    GRIPPER_FRAME,
    GRIPPER_WIDTH,
    ActionLabel,
    PropertySample,
    SceneInfo,
    SceneObject,
)
from dominfer.log_writer import LogWriter
from dominfer.logic.atoms import Atom

if TYPE_CHECKING:
    from dominfer.datasets.build import BuildConfig, BuildResult, Progress
    from dominfer.executor import ExecutorConfig
    from dominfer.ingest.scene.scene_file import SceneFile

_POSITION = ("x", "y", "z")
TIMESTAMP_TOLERANCE_S = 1e-4
"""How far a timestamp may be from ``frame_index / fps`` and still mean it (LeRobot's
``tolerance_s``)."""
_QUATERNION = ("qx", "qy", "qz", "qw")


@dataclass(frozen=True)
class LeRobotImportConfig:
    """How a LeRobot dataset's episodes become logs (module docstring)."""

    # The objects and where their poses are (the scene file's lerobot_columns); None reads a
    # dominfer export's own columns.
    scene: SceneFile | None = None
    # Write an export's action segments that came from labels as labels again (False: segment
    # every episode from its poses, as a demonstration without labels).
    action_labels: bool = True


class _LogWriter(LogWriter):
    error = DatasetError


@dataclass(frozen=True)
class _Columns:
    """Where one object's (or the gripper's) values are: (feature, column) pairs."""

    position: tuple[tuple[str, int], ...]
    quaternion: tuple[tuple[str, int], ...] | None = None
    width: tuple[str, int] | None = None
    properties: tuple[tuple[str, tuple[str, int]], ...] = ()
    seen: tuple[str, int] | None = None  # the mask column: posed where it is 1


@dataclass(frozen=True)
class _Episode:
    """One episode's scene, columns and labels."""

    index: int  # LeRobot's episode_index
    scene: SceneInfo
    columns: Mapping[str, _Columns]  # object name or gripper → its columns
    fixed: Mapping[str, Any]  # name → a fixture's world pose, written once on /tf_static
    labels: tuple[ActionLabel, ...]
    start_ns: int  # the clock of frame 0 when the frames carry no dominfer.t_ns


class _LeRobot:
    """A LeRobot v3.0 dataset's metadata and frames, read with polars."""

    def __init__(self, folder: Path) -> None:
        self.folder = folder
        path = folder / INFO_PATH
        try:
            self.info: dict[str, Any] = json.loads(path.read_text(encoding="utf-8"))
        except (OSError, ValueError) as exc:
            raise DatasetError(
                f"not a LeRobot dataset: cannot read {INFO_PATH}: {exc}",
                file=folder,
                hint="give the folder that holds meta/ and data/",
            ) from None
        version = str(self.info.get("codebase_version", ""))
        if not version.startswith("v3."):
            raise DatasetError(
                f"a LeRobot dataset of format {version or 'unknown'}; this reads "
                f"{CODEBASE_VERSION}",
                file=path,
                hint="convert it with lerobot's datasets/v30/convert_dataset_v21_to_v30.py",
            )
        self.features: dict[str, dict[str, Any]] = self.info["features"]
        episode_files = sorted((folder / "meta" / "episodes").glob("*/*.parquet"))
        data_files = sorted((folder / "data").glob("*/*.parquet"))
        if not episode_files or not data_files:
            raise DatasetError("no meta/episodes or data Parquet files", file=folder)
        self.episodes = pl.concat(
            [pl.read_parquet(p) for p in episode_files], how="diagonal_relaxed"
        ).sort("episode_index")
        wanted = [n for n, f in self.features.items() if f["dtype"] not in ("video", "image")]
        self.data = pl.concat([pl.read_parquet(p, columns=wanted) for p in data_files]).sort(
            "index"
        )
        self.export = (
            ExportInfo.from_dict(self.info["dominfer"], path) if "dominfer" in self.info else None
        )

    def tasks(self) -> list[str]:
        """The task sentences by task_index (the pandas index of meta/tasks.parquet)."""
        frame = pl.read_parquet(self.folder / TASKS_PATH).sort("task_index")
        names = [c for c in frame.columns if c != "task_index" and frame[c].dtype == pl.String]
        return frame.get_column(names[0]).to_list() if names else []

    def column(self, feature: str, column: int | str, where: str) -> tuple[str, int]:
        """(feature, index) of ``column`` (an index or a name) of ``feature``'s vector."""
        spec = self.features.get(feature)
        if spec is None or spec["dtype"] in ("video", "image", "string"):
            numeric = [n for n, f in self.features.items() if f["dtype"] in ("float32", "float64")]
            raise DatasetError(
                f"{where}: no numeric feature {feature!r}",
                file=self.folder / INFO_PATH,
                hint=f"features: {', '.join(numeric)}",
            )
        width = int(spec["shape"][0])
        names = spec.get("names")
        if isinstance(names, dict):  # LeRobot's {"motors": [...]} form
            names = next(iter(names.values()), None)
        if isinstance(column, str):
            if not names or column not in names:
                raise DatasetError(
                    f"{where}: {feature} has no column named {column!r}",
                    file=self.folder / INFO_PATH,
                    hint=f"its names: {', '.join(map(str, names or [])) or 'none'}",
                )
            return feature, list(names).index(column)
        if not 0 <= column < width:
            raise DatasetError(f"{where}: {feature} has {width} columns, not {column + 1}")
        return feature, column


def lerobot_logs(
    folder: str | Path, out: str | Path, config: LeRobotImportConfig | None = None
) -> list[Path]:
    """Write each episode of the LeRobot dataset in ``folder`` as the dominfer MCAP log
    ``out/episode_<index>.mcap`` (module docstring); the same dataset gives the same bytes."""
    cfg = config or LeRobotImportConfig()
    source = _LeRobot(Path(folder))
    target = Path(out)
    target.mkdir(parents=True, exist_ok=True)
    tasks = source.tasks()
    paths = []
    for row in source.episodes.iter_rows(named=True):
        episode = _episode(source, row, cfg, tasks)
        frames = source.data.filter(pl.col("episode_index") == episode.index).sort("frame_index")
        if frames.height != int(row["length"]):
            raise DatasetError(
                f"episode {episode.index} has {frames.height} frames, its length says "
                f"{row['length']}",
                file=source.folder,
            )
        path = target / f"episode_{episode.index:06d}.mcap"
        _write_log(path, episode, frames, int(source.info["fps"]))
        paths.append(path)
    if not paths:
        raise DatasetError("the LeRobot dataset has no episodes", file=source.folder)
    return paths


def build_from_lerobot(
    root: str | Path,
    name: str,
    folder: str | Path,
    config: LeRobotImportConfig | None = None,
    build_config: BuildConfig | None = None,
    *,
    version: str | None = None,
    executor: ExecutorConfig | None = None,
    progress: Progress | None = None,
) -> BuildResult:
    """Build version ``name@version`` under ``root`` from the LeRobot dataset in ``folder``:
    its episodes as logs (:func:`lerobot_logs`), built as logs are
    (:func:`~dominfer.datasets.build.build`)."""
    from dominfer.datasets.build import build

    with tempfile.TemporaryDirectory(prefix="dominfer-lerobot-") as logs:
        paths = lerobot_logs(folder, logs, config)
        return build(
            root, name, paths, build_config, version=version, executor=executor, progress=progress
        )


# --- one episode -------------------------------------------------------------------------------


def _episode(
    source: _LeRobot, row: Mapping[str, Any], cfg: LeRobotImportConfig, tasks: Sequence[str]
) -> _Episode:
    index = int(row["episode_index"])
    if cfg.scene is not None:
        return _from_scene(source, index, cfg.scene)
    if source.export is None or row.get("dominfer/objects") is None:
        raise DatasetError(
            "the LeRobot dataset does not say which columns hold which object's pose",
            file=source.folder,
            hint="pass a scene file (--scene) that maps them under 'lerobot_columns'",
        )
    return _from_export(source.export.layout, row, cfg)


def _from_scene(source: _LeRobot, index: int, scene: SceneFile) -> _Episode:
    if not scene.lerobot_columns:
        raise DatasetError(
            f"{scene.source}: no 'lerobot_columns': the scene file must say which columns of "
            "the LeRobot dataset hold each object's pose",
            hint="see dominfer.ingest.scene.scene_file for the key",
        )
    columns: dict[str, _Columns] = {}
    for name, spec in scene.lerobot_columns.items():
        where = f"{scene.source}: lerobot_columns: {name}"
        feature = str(spec.get("feature", STATE))

        def at(column: int | str, feature: str = feature, where: str = where) -> tuple[str, int]:
            return source.column(feature, column, where)

        quaternion = spec.get("quaternion")
        columns[name] = _Columns(
            position=tuple(at(c) for c in spec["position"]),
            quaternion=None if quaternion is None else tuple(at(c) for c in quaternion),
            width=at(spec["width"]) if "width" in spec else None,
            properties=tuple(
                (key, at(value))
                for key, value in spec.items()
                if key not in ("feature", "position", "quaternion", "width")
            ),
        )
    fixed = scene.fixed_poses()
    return _Episode(index, scene.scene_info(), columns, fixed, (), 0)


def _from_export(layout: StateLayout, row: Mapping[str, Any], cfg: LeRobotImportConfig) -> _Episode:
    index = int(row["episode_index"])
    names: list[str] = list(row["dominfer/objects"])
    colors = row.get("dominfer/object_colors") or [None] * len(names)
    objects = tuple(
        SceneObject(
            name,
            str(row["dominfer/object_types"][i]),
            tuple(row["dominfer/object_sizes"][i]),
            None if colors[i] is None else tuple(colors[i]),
            bool(row["dominfer/fixtures"][i]),
        )
        for i, name in enumerate(names)
    )
    scene = SceneInfo(objects, row["dominfer/task"], row["dominfer/seed"])
    has = set(row.get("dominfer/properties") or [])
    columns: dict[str, _Columns] = {}
    for slot, name in enumerate([*names, GRIPPER_FRAME]):
        own = None if name == GRIPPER_FRAME else slot
        properties = tuple(
            (prop, (PROPERTIES, slot * len(layout.properties) + j))
            for j, prop in enumerate(layout.properties)
            if f"{name}.{prop}" in has
        )
        columns[name] = _Columns(
            position=tuple((STATE, layout.state_column(own, f)) for f in _POSITION),
            quaternion=tuple((STATE, layout.state_column(own, f)) for f in _QUATERNION),
            width=(STATE, layout.state_column(None, GRIPPER_WIDTH)) if own is None else None,
            properties=properties,
            seen=(MASK, len(layout.mask_names) - 1 if own is None else slot),
        )
    labels: list[ActionLabel] = []
    if cfg.action_labels and row.get("dominfer/steps_from") == "labels":
        segments = zip(
            row["dominfer/segments"],
            row["dominfer/segment_start_ns"],
            row["dominfer/segment_end_ns"],
            row["dominfer/segment_sources"],
            strict=True,
        )
        for text, start, end, how in segments:
            if how == "label":  # a segmented step is found again from the poses
                action = Atom.parse(text)  # pick(block0): the same name(arguments) text
                labels.append(ActionLabel(action.predicate, action.objects, int(start), int(end)))
    start = int(row.get("dominfer/start_ns") or 0)
    return _Episode(index, scene, columns, {}, tuple(labels), start)


def _write_log(path: Path, episode: _Episode, frames: pl.DataFrame, fps: int) -> None:
    """The episode as a dominfer log: poses of each frame, its properties, the labels."""
    vectors: dict[str, np.ndarray] = {}

    def values(at: tuple[str, int]) -> np.ndarray:
        feature, column = at
        if feature not in vectors:
            vectors[feature] = np.asarray(frames.get_column(feature).to_list(), np.float64)
        return vectors[feature][:, column]

    if T_NS in frames.columns:
        times = frames.get_column(T_NS).to_numpy().astype(np.int64)
    else:  # frame k is at k / fps, as LeRobot has it; a float32 timestamp only says so roughly
        seconds = frames.get_column("timestamp").to_numpy().astype(np.float64)
        on_clock = frames.get_column("frame_index").to_numpy() / fps
        exact = np.abs(seconds - on_clock) <= TIMESTAMP_TOLERANCE_S
        times = episode.start_ns + np.round(np.where(exact, on_clock, seconds) * 1e9).astype(
            np.int64
        )
    if len(times) and (times.min() < 0 or np.any(np.diff(times) < 0)):
        raise DatasetError(f"episode {episode.index}: its frame times go backwards or below 0")
    tracks = {name: _track(c, values) for name, c in episode.columns.items()}
    widths = [values(c.width) for c in episode.columns.values() if c.width is not None]
    props = {
        (name, prop): values(at) for name, c in episode.columns.items() for prop, at in c.properties
    }
    pending = sorted(episode.labels, key=lambda label: (label.start_ns, label.end_ns))
    try:
        with _LogWriter(path, episode.scene) as log:
            for name, pose in episode.fixed.items():
                log.write_static_transform(int(times[0]) if len(times) else 0, name, pose)
            for k, t in enumerate(times.tolist()):
                while pending and pending[0].start_ns <= t:
                    log.write_action(pending.pop(0))
                poses = {
                    name: (xyz[k], quat[k]) for name, (xyz, quat, seen) in tracks.items() if seen[k]
                }
                if poses:
                    log.write_poses(t, poses)
                sample: dict[str, dict[str, float]] = {}
                for width in widths:  # the gripper's
                    if np.isfinite(width[k]):
                        sample.setdefault(GRIPPER_FRAME, {})[GRIPPER_WIDTH] = float(width[k])
                for (name, prop), series in props.items():
                    if np.isfinite(series[k]):
                        sample.setdefault(name, {})[prop] = float(series[k])
                if sample:
                    log.write_properties(PropertySample(t, sample))
            for label in pending:
                log.write_action(label)
    except IngestError as exc:  # a value the log format refuses (a name, a pose)
        raise DatasetError(f"episode {episode.index}: {exc}", file=path) from None


def _track(
    columns: _Columns, values: Callable[[tuple[str, int]], np.ndarray]
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(positions (n, 3), quaternions (n, 4), posed (n,)) of one object's columns."""
    xyz = np.stack([values(c) for c in columns.position], axis=1)
    if columns.quaternion is None:
        quat = np.tile([0.0, 0.0, 0.0, 1.0], (len(xyz), 1))
    else:
        quat = np.stack([values(c) for c in columns.quaternion], axis=1)
    seen = np.ones(len(xyz), bool) if columns.seen is None else values(columns.seen) > 0.5
    finite = np.isfinite(xyz).all(axis=1) & np.isfinite(quat).all(axis=1)
    return xyz, quat, seen & finite
