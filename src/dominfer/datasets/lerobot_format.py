"""The LeRobot v3.0 dataset layout as dominfer writes and reads it, and its state vectors.

A LeRobot v3.0 dataset (``codebase_version: "v3.0"``, what ``lerobot`` 0.4 loads with
``LeRobotDataset(repo_id, root=DIR)``) is a folder::

    meta/info.json                             fps, counts, features (dtype, shape, names), paths
    meta/stats.json                            min, max, mean, std, count, q01…q99 per feature
    meta/tasks.parquet                         task sentence (the pandas index) → task_index
    meta/episodes/chunk-000/file-000.parquet   one row per episode: tasks, length, where its
                                               frames are, stats/…, and dominfer/… columns
    data/chunk-000/file-000.parquet            one row per frame, many episodes per file

**The frame.** dominfer's export (:mod:`~dominfer.datasets.lerobot_export`) writes these
features per frame, every vector float32, their columns named in ``info.json``:

- ``observation.state``: for each object slot ``object_<i>`` its position ``x, y, z`` (metres,
  world frame, box centre) and orientation ``qx, qy, qz, qw``, then the gripper's
  ``gripper.x … gripper.qw`` and its opening ``gripper.width`` (the distance between the fingers);
  ``7 × slots + 8`` values. Slot ``i`` is the episode's ``i``-th object in its scene's order,
  fixtures (table, sink, …) included: the episode's ``dominfer/objects`` names them.
- ``observation.object_mask``: ``object_0 … object_<slots-1>, gripper``: 1 where the slot holds an
  object that was seen within half a frame of the frame's time, 0 for a padding slot (an episode
  with fewer objects than the dataset's largest), an object the tracker lost there, or a
  recording without a gripper. Such values are the nearest sample's, zeros where there is none.
- ``observation.properties``: ``object_<i>.<property>`` for the vocabulary's continuous
  properties the dataset holds (``dirt``, ``ink``, ``label``, ``temperature``), 0 where the
  object has none (the episode's ``dominfer/properties`` lists those it has); left out when no
  episode has any.
- ``action``: the next frame's gripper pose and opening (the last frame repeats its own), the
  commanded state of LeRobot's state-based datasets: ``gripper.x … gripper.width``.
- ``dominfer.t_ns``: the frame's time on the source log's clock, nanoseconds;
  ``dominfer.segment_index``: the step of the logical trajectory under way (the row of the
  version's ``transitions``; -1 between actions); ``dominfer.segment_label``: that action, as
  ``pick(block0)`` ("" between actions).
- LeRobot's own ``timestamp`` (``frame_index / fps``), ``frame_index``, ``episode_index``,
  ``index`` (over the whole dataset) and ``task_index``.

LeRobot ignores the ``dominfer.*`` features (a policy reads ``observation.*`` and ``action``)
and the ``dominfer/*`` episode columns, and keeps them; ``info.json`` holds dominfer's block
(:class:`ExportInfo`) beside its own keys.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import polars as pl

from dominfer.errors import DatasetError
from dominfer.json_record import check_format

CODEBASE_VERSION = "v3.0"
"""The LeRobot dataset format version written (``info.json``'s ``codebase_version``)."""
EXPORT_FORMAT = "dominfer.lerobot-export/1"
"""The version of dominfer's block in ``info.json`` and of the layout it describes."""

INFO_PATH = "meta/info.json"
STATS_PATH = "meta/stats.json"
TASKS_PATH = "meta/tasks.parquet"
CHUNK_FILE = "chunk-{chunk_index:03d}/file-{file_index:03d}"
EPISODES_PATH = "meta/episodes/" + CHUNK_FILE + ".parquet"
DATA_PATH = "data/" + CHUNK_FILE + ".parquet"
VIDEO_PATH = "videos/{video_key}/" + CHUNK_FILE + ".mp4"
CHUNKS_SIZE = 1000  # files per chunk folder (LeRobot's default)
DATA_FILES_SIZE_IN_MB = 100  # a data file is closed once it holds about this much
VIDEO_FILES_SIZE_IN_MB = 200

STATE = "observation.state"
MASK = "observation.object_mask"
PROPERTIES = "observation.properties"
ACTION = "action"
T_NS = "dominfer.t_ns"
SEGMENT = "dominfer.segment_index"
SEGMENT_LABEL = "dominfer.segment_label"
INDEX_FEATURES = ("timestamp", "frame_index", "episode_index", "index", "task_index")

POSE_FIELDS = ("x", "y", "z", "qx", "qy", "qz", "qw")
GRIPPER = "gripper"
GRIPPER_FIELDS = (*POSE_FIELDS, "width")

# The dominfer/… columns of meta/episodes: what LeRobot keeps and dominfer's import reads.
EPISODE_COLUMNS: Mapping[str, str] = {
    "dominfer/episode_index": "the episode's index in the dominfer version",
    "dominfer/episode_id": "its id (problem name or log name)",
    "dominfer/task": "the task (null for a log of no known task)",
    "dominfer/seed": "the problem's seed (null when unknown)",
    "dominfer/label_status": "labelled, unsolved, unlabelled",
    "dominfer/objects": "the object of each slot, in slot order",
    "dominfer/object_types": "their types",
    "dominfer/object_sizes": "their box sizes [x, y, z], metres",
    "dominfer/object_colors": "their RGBA colours in [0, 1] (null where the log has none)",
    "dominfer/fixtures": "whether each never moves",
    "dominfer/properties": "the properties each object has, as object.property",
    "dominfer/goal": "the goal atoms",
    "dominfer/start_ns": "the time of frame 0 on the source log's clock",
    "dominfer/steps_from": "labels or segmented: where the action segments came from",
    "dominfer/segments": "the actions of the logical trajectory, in step order",
    "dominfer/segment_start_ns": "their starts [ns, source clock)",
    "dominfer/segment_end_ns": "their ends",
    "dominfer/segment_sources": "label or segmented, per action",
    "dominfer/predicates": "the domain label: the predicates the problem needs",
    "dominfer/actions": "the domain label: the actions (skills) it needs",
}


_STRS = pl.List(pl.String())
_INTS = pl.List(pl.Int64())
EPISODE_SCHEMA: Mapping[str, pl.DataType] = {
    "dominfer/episode_index": pl.Int64(),
    "dominfer/episode_id": pl.String(),
    "dominfer/task": pl.String(),
    "dominfer/seed": pl.Int64(),
    "dominfer/label_status": pl.String(),
    "dominfer/objects": _STRS,
    "dominfer/object_types": _STRS,
    "dominfer/object_sizes": pl.List(pl.List(pl.Float64())),
    "dominfer/object_colors": pl.List(pl.List(pl.Float64())),
    "dominfer/fixtures": pl.List(pl.Boolean()),
    "dominfer/properties": _STRS,
    "dominfer/goal": _STRS,
    "dominfer/start_ns": pl.Int64(),
    "dominfer/steps_from": pl.String(),
    "dominfer/segments": _STRS,
    "dominfer/segment_start_ns": _INTS,
    "dominfer/segment_end_ns": _INTS,
    "dominfer/segment_sources": _STRS,
    "dominfer/predicates": _STRS,
    "dominfer/actions": _STRS,
}
"""The types of the ``dominfer/…`` columns (:data:`EPISODE_COLUMNS` says what each holds)."""


def chunk_file(file_number: int, chunks_size: int = CHUNKS_SIZE) -> tuple[int, int]:
    """The (chunk index, file index) of a dataset's ``file_number``-th file, as LeRobot numbers
    them: ``chunks_size`` files per chunk."""
    return file_number // chunks_size, file_number % chunks_size


@dataclass(frozen=True)
class StateLayout:
    """The columns of ``observation.state``, ``observation.object_mask``,
    ``observation.properties`` and ``action`` (module docstring)."""

    slots: int  # object slots: the most objects any episode has
    properties: tuple[str, ...] = ()  # the property columns of each slot, sorted

    def __post_init__(self) -> None:
        if self.slots < 0:
            raise DatasetError(f"a state layout needs slots >= 0, got {self.slots}")
        object.__setattr__(self, "properties", tuple(self.properties))
        if list(self.properties) != sorted(set(self.properties)):
            raise DatasetError(f"properties must be sorted and distinct: {self.properties}")

    @property
    def slot_names(self) -> tuple[str, ...]:
        """``object_0``, ``object_1``, …"""
        return tuple(f"object_{i}" for i in range(self.slots))

    @property
    def state_names(self) -> tuple[str, ...]:
        """The columns of ``observation.state``."""
        objects = [f"{s}.{f}" for s in self.slot_names for f in POSE_FIELDS]
        return (*objects, *(f"{GRIPPER}.{f}" for f in GRIPPER_FIELDS))

    @property
    def mask_names(self) -> tuple[str, ...]:
        """The columns of ``observation.object_mask``."""
        return (*self.slot_names, GRIPPER)

    @property
    def property_names(self) -> tuple[str, ...]:
        """The columns of ``observation.properties``."""
        return tuple(f"{s}.{p}" for s in self.slot_names for p in self.properties)

    @property
    def action_names(self) -> tuple[str, ...]:
        """The columns of ``action``."""
        return tuple(f"{GRIPPER}.{f}" for f in GRIPPER_FIELDS)

    def state_column(self, slot: int | None, name: str) -> int:
        """Where ``name`` (a pose field, or ``width``) of object slot ``slot`` (None: the
        gripper) is in ``observation.state``."""
        return self.state_names.index(f"{GRIPPER if slot is None else f'object_{slot}'}.{name}")

    def features(self) -> dict[str, dict[str, Any]]:
        """``info.json``'s ``features``, in the order of the data files' columns."""

        def vector(names: tuple[str, ...]) -> dict[str, Any]:
            return {"dtype": "float32", "shape": [len(names)], "names": list(names)}

        def scalar(dtype: str) -> dict[str, Any]:
            return {"dtype": dtype, "shape": [1], "names": None}

        out = {STATE: vector(self.state_names), MASK: vector(self.mask_names)}
        if self.properties:
            out[PROPERTIES] = vector(self.property_names)
        out[ACTION] = vector(self.action_names)
        out[T_NS] = scalar("int64")
        out[SEGMENT] = scalar("int64")
        out[SEGMENT_LABEL] = scalar("string")
        out["timestamp"] = scalar("float32")
        for name in INDEX_FEATURES[1:]:
            out[name] = scalar("int64")
        return out

    def to_dict(self) -> dict[str, Any]:
        """The layout as a JSON value."""
        return {"object_slots": self.slots, "properties": list(self.properties)}

    @classmethod
    def from_dict(cls, data: Any, source: str | Path = INFO_PATH) -> StateLayout:
        """The layout from its JSON value; DatasetError naming ``source`` otherwise."""
        try:
            return cls(int(data["object_slots"]), tuple(str(p) for p in data["properties"]))
        except (KeyError, TypeError, ValueError) as exc:
            raise DatasetError(
                f"malformed state layout: {exc}", file=source, field="dominfer.layout"
            ) from None


@dataclass(frozen=True)
class ExportInfo:
    """dominfer's block in ``info.json`` (key ``dominfer``): which version was exported, by
    which dominfer, how, and the layout of the vectors. LeRobot ignores it."""

    dataset: str  # name@version
    fingerprint: str  # the version's content fingerprint
    vocabulary_fingerprint: str
    dominfer_version: str
    layout: StateLayout
    config: Mapping[str, Any] = field(default_factory=dict)  # the export's config
    episodes_left_out: tuple[int, ...] = ()  # dominfer episode indices without poses
    # (name, version) of the plugins of the vocabulary that labelled the version (its manifest's)
    plugins: tuple[tuple[str, str], ...] = ()
    format: str = EXPORT_FORMAT

    def to_dict(self) -> dict[str, Any]:
        """The block as a JSON value, keys in a fixed order."""
        return {
            "format": self.format,
            "dataset": self.dataset,
            "fingerprint": self.fingerprint,
            "vocabulary_fingerprint": self.vocabulary_fingerprint,
            "dominfer_version": self.dominfer_version,
            "layout": self.layout.to_dict(),
            "config": dict(self.config),
            "episodes_left_out": list(self.episodes_left_out),
            "plugins": [list(p) for p in self.plugins],
        }

    @classmethod
    def from_dict(cls, data: Any, source: str | Path = INFO_PATH) -> ExportInfo:
        """The block from its JSON value; DatasetError naming ``source`` otherwise."""
        if not isinstance(data, dict):
            raise DatasetError("expected a JSON object", file=source, field="dominfer")
        fmt = check_format(
            data.get("format"),
            (EXPORT_FORMAT,),
            DatasetError,
            source=source,
            what="dominfer LeRobot export",
            field="dominfer.format",
        )
        try:
            return cls(
                dataset=str(data["dataset"]),
                fingerprint=str(data["fingerprint"]),
                vocabulary_fingerprint=str(data["vocabulary_fingerprint"]),
                dominfer_version=str(data["dominfer_version"]),
                layout=StateLayout.from_dict(data["layout"], source),
                config=dict(data.get("config", {})),
                episodes_left_out=tuple(int(i) for i in data.get("episodes_left_out", [])),
                plugins=tuple((str(n), str(v)) for n, v in data.get("plugins", [])),
                format=str(fmt),
            )
        except KeyError as exc:
            raise DatasetError(f"missing key {exc}", file=source, field="dominfer") from None
        except (TypeError, ValueError) as exc:
            if isinstance(exc, DatasetError):
                raise
            raise DatasetError(f"malformed: {exc}", file=source, field="dominfer") from None
