"""``manifest.json``: what a dataset version holds, and its content fingerprint.

The manifest is the one owner of a version's metadata. Borrowing LeRobot v3's ``meta/info.json``
conventions, it carries a format version (like ``codebase_version``), the counts a reader wants
first (``info``: episodes, transitions, frames, tasks) and the schema of every table; beyond them
it lists every file with its sha256, size and row count, every source log with its sha256, the
build config and seeds, and the vocabulary fingerprint.

The **content fingerprint** is the sha256 of the canonical JSON of the format version, the
vocabulary fingerprint, the build config and every file's path and sha256. It leaves out when and
by which dominfer the version was built, and how long it took, so the same sources and config give
the same fingerprint.

Paths in a manifest are relative POSIX paths inside the version's folder; a manifest whose path is
absolute, empty, or steps out with ``..`` is refused when read.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path, PurePosixPath
from typing import Any

from dominfer.errors import DatasetError
from dominfer.json_record import check_format, json_object

DATASET_FORMAT = "dominfer.dataset/2"
# Formats this dominfer still opens: /1 versions lack the ``properties`` table (added in /2), and
# what reads it says to build them again.
READABLE_FORMATS = ("dominfer.dataset/1", DATASET_FORMAT)
MANIFEST = "manifest.json"


def safe_relative(path: str, manifest: str | Path = MANIFEST, field: str = "files") -> str:
    """``path`` if it is a plain relative path inside the version's folder, else DatasetError."""
    pure = PurePosixPath(path)
    if (
        not isinstance(path, str)
        or not path
        or "\\" in path
        or "\x00" in path
        or pure.is_absolute()
        or any(part in ("..", ".", "") for part in path.split("/"))
    ):
        raise DatasetError(
            f"path {path!r} leaves the version's folder",
            file=manifest,
            field=field,
            hint="manifest paths are relative paths inside the version, without '..'",
        )
    return path


@dataclass(frozen=True)
class FileEntry:
    """One file of a version: where it is, its sha256 and size, and rows for a table."""

    path: str  # relative to the version's folder
    sha256: str
    size: int
    rows: int | None = None  # Parquet tables only

    def to_dict(self) -> dict[str, Any]:
        """The entry as a JSON value."""
        return {"path": self.path, "sha256": self.sha256, "size": self.size, "rows": self.rows}


@dataclass(frozen=True)
class SourceLog:
    """A log a version was built from: its copy in ``logs/``, its sha256, where it came from."""

    path: str  # the copy, relative to the version's folder
    sha256: str
    origin: str  # the original file name, or "generated"
    episode_index: int

    def to_dict(self) -> dict[str, Any]:
        """The source as a JSON value."""
        return {
            "path": self.path,
            "sha256": self.sha256,
            "origin": self.origin,
            "episode_index": self.episode_index,
        }


@dataclass(frozen=True)
class TableInfo:
    """One table of a version: its file and each column's type (as polars names it)."""

    path: str  # relative to the version's folder
    columns: Mapping[str, str]

    def to_dict(self) -> dict[str, Any]:
        """The table as a JSON value."""
        return {"path": self.path, "columns": dict(self.columns)}


@dataclass(frozen=True)
class DatasetInfo:
    """The manifest's ``info``: the counts a reader wants first and the schema of every table
    (LeRobot v3's ``meta/info.json``).

    It is a value inside ``manifest.json``, so it converts to and from a JSON value
    (``to_dict``/``from_dict``, as the manifest's other parts do) rather than text. Manifests
    written before this type existed hold the same keys and read unchanged.
    """

    total_episodes: int
    total_transitions: int
    total_pose_rows: int
    total_frames: int  # predicate time-series steps over all episodes
    tasks: Mapping[str, int]  # episodes per task ("None" for logs of no known task)
    label_status: Mapping[str, int]  # episodes per label status
    predicates: tuple[str, ...]  # the columns of ``y_p``, in order
    actions: tuple[str, ...]  # the columns of ``y_a``, in order
    tables: Mapping[str, TableInfo]  # by table name
    logs_path: str  # where episode i's log is, a format string of ``episode_index``
    format_version: str = DATASET_FORMAT

    def to_dict(self) -> dict[str, Any]:
        """``info`` as a JSON value, keys in a fixed order."""
        return {
            "format_version": self.format_version,
            "total_episodes": self.total_episodes,
            "total_transitions": self.total_transitions,
            "total_pose_rows": self.total_pose_rows,
            "total_frames": self.total_frames,
            "tasks": dict(self.tasks),
            "label_status": dict(self.label_status),
            "label_columns": {"predicates": list(self.predicates), "actions": list(self.actions)},
            "tables": {name: table.to_dict() for name, table in self.tables.items()},
            "logs_path": self.logs_path,
        }

    @classmethod
    def from_dict(cls, data: Any, source: str | Path = MANIFEST) -> DatasetInfo:
        """``info`` from its JSON value; DatasetError naming ``source`` and the field otherwise."""
        if not isinstance(data, dict):
            raise DatasetError("expected a JSON object", file=source, field="info")
        version = check_format(
            data.get("format_version"),
            READABLE_FORMATS,
            DatasetError,
            source=source,
            what="dataset info",
            field="info.format_version",
        )
        try:
            columns = data["label_columns"]
            return cls(
                total_episodes=int(data["total_episodes"]),
                total_transitions=int(data["total_transitions"]),
                total_pose_rows=int(data["total_pose_rows"]),
                total_frames=int(data["total_frames"]),
                tasks={str(k): int(v) for k, v in data["tasks"].items()},
                label_status={str(k): int(v) for k, v in data["label_status"].items()},
                predicates=tuple(str(p) for p in columns["predicates"]),
                actions=tuple(str(a) for a in columns["actions"]),
                tables={
                    str(name): TableInfo(
                        safe_relative(t["path"], source, "info.tables"),
                        {str(c): str(d) for c, d in t["columns"].items()},
                    )
                    for name, t in data["tables"].items()
                },
                logs_path=str(data["logs_path"]),
                format_version=version,
            )
        except KeyError as exc:
            raise DatasetError(f"missing key {exc}", file=source, field="info") from None
        except (TypeError, ValueError, AttributeError) as exc:
            if isinstance(exc, DatasetError):
                raise
            raise DatasetError(f"malformed: {exc}", file=source, field="info") from None


@dataclass(frozen=True)
class Manifest:
    """A version's ``manifest.json``: see the module docstring."""

    name: str
    version: str
    created: str  # ISO 8601, UTC
    dominfer_version: str
    vocabulary_fingerprint: str
    build: Mapping[str, Any]  # kind ("generate" or "build"), config, seeds, config_hash
    files: tuple[FileEntry, ...]
    sources: tuple[SourceLog, ...]
    info: DatasetInfo  # counts and table schemas (LeRobot's info.json)
    skipped: tuple[Mapping[str, str], ...] = ()  # logs that failed to ingest: source, error
    stats: Mapping[str, Any] = field(default_factory=dict)  # timings, never fingerprinted
    fingerprint: str = ""
    format: str = DATASET_FORMAT
    # (name, version) of the plugins (not dominfer's own) of the vocabulary that labelled it;
    # the vocabulary fingerprint covers them, this names them for a reader that lacks one
    plugins: tuple[tuple[str, str], ...] = ()

    def __post_init__(self) -> None:
        for path in (*(f.path for f in self.files), *(s.path for s in self.sources)):
            safe_relative(path)
        if not self.fingerprint:
            object.__setattr__(self, "fingerprint", self.content_fingerprint())

    @property
    def config_hash(self) -> str:
        """The hash of the build config: equal configs build equal versions."""
        return str(self.build.get("config_hash", ""))

    def file(self, path: str) -> FileEntry:
        """The entry of ``path``."""
        for entry in self.files:
            if entry.path == path:
                return entry
        raise DatasetError(f"the manifest lists no file {path!r}", file=MANIFEST)

    def content_fingerprint(self) -> str:
        """The fingerprint of the content this manifest describes (module docstring)."""
        return content_fingerprint(self.format, self.vocabulary_fingerprint, self.build, self.files)

    def to_json(self) -> str:
        """The manifest as JSON text, keys in a fixed order."""
        return json.dumps(
            {
                "format": self.format,
                "name": self.name,
                "version": self.version,
                "created": self.created,
                "dominfer_version": self.dominfer_version,
                "vocabulary_fingerprint": self.vocabulary_fingerprint,
                "fingerprint": self.fingerprint,
                "info": self.info.to_dict(),
                "build": dict(self.build),
                "files": [f.to_dict() for f in self.files],
                "sources": [s.to_dict() for s in self.sources],
                "skipped": [dict(s) for s in self.skipped],
                "stats": dict(self.stats),
                **({"plugins": [list(p) for p in self.plugins]} if self.plugins else {}),
            },
            indent=2,
            allow_nan=False,
        )

    @classmethod
    def from_json(cls, text: str, source: str | Path = MANIFEST) -> Manifest:
        """A manifest from its JSON; DatasetError naming ``source`` and the field otherwise."""
        data = json_object(text, source, DatasetError)
        fmt = check_format(
            data.get("format"), READABLE_FORMATS, DatasetError, source=source, what="dataset"
        )
        try:
            files = tuple(
                FileEntry(
                    safe_relative(f["path"], source),
                    str(f["sha256"]),
                    int(f["size"]),
                    None if f.get("rows") is None else int(f["rows"]),
                )
                for f in data["files"]
            )
            sources = tuple(
                SourceLog(
                    safe_relative(s["path"], source),
                    str(s["sha256"]),
                    str(s["origin"]),
                    int(s["episode_index"]),
                )
                for s in data.get("sources", [])
            )
            return cls(
                name=str(data["name"]),
                version=str(data["version"]),
                created=str(data["created"]),
                dominfer_version=str(data["dominfer_version"]),
                vocabulary_fingerprint=str(data["vocabulary_fingerprint"]),
                build=dict(data["build"]),
                files=files,
                sources=sources,
                info=DatasetInfo.from_dict(data["info"], source),
                skipped=tuple(dict(s) for s in data.get("skipped", [])),
                stats=dict(data.get("stats", {})),
                fingerprint=str(data["fingerprint"]),
                format=str(fmt),
                plugins=tuple((str(n), str(v)) for n, v in data.get("plugins", [])),
            )
        except KeyError as exc:
            raise DatasetError(f"missing key {exc}", file=source) from None
        except (TypeError, ValueError, AttributeError) as exc:
            if isinstance(exc, DatasetError):
                raise
            raise DatasetError(f"malformed manifest: {exc}", file=source) from None


def content_fingerprint(
    fmt: str, vocabulary: str, build: Mapping[str, Any], files: Sequence[FileEntry]
) -> str:
    """sha256 of the canonical JSON of what a version holds (module docstring)."""
    canonical = {
        "format": fmt,
        "vocabulary": vocabulary,
        "build": dict(build),
        "files": sorted([f.path, f.sha256] for f in files),
    }
    text = json.dumps(canonical, sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def config_hash(config: Mapping[str, Any]) -> str:
    """sha256 of the canonical JSON of a build config."""
    text = json.dumps(dict(config), sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def sha256_file(path: str | Path, chunk: int = 1 << 20) -> str:
    """The sha256 hex digest of a file's bytes."""
    digest = hashlib.sha256()
    with open(path, "rb") as f:
        while block := f.read(chunk):
            digest.update(block)
    return digest.hexdigest()
