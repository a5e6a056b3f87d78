"""The application id and recording id a Rerun recording of a log carries.

Every recording made from one MCAP log, by dominfer or by Rerun's own importer
(``rerun mcap convert --application-id … --recording-id …``), carries the same two ids, so that
the viewer (and ``rerun rrd merge``) shows them as one recording:

- **application id**: the ``application_id`` of the log's ``dominfer.recording`` metadata record,
  else :data:`DEFAULT_APPLICATION_ID`;
- **recording id**: the ``recording_id`` of that record when the recorder set one, else
  ``mcap-`` followed by the first 32 hex digits of the SHA-256 of the log file. The same bytes
  always give the same id, and any change to the file gives another.

A log in another container (a ROS 1 bag, a rosbag2 folder, a bare ``.db3`` file), which Rerun's
importer does not read, gets :data:`DEFAULT_APPLICATION_ID` and ``log-`` followed by the digits
of the SHA-256 of its files' contents (a folder's files in the order of their names).
"""

from __future__ import annotations

import hashlib
import struct
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from dominfer.errors import VizError
from dominfer.log_format import RECORDING_METADATA

DEFAULT_APPLICATION_ID = "dominfer"
"""The application id of logs whose metadata names none (the simulator's default too)."""

_MCAP_MAGIC = b"\x89MCAP0\r\n"
_HASH_DIGITS = 32  # 128 bits of the file's SHA-256: as many as a UUID holds


@dataclass(frozen=True, order=True)
class RecordingIds:
    """The two ids that make Rerun treat several files as one recording."""

    application_id: str
    recording_id: str

    def __post_init__(self) -> None:
        for name in ("application_id", "recording_id"):
            value = getattr(self, name)
            if not isinstance(value, str) or not value or value != value.strip():
                raise VizError(f"{name} must be a non-empty string without outer spaces: {value!r}")

    def convert_args(self) -> list[str]:
        """The arguments of ``rerun mcap convert`` that give its output these ids."""
        return ["--application-id", self.application_id, "--recording-id", self.recording_id]


def file_sha256(path: str | Path) -> str:
    """The SHA-256 of the file at ``path``, as hex; VizError if it cannot be read."""
    digest = hashlib.sha256()
    try:
        with Path(path).open("rb") as f:
            for block in iter(lambda: f.read(1 << 20), b""):
                digest.update(block)
    except OSError as exc:
        raise VizError(f"cannot read the log: {exc.strerror}", path) from None
    return digest.hexdigest()


def is_mcap(path: Path) -> bool:
    """True when the file at ``path`` starts with MCAP's magic."""
    try:
        with path.open("rb") as f:
            return f.read(len(_MCAP_MAGIC)) == _MCAP_MAGIC
    except OSError as exc:
        raise VizError(f"cannot read the log: {exc.strerror}", path) from None


def recording_ids(log: str | Path) -> RecordingIds:
    """The ids of every Rerun recording made from the log ``log`` (see the module text).

    VizError when ``log`` cannot be read.
    """
    path = Path(log)
    if not path.exists():
        raise VizError("no such log", path)
    if path.is_dir() or not is_mcap(path):  # a bag, a rosbag2 folder, a .db3 file
        files = sorted(p for p in path.rglob("*") if p.is_file()) if path.is_dir() else [path]
        if not files:
            raise VizError("the log folder is empty", path)
        digest = hashlib.sha256()
        for file in files:
            digest.update(file_sha256(file).encode("ascii"))
        return RecordingIds(DEFAULT_APPLICATION_ID, f"log-{digest.hexdigest()[:_HASH_DIGITS]}")
    sha = file_sha256(path)
    record = _recording_metadata(path)
    application = record.get("application_id") or DEFAULT_APPLICATION_ID
    recording = record.get("recording_id") or f"mcap-{sha[:_HASH_DIGITS]}"
    return RecordingIds(str(application), str(recording))


def _recording_metadata(path: Path) -> dict[str, str]:
    """The ``dominfer.recording`` metadata record of the log, or an empty dict without one."""
    from mcap.exceptions import McapError
    from mcap.reader import make_reader
    from mcap.records import Metadata
    from mcap.stream_reader import StreamReader

    errors = (McapError, ValueError, EOFError, KeyError, IndexError, struct.error)
    with path.open("rb") as f:
        try:
            for meta in make_reader(f).iter_metadata():
                if meta.name == RECORDING_METADATA:
                    return dict(meta.metadata)
            return {}
        except errors:
            pass  # no summary (a file cut short): scan the records instead
        f.seek(0)
        found: dict[str, Any] = {}
        try:
            for record in StreamReader(f, emit_chunks=True).records:
                if isinstance(record, Metadata) and record.name == RECORDING_METADATA:
                    found = dict(record.metadata)
        except errors:
            pass  # ids then come from the file's hash alone; ingest reports the damage
        return found
