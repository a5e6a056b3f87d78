"""Errors and warnings about one place in a log: the file, the topic, the frame and the time.

Every problem the readers find is reported through :class:`Place`, so that each message names
where it happened in the same words: ``log.mcap: /tf: frame 'cube' at t=1500 ns: …``.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from dominfer.errors import IngestError
from dominfer.ingest.tables import IngestWarning


@dataclass(frozen=True)
class Place:
    """Where in a log something happened: the file and, when known, the topic and the frame."""

    source: Path  # the log file
    topic: str | None = None  # one topic, or several joined by ", "
    frame: str | None = None  # a frame (object) name

    def at(self, *, topic: str | None = None, frame: str | None = None) -> Place:
        """The same file with ``topic`` and/or ``frame`` set."""
        return Place(
            self.source,
            self.topic if topic is None else topic,
            self.frame if frame is None else frame,
        )

    @property
    def where(self) -> str:
        """``file: topic: frame 'name'``, leaving out what is unknown."""
        parts = [str(self.source)]
        if self.topic:
            parts.append(self.topic)
        if self.frame is not None:
            parts.append(f"frame {self.frame!r}")
        return ": ".join(parts)

    def error(self, what: str, t_ns: int | None = None, hint: str | None = None) -> IngestError:
        """An IngestError saying ``what`` happened here (at ``t_ns``) and what to do (``hint``)."""
        return IngestError(
            what, file=self.source, topic=self.topic, frame=self.frame, time_ns=t_ns, hint=hint
        )

    def warning(self, what: str, count: int = 1, t_ns: int | None = None) -> IngestWarning:
        """An IngestWarning saying ``what`` was repaired here ``count`` times, first at ``t_ns``."""
        return IngestWarning(what, self.where, count, t_ns)
