"""Export a dataset version as a LeRobot v3.0 dataset, for robot-learning tools.

``export_lerobot(root, "name@1.0.0", out)`` writes the version's episodes into the folder
``out`` in LeRobot's layout (:mod:`~dominfer.datasets.lerobot_format` says what each file and
column holds); ``lerobot``'s ``LeRobotDataset(repo_id, root=out)`` loads it offline, and Rerun
opens it.

**Frames.** An episode's frames are ``1 / fps`` apart from its first pose sample on: frame
``k`` is at ``t0 + k · round(1e9 / fps)`` ns (``dominfer.t_ns``) and LeRobot's ``timestamp`` is
``k / fps``. ``fps`` is the config's, or the version's own pose rate (the median interval
between an object's samples, 30 Hz for dominfer's simulator) in whole frames per second. Each
object, the gripper and each property take the sample nearest the frame's time (the earlier on
a tie), so a simulated episode's frames are exactly its samples.

**Object counts.** Episodes of 2, 3 or 4 objects share one state width: every vector has a slot
per object of the episode with the most (fixtures included), and the rest of a smaller
episode's slots are padding, zeros with mask 0 (``observation.object_mask``). The episode's
``dominfer/objects`` says which object each slot holds.

**What is left out.** Episodes without poses (a demonstration that failed, kept in the version
without a log) have no frames; their dominfer indices are in ``info.json``'s
``dominfer.episodes_left_out``, and ``dominfer/episode_index`` maps the others back.

**Reproducible.** The export is a pure function of the version and the config: no times, no
paths, fixed Parquet settings, so the same version gives the same bytes. It is written into a
hidden folder beside ``out`` and renamed into place in one step
(:func:`~dominfer.datasets.store.publish_folder`): a killed export leaves no partial dataset.
An ``out`` that holds this very export is left as it is; any other ``out`` is never
overwritten.
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import polars as pl

from dominfer import __version__
from dominfer.datasets.dataset import Dataset
from dominfer.datasets.lerobot_format import (
    ACTION,
    CHUNKS_SIZE,
    CODEBASE_VERSION,
    DATA_FILES_SIZE_IN_MB,
    DATA_PATH,
    EPISODE_SCHEMA,
    EPISODES_PATH,
    INFO_PATH,
    MASK,
    PROPERTIES,
    SEGMENT,
    SEGMENT_LABEL,
    STATE,
    STATS_PATH,
    T_NS,
    TASKS_PATH,
    VIDEO_FILES_SIZE_IN_MB,
    ExportInfo,
    StateLayout,
    chunk_file,
)
from dominfer.datasets.store import publish_folder
from dominfer.datasets.task_text import goal_sentence
from dominfer.errors import DatasetError, DominferError
from dominfer.log_format import GRIPPER_FRAME, GRIPPER_WIDTH, SCENE_METADATA, SceneInfo
from dominfer.logic.registry import registry

QUANTILES = (0.01, 0.10, 0.50, 0.90, 0.99)
"""The quantiles of ``stats.json`` (LeRobot's ``q01 … q99``), computed exactly."""
_MB = 1_000_000  # bytes in a megabyte of data_files_size_in_mb
_PARQUET: dict[str, Any] = {"compression": "snappy", "statistics": True, "row_group_size": 65536}
"""Fixed Parquet writer settings: the same frames give the same bytes."""


@dataclass(frozen=True)
class LeRobotExportConfig:
    """How a version is exported (module docstring)."""

    # Frames per second; None: the version's own pose rate, in whole frames per second.
    fps: int | None = None
    # A data file is closed once its frames' numbers reach about this many megabytes.
    data_files_size_in_mb: int = DATA_FILES_SIZE_IN_MB
    # Data files per chunk folder (chunk-000 holds file-000 … file-<chunks_size - 1>).
    chunks_size: int = CHUNKS_SIZE
    # info.json's robot_type (LeRobot's free-text name of the robot), or None.
    robot_type: str | None = None

    def __post_init__(self) -> None:
        if self.fps is not None and not 1 <= self.fps <= 10_000:
            raise DatasetError(f"fps must be 1 to 10000 frames per second, got {self.fps}")
        if self.data_files_size_in_mb < 1 or self.chunks_size < 1:
            raise DatasetError("data_files_size_in_mb and chunks_size must be >= 1")

    def to_dict(self) -> dict[str, Any]:
        """The config as a JSON value (``info.json``'s ``dominfer.config``)."""
        return {
            "fps": self.fps,
            "data_files_size_in_mb": self.data_files_size_in_mb,
            "chunks_size": self.chunks_size,
            "robot_type": self.robot_type,
        }


@dataclass(frozen=True)
class LeRobotExport:
    """What :func:`export_lerobot` wrote (or found already written)."""

    path: Path
    info: ExportInfo
    episodes: int
    frames: int
    fps: int
    tasks: tuple[str, ...]  # the task sentences, by task_index
    reused: bool  # ``path`` held this export already and was left as it is


@dataclass(frozen=True)
class _Episode:
    """One episode's frames (columns of the data file) and its row of meta/episodes."""

    frames: dict[str, np.ndarray]  # feature → (length, width) or (length,)
    meta: dict[str, Any]  # the dominfer/… columns
    task: str

    @property
    def length(self) -> int:
        return len(self.frames[T_NS])


def export_lerobot(
    root: str | Path, ref: str, out: str | Path, config: LeRobotExportConfig | None = None
) -> LeRobotExport:
    """Write version ``ref`` (``NAME`` or ``NAME@VERSION``) under ``root`` as the LeRobot
    v3.0 dataset ``out`` (module docstring); DatasetError when ``out`` holds anything else."""
    cfg = config or LeRobotExportConfig()
    dataset = Dataset.open(root, ref)
    target = Path(out)
    episodes = dataset.table("episodes").sort("episode_index")
    poses = dataset.table("poses")
    properties = dataset.table("properties")
    fps = cfg.fps or _pose_rate(poses, dataset.ref)
    period_ns = round(1e9 / fps)
    with_poses = set(poses.get_column("episode_index").unique().to_list())
    kept = [e for e in episodes.iter_rows(named=True) if e["episode_index"] in with_poses]
    if not kept:
        raise DatasetError(f"version {dataset.ref} has no episode with poses to export")
    props = sorted(
        set(
            properties.filter(pl.col("object") != GRIPPER_FRAME)
            .get_column("property")
            .unique()
            .to_list()
        )
    )
    layout = StateLayout(max(len(e["objects"]) for e in kept), tuple(props))
    info = ExportInfo(
        dataset=dataset.ref,
        fingerprint=dataset.manifest.fingerprint,
        vocabulary_fingerprint=dataset.manifest.vocabulary_fingerprint,
        dominfer_version=__version__,
        layout=layout,
        config=cfg.to_dict(),
        episodes_left_out=tuple(
            int(e["episode_index"])
            for e in episodes.iter_rows(named=True)
            if e["episode_index"] not in with_poses
        ),
        plugins=dataset.manifest.plugins,
    )
    if target.exists():
        return _existing(target, info)
    tables = _Tables(dataset, poses, properties)
    made = [tables.episode(e, layout, period_ns) for e in kept]
    tasks = tuple(dict.fromkeys(m.task for m in made))
    publish_folder(
        target,
        lambda stage: _write(stage, made, tasks, layout, info, cfg, fps),
        exists=_exists_error(target),
    )
    frames = sum(m.length for m in made)
    return LeRobotExport(target, info, len(made), frames, fps, tasks, reused=False)


def _exists_error(target: Path, what: str = "something else than this export") -> DatasetError:
    return DatasetError(
        f"the folder exists and holds {what}",
        file=target,
        hint="remove it or choose another --out; an export is never written over",
    )


def _existing(target: Path, info: ExportInfo) -> LeRobotExport:
    """The export already in ``target`` if it is this one (same version, config, dominfer)."""
    try:
        data = json.loads((target / INFO_PATH).read_text(encoding="utf-8"))
        found = ExportInfo.from_dict(data["dominfer"], target / INFO_PATH)
    except (OSError, ValueError, KeyError, TypeError, DatasetError):
        raise _exists_error(target) from None
    if found.fingerprint != info.fingerprint:
        raise _exists_error(target, f"an export of another version ({found.dataset})")
    if found.config != info.config:
        raise _exists_error(target, f"an export with other settings ({dict(found.config)})")
    if found != info:
        raise _exists_error(target, f"an export by dominfer {found.dominfer_version}")
    tasks = pl.read_parquet(target / TASKS_PATH).sort("task_index").get_column("task")
    return LeRobotExport(
        target,
        found,
        int(data["total_episodes"]),
        int(data["total_frames"]),
        int(data["fps"]),
        tuple(tasks.to_list()),
        reused=True,
    )


def _pose_rate(poses: pl.DataFrame, ref: str) -> int:
    """The version's pose rate: 1 / the median interval between an object's samples."""
    gaps = (
        poses.sort("episode_index", "frame", "t_ns")
        .select(pl.col("t_ns").diff().over("episode_index", "frame").alias("gap"))
        .drop_nulls()
        .filter(pl.col("gap") > 0)
        .get_column("gap")
    )
    if gaps.is_empty():
        raise DatasetError(
            f"version {ref} has no two pose samples of an object to take a rate from",
            hint="give the frame rate (--fps)",
        )
    return max(1, round(1e9 / float(gaps.median())))  # type: ignore[arg-type]


class _Tables:
    """The version's tables, split by episode once, and the frames of each episode."""

    def __init__(self, dataset: Dataset, poses: pl.DataFrame, properties: pl.DataFrame):
        self.dataset = dataset
        self.poses = poses.sort("t_ns").partition_by("episode_index", "frame", as_dict=True)
        self.properties = properties.sort("t_ns").partition_by(
            "episode_index", "object", "property", as_dict=True
        )
        self.transitions = dataset.table("transitions").sort("episode_index", "step")
        self.problems = {
            r["episode_index"]: r for r in dataset.table("problems").iter_rows(named=True)
        }
        self.labels = {r["episode_index"]: r for r in dataset.table("labels").iter_rows(named=True)}

    def scene(self, episode: Mapping[str, Any]) -> SceneInfo | None:
        """The scene record of the episode's log (fixture flags and colours), if it has one."""
        path = self.dataset.log_path(int(episode["episode_index"]))
        if path is None:
            return None
        from mcap.reader import make_reader

        with open(path, "rb") as stream:
            for record in make_reader(stream).iter_metadata():
                if record.name == SCENE_METADATA:
                    return SceneInfo.from_metadata(record.metadata, f"{path}: {SCENE_METADATA}")
        return None

    def episode(self, episode: Mapping[str, Any], layout: StateLayout, period_ns: int) -> _Episode:
        """The frames and metadata of one episode."""
        index = int(episode["episode_index"])
        objects: list[str] = list(episode["objects"])
        own = [k for k in self.poses if k[0] == index]
        t0 = min(int(self.poses[k]["t_ns"][0]) for k in own)
        t_end = max(int(self.poses[k]["t_ns"][-1]) for k in own)
        times = t0 + period_ns * np.arange(round((t_end - t0) / period_ns) + 1, dtype=np.int64)
        n = len(times)
        state = np.zeros((n, len(layout.state_names)), np.float32)
        mask = np.zeros((n, len(layout.mask_names)), np.float32)
        for slot, name in enumerate([*objects, GRIPPER_FRAME]):
            track = self.poses.get((index, name))
            if track is None:
                continue
            values, seen = _nearest(
                track, ("x", "y", "z", "qx", "qy", "qz", "qw"), times, period_ns
            )
            first = layout.state_column(None if name == GRIPPER_FRAME else slot, "x")
            state[:, first : first + 7] = values
            mask[:, len(layout.mask_names) - 1 if name == GRIPPER_FRAME else slot] = seen
        width = self.properties.get((index, GRIPPER_FRAME, GRIPPER_WIDTH))
        if width is not None:
            state[:, layout.state_column(None, "width")] = _nearest(
                width, ("value",), times, period_ns
            )[0][:, 0]
        has: list[str] = []
        frames: dict[str, np.ndarray] = {STATE: state, MASK: mask}
        if layout.properties:
            values = np.zeros((n, len(layout.property_names)), np.float32)
            for slot, name in enumerate(objects):
                for j, prop in enumerate(layout.properties):
                    series = self.properties.get((index, name, prop))
                    if series is not None:
                        column = slot * len(layout.properties) + j
                        values[:, column] = _nearest(series, ("value",), times, period_ns)[0][:, 0]
                        has.append(f"{name}.{prop}")
            frames[PROPERTIES] = values
        gripper = state[:, layout.state_column(None, "x") :]
        frames[ACTION] = np.concatenate([gripper[1:], gripper[-1:]]).astype(np.float32)
        steps = self.transitions.filter(pl.col("episode_index") == index)
        segment = np.full(n, -1, np.int64)
        for step in reversed(steps.rows(named=True)):  # the earliest step wins an overlap
            segment[(times >= step["start_ns"]) & (times < step["end_ns"])] = step["step"]
        names = [f"{s['action']}({','.join(s['arguments'])})" for s in steps.iter_rows(named=True)]
        frames[T_NS] = times
        frames[SEGMENT] = segment
        frames[SEGMENT_LABEL] = np.array([names[s] if s >= 0 else "" for s in segment], object)
        problem = self.problems.get(index, {})
        label = self.labels.get(index, {})
        scene = self.scene(episode)
        found = {o.name: o for o in scene.objects} if scene is not None else {}
        types = list(problem.get("types") or [])
        meta = {
            "dominfer/episode_index": index,
            "dominfer/episode_id": episode["episode_id"],
            "dominfer/task": episode["task"],
            "dominfer/seed": episode["seed"],
            "dominfer/label_status": episode["label_status"],
            "dominfer/objects": objects,
            "dominfer/object_types": [
                found[o].type if o in found else types[i] for i, o in enumerate(objects)
            ],
            "dominfer/object_sizes": [
                list(found[o].size) if o in found else list(problem["sizes"][i])
                for i, o in enumerate(objects)
            ],
            "dominfer/object_colors": [
                list(c) if (c := found[o].color if o in found else None) is not None else None
                for o in objects
            ],
            "dominfer/fixtures": [
                found[o].fixture if o in found else _is_fixture(types[i])
                for i, o in enumerate(objects)
            ],
            "dominfer/properties": has,
            "dominfer/goal": list(problem.get("goal_atoms") or []),
            "dominfer/start_ns": t0,
            "dominfer/steps_from": episode["steps_from"],
            "dominfer/segments": names,
            "dominfer/segment_start_ns": steps.get_column("start_ns").to_list(),
            "dominfer/segment_end_ns": steps.get_column("end_ns").to_list(),
            "dominfer/segment_sources": steps.get_column("source").to_list(),
            "dominfer/predicates": list(label.get("predicates") or []),
            "dominfer/actions": list(label.get("actions") or []),
        }
        task = goal_sentence(meta["dominfer/goal"], episode["task"])
        return _Episode(frames, meta, task)


def _is_fixture(type_name: str) -> bool:
    """Whether objects of the type never move (as the registry has it; False if unknown)."""
    try:
        return bool(registry().object_type(type_name).fixture)
    except DominferError:
        return False


def _nearest(
    samples: pl.DataFrame, columns: Sequence[str], times: np.ndarray, period_ns: int
) -> tuple[np.ndarray, np.ndarray]:
    """The values of ``columns`` at the sample nearest each of ``times`` (the earlier on a
    tie), and 1.0 where that sample is within half a frame of the time, else 0.0."""
    t = samples.get_column("t_ns").to_numpy()
    values = samples.select(columns).to_numpy().astype(np.float64)
    after = np.clip(np.searchsorted(t, times, side="left"), 0, len(t) - 1)
    before = np.clip(after - 1, 0, len(t) - 1)
    pick = np.where(np.abs(times - t[before]) <= np.abs(t[after] - times), before, after)
    seen = (np.abs(t[pick] - times) <= period_ns // 2).astype(np.float32)
    return values[pick].astype(np.float32), seen


# --- writing -----------------------------------------------------------------------------------


def _write(
    stage: Path,
    episodes: Sequence[_Episode],
    tasks: Sequence[str],
    layout: StateLayout,
    info: ExportInfo,
    cfg: LeRobotExportConfig,
    fps: int,
) -> None:
    features = layout.features()
    task_index = {t: i for i, t in enumerate(tasks)}
    row_bytes = sum(
        4 * f["shape"][0] if f["dtype"] in ("float32",) else 8
        for f in features.values()
        if f["dtype"] != "string"
    )
    limit = cfg.data_files_size_in_mb * _MB
    files: list[list[int]] = [[]]  # episode numbers per data file
    size = 0
    for e, ep in enumerate(episodes):
        if files[-1] and size + ep.length * row_bytes > limit:
            files.append([])
            size = 0
        files[-1].append(e)
        size += ep.length * row_bytes
    rows: list[dict[str, Any]] = []
    offset = 0
    for number, members in enumerate(files):
        chunk, file = chunk_file(number, cfg.chunks_size)
        parts = []
        for e in members:
            ep = episodes[e]
            frames = _frame_table(ep, e, offset, task_index[ep.task], features, fps)
            parts.append(frames)
            rows.append(
                {
                    "episode_index": e,
                    "tasks": [ep.task],
                    "length": ep.length,
                    "data/chunk_index": chunk,
                    "data/file_index": file,
                    "dataset_from_index": offset,
                    "dataset_to_index": offset + ep.length,
                    "meta/episodes/chunk_index": 0,
                    "meta/episodes/file_index": 0,
                    **{
                        f"stats/{k}/{s}": v
                        for k, stats in _stats(frames, features).items()
                        for s, v in stats.items()
                    },
                    **ep.meta,
                }
            )
            offset += ep.length
        path = stage / DATA_PATH.format(chunk_index=chunk, file_index=file)
        path.parent.mkdir(parents=True, exist_ok=True)
        pl.concat(parts).write_parquet(path, **_PARQUET)
    episodes_path = stage / EPISODES_PATH.format(chunk_index=0, file_index=0)
    episodes_path.parent.mkdir(parents=True, exist_ok=True)
    lerobot = pl.DataFrame([{k: v for k, v in r.items() if k not in EPISODE_SCHEMA} for r in rows])
    ours = pl.DataFrame([{k: r[k] for k in EPISODE_SCHEMA} for r in rows], schema=EPISODE_SCHEMA)
    pl.concat([lerobot, ours], how="horizontal").write_parquet(episodes_path, **_PARQUET)
    _write_tasks(stage / TASKS_PATH, tasks)
    everything = pl.concat(
        [pl.read_parquet(p) for p in sorted((stage / "data").glob("*/*.parquet"))]
    )
    _write_json(stage / STATS_PATH, _stats(everything, features))
    _write_json(
        stage / INFO_PATH,
        {
            "codebase_version": CODEBASE_VERSION,
            "robot_type": cfg.robot_type,
            "total_episodes": len(episodes),
            "total_frames": offset,
            "total_tasks": len(tasks),
            "chunks_size": cfg.chunks_size,
            "data_files_size_in_mb": cfg.data_files_size_in_mb,
            "video_files_size_in_mb": VIDEO_FILES_SIZE_IN_MB,
            "fps": fps,
            "splits": {"train": f"0:{len(episodes)}"},
            "data_path": DATA_PATH,
            "video_path": None,
            "features": features,
            "dominfer": info.to_dict(),
        },
    )


def _frame_table(
    ep: _Episode,
    number: int,
    offset: int,
    task: int,
    features: Mapping[str, Mapping[str, Any]],
    fps: int,
) -> pl.DataFrame:
    """The episode's rows of a data file, columns in the order of ``features``."""
    n = ep.length
    k = np.arange(n, dtype=np.int64)
    columns: dict[str, pl.Series] = {}
    for name, feature in features.items():
        if name in ep.frames:
            values = ep.frames[name]
        elif name == "timestamp":
            values = (k / fps).astype(np.float32)
        elif name == "frame_index":
            values = k
        elif name == "episode_index":
            values = np.full(n, number, np.int64)
        elif name == "index":
            values = offset + k
        elif name == "task_index":
            values = np.full(n, task, np.int64)
        else:
            raise DatasetError(f"no values for feature {name!r}")  # a layout without a writer
        if feature["dtype"] == "string":
            columns[name] = pl.Series(name, values.tolist(), pl.String())
        elif values.ndim == 2:
            width = int(feature["shape"][0])
            columns[name] = pl.Series(name, values, pl.Array(pl.Float32(), width))
        else:
            dtype = pl.Float32() if feature["dtype"] == "float32" else pl.Int64()
            columns[name] = pl.Series(name, values, dtype)
    return pl.DataFrame(list(columns.values()))


def _stats(frames: pl.DataFrame, features: Mapping[str, Mapping[str, Any]]) -> dict[str, Any]:
    """LeRobot's statistics of every numeric feature: per column min, max, mean, std, count and
    the quantiles q01 … q99 (exact, where LeRobot estimates them from histograms)."""
    out: dict[str, Any] = {}
    for name, feature in features.items():
        if feature["dtype"] == "string":
            continue
        column = frames.get_column(name)
        values = np.asarray(column.to_numpy())
        values = values.reshape(len(values), -1).astype(np.float64)
        integer = feature["dtype"] == "int64"

        def plain(a: np.ndarray, integer: bool = False) -> list[Any]:
            return [int(v) for v in a] if integer else [float(v) for v in a]

        stats = {
            "min": plain(values.min(axis=0), integer),
            "max": plain(values.max(axis=0), integer),
            "mean": plain(values.mean(axis=0)),
            "std": plain(values.std(axis=0)),
            "count": [len(values)],
        }
        for q in QUANTILES:
            stats[f"q{round(q * 100):02d}"] = plain(np.quantile(values, q, axis=0))
        out[name] = stats
    return out


def _write_tasks(path: Path, tasks: Sequence[str]) -> None:
    """``meta/tasks.parquet``: ``task_index`` with the sentence as the pandas index ``task``, as
    LeRobot's ``pd.read_parquet`` reads it (``tasks.iloc[i].name`` is task ``i``'s sentence).

    Written with pyarrow (which rerun-sdk brings), whose schema carries the ``pandas`` key that
    makes the column an index; polars would write the key where pandas does not look.
    """
    import pyarrow as pa
    import pyarrow.parquet as pq

    def column(name: str, pandas_type: str, numpy_type: str) -> dict[str, Any]:
        return {
            "name": name,
            "field_name": name,
            "pandas_type": pandas_type,
            "numpy_type": numpy_type,
            "metadata": None,
        }

    pandas = {
        "index_columns": ["task"],
        "column_indexes": [],
        "columns": [column("task_index", "int64", "int64"), column("task", "unicode", "object")],
        "creator": {"library": "dominfer", "version": "1"},
        "pandas_version": "2.2.0",
    }
    schema = pa.schema(
        [("task_index", pa.int64()), ("task", pa.string())],
        metadata={"pandas": json.dumps(pandas, sort_keys=True)},
    )
    table = pa.table({"task_index": list(range(len(tasks))), "task": list(tasks)}, schema=schema)
    pq.write_table(table, path, compression="snappy", write_statistics=True)


def _write_json(path: Path, data: Mapping[str, Any]) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    text = json.dumps(data, indent=4, ensure_ascii=False, allow_nan=False)
    path.write_text(text + "\n", encoding="utf-8")
