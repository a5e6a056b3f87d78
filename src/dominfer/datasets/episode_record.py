"""``record.json``: what a worker made of one episode, in its folder of a build's work folder.

A worker (:func:`~dominfer.datasets.episodes.run_job`) writes it last, and the driver reads it
back when it assembles the version (:mod:`dominfer.datasets.build`); a resumed build takes an
episode folder that holds one as finished. The record carries the episode's rows of the
``episodes``, ``transitions``, ``problems`` and ``labels`` tables (their columns are
:mod:`~dominfer.datasets.tables`' schemas) or, for a log that failed to ingest, where it came
from and the error.

Records written before the ``format`` field existed (a build interrupted by an older dominfer)
hold the same keys and read as version 1.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from dominfer.errors import DatasetError
from dominfer.json_record import check_format, json_object

RECORD = "record.json"
RECORD_FORMAT = "dominfer.episode-record/1"
FAILED = "failed"  # the status of a log that failed to ingest


@dataclass(frozen=True)
class EpisodeRows:
    """An episode's rows of the tables. ``episode`` lacks ``episode_index`` and ``source_log``,
    the others their ``episode_index``: they are set when the version is assembled, since
    failed logs leave no gap in the indices."""

    episode: Mapping[str, Any]  # the row of ``episodes``
    transitions: tuple[Mapping[str, Any], ...]  # the rows of ``transitions``
    problem: Mapping[str, Any]  # the row of ``problems``
    label: Mapping[str, Any]  # the row of ``labels``, with the labelling's time_s


@dataclass(frozen=True)
class EpisodeRecord:
    """One episode as its worker left it: its rows, or why its log failed to ingest."""

    status: str  # the label status ("labelled", "unlabelled", "demo_failed", …) or "failed"
    index: int  # the job's index (the position of its log or problem in the build)
    rows: EpisodeRows | None = None  # None when failed
    has_log: bool = False  # the folder holds log.mcap, poses.parquet and atoms.parquet
    origin: str = ""  # failed: the log's file name
    sha256: str | None = None  # failed: the log's sha256 (None when it could not be read)
    error: str = ""  # failed: why
    format: str = RECORD_FORMAT

    def __post_init__(self) -> None:
        if self.failed != (self.rows is None):
            raise DatasetError(
                f"episode {self.index} ({self.status}): a record has rows unless it failed",
                file=RECORD,
            )

    @property
    def failed(self) -> bool:
        """Whether the episode's log failed to ingest (it is skipped, not a row)."""
        return self.status == FAILED

    @classmethod
    def failure(cls, index: int, origin: str, sha256: str | None, error: str) -> EpisodeRecord:
        """The record of a log that failed to ingest."""
        return cls(FAILED, index, origin=origin, sha256=sha256, error=error)

    def to_json(self) -> str:
        """The record as JSON text (the keys of its kind only)."""
        data: dict[str, Any] = {"format": self.format, "status": self.status, "index": self.index}
        if self.failed:
            data |= {"origin": self.origin, "sha256": self.sha256, "error": self.error}
        elif self.rows is not None:
            data |= {
                "has_log": self.has_log,
                "episode": self.rows.episode,
                "transitions": list(self.rows.transitions),
                "problem": self.rows.problem,
                "label": self.rows.label,
            }
        return json.dumps(data, indent=1)

    @classmethod
    def from_json(cls, text: str, source: str | Path = RECORD) -> EpisodeRecord:
        """A record from its JSON; DatasetError naming ``source`` otherwise."""
        data = json_object(text, source, DatasetError)
        check_format(  # records before the field are version 1
            data.get("format", RECORD_FORMAT),
            (RECORD_FORMAT,),
            DatasetError,
            source=source,
            what="episode record",
            hint="build the dataset again",
        )
        try:
            status, index = str(data["status"]), int(data["index"])
            if status == FAILED:
                sha = data["sha256"]
                return cls.failure(
                    index,
                    str(data["origin"]),
                    None if sha is None else str(sha),
                    str(data["error"]),
                )
            rows = EpisodeRows(
                dict(data["episode"]),
                tuple(dict(t) for t in data["transitions"]),
                dict(data["problem"]),
                dict(data["label"]),
            )
            return cls(status, index, rows, has_log=bool(data["has_log"]))
        except KeyError as exc:
            raise DatasetError(f"missing key {exc}", file=source) from None
        except (TypeError, ValueError) as exc:
            if isinstance(exc, DatasetError):
                raise
            raise DatasetError(f"malformed episode record: {exc}", file=source) from None

    def write(self, folder: str | Path) -> None:
        """Write ``record.json`` into ``folder`` (a worker's staging folder, renamed whole)."""
        (Path(folder) / RECORD).write_text(self.to_json(), encoding="utf-8")

    @classmethod
    def read(cls, folder: str | Path) -> EpisodeRecord:
        """The record in ``folder``."""
        path = Path(folder) / RECORD
        try:
            text = path.read_text(encoding="utf-8")
        except OSError as exc:
            raise DatasetError(
                f"cannot read the episode record: {exc.strerror}", file=path
            ) from None
        return cls.from_json(text, path)
