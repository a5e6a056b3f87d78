"""A rosbag2 bag (a folder: ``metadata.yaml`` and its storage files) or a bare ``.db3`` file,
handed to a :class:`~dominfer.ingest.read.mcap_records.RecordSink`.

``metadata.yaml`` (``rosbag2_bagfile_information``, any version) names the storage plugin
(``sqlite3`` or ``mcap``), the storage files in recording order and the compression. SQLite files
are read with ``rosbags``' storage reader, which knows every database schema rosbag2 has
written; MCAP files with dominfer's own (:mod:`~dominfer.ingest.read.mcap_records`), as any MCAP
log. Messages compressed one by one (``compression_mode: message``, zstd) are decompressed on
the way, to at most ``max_chunk_bytes`` each; files compressed whole (``compression_mode:
file``) are decompressed into a temporary folder first, as rosbag2 itself does. A bare ``.db3``
file is one storage file without its metadata (found by its SQLite header, whatever its name).

rosbag2 holds no scene of its own: the ``custom_data`` keys ``dominfer.scene.<key>`` of
``metadata.yaml`` (as dominfer's tests and tools write them, with ``rosbags``' writer) are the
``dominfer.scene`` metadata record, and an MCAP storage file may carry that record itself.
"""

from __future__ import annotations

import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path, PurePath
from typing import Any, Literal

import numpy as np
from mcap.records import Channel, Metadata, Schema

from dominfer.errors import IngestError
from dominfer.ingest.read.mcap_records import (
    MAX_TIME_NS,
    Messages,
    RecordSink,
    ScanLimits,
    SinkView,
    scan,
)
from dominfer.ingest.read.places import Place
from dominfer.log_format import SCENE_METADATA

METADATA = "metadata.yaml"
"""The file that makes a folder a rosbag2 bag."""
STORAGES = ("sqlite3", "mcap")
"""The storage plugins read."""
SCENE_KEY = SCENE_METADATA + "."
"""The prefix of the ``custom_data`` keys that hold the scene."""

_BATCH = 4096  # messages handed to the sink at once
_DAMAGED_DB = (
    "the database is damaged: copy the bag again from the machine that recorded it; "
    "`ros2 bag reindex FOLDER` rebuilds metadata.yaml, `sqlite3 FILE .recover` saves what is intact"
)


@dataclass(frozen=True)
class Bag2:
    """A rosbag2 bag's storage files and how they are stored, from its ``metadata.yaml``."""

    source: Path  # the folder, or the bare .db3 file
    storage: Literal["sqlite3", "mcap"]
    files: tuple[Path, ...]  # in recording order
    compression: Literal["", "message", "file"] = ""
    custom: dict[str, str] = field(default_factory=dict)  # metadata.yaml's custom_data


def bare_db3(path: Path) -> Bag2:
    """A ``.db3`` file read without its ``metadata.yaml``."""
    return Bag2(path, "sqlite3", (path,))


def read_metadata(folder: Path) -> Bag2:
    """The bag of ``folder``, from its ``metadata.yaml``; IngestError when it is not readable or
    names files the folder lacks."""
    from ruamel.yaml import YAML
    from ruamel.yaml.error import YAMLError

    source = folder / METADATA
    place = Place(source)
    try:
        document = YAML(typ="safe").load(source.read_bytes())
    except OSError as exc:
        raise place.error(f"cannot be read ({exc.strerror or exc})") from None
    except (YAMLError, RecursionError, ValueError, TypeError) as exc:  # its text, not YAML's
        shown = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise place.error(f"is not YAML ({shown})", hint=_REINDEX) from None
    info = document.get("rosbag2_bagfile_information") if isinstance(document, dict) else None
    if not isinstance(info, dict):
        raise place.error(
            "has no rosbag2_bagfile_information: it is not a rosbag2 bag's metadata", hint=_REINDEX
        )
    storage = info.get("storage_identifier")
    if storage not in STORAGES:
        raise place.error(
            f"the bag's storage is {storage!r}: read are {', '.join(STORAGES)}",
            hint="convert it with `ros2 bag convert` to sqlite3 or mcap storage",
        )
    names = info.get("relative_file_paths")
    if not isinstance(names, list) or not names or not all(isinstance(n, str) for n in names):
        raise place.error(f"relative_file_paths must list the bag's files, got {names!r}")
    # rosbag2 wrote paths relative to the working directory before version 4: the file's name
    # is what is in the folder either way
    files = tuple(folder / PurePath(n).name for n in names)
    missing = [f.name for f in files if not f.is_file()]
    if missing:
        raise place.error(
            f"lists {', '.join(missing)}, which the folder does not hold: the bag was not copied "
            "whole",
            hint="copy the missing file(s) too, or pass the storage files that are there "
            "directly (a .db3 file is read without its metadata.yaml)",
        )
    mode = str(info.get("compression_mode", "") or "").lower()
    mode = "" if mode == "none" else mode
    fmt = str(info.get("compression_format", "") or "")
    if mode not in ("", "message", "file") or (mode and fmt != "zstd"):
        raise place.error(
            f"the bag is compressed by {mode} with {fmt!r}: read are zstd by message or by file",
            hint="decompress it with `ros2 bag convert`",
        )
    custom = info.get("custom_data") or {}
    if not isinstance(custom, dict):
        raise place.error(f"custom_data must be a map, got {custom!r}")
    return Bag2(
        folder,
        storage,
        files,
        mode,  # type: ignore[arg-type]
        {str(k): str(v) for k, v in custom.items()},
    )


_REINDEX = "rebuild it from the storage files with `ros2 bag reindex FOLDER` on a ROS 2 machine"


def scan_bag2(
    bag: Bag2, sink: RecordSink, limits: ScanLimits, ids: int = 0
) -> Literal["index", "linear"]:
    """Feed the bag's topics, metadata and messages to ``sink``, file after file, channel ids
    from ``ids`` on; how the files were read (``linear`` if any MCAP file was)."""
    scene = {k[len(SCENE_KEY) :]: v for k, v in bag.custom.items() if k.startswith(SCENE_KEY)}
    if scene:
        sink.metadata(Metadata(name=SCENE_METADATA, metadata=scene))
    method: Literal["index", "linear"] = "index"
    target: RecordSink = _Decompressing(sink, limits) if bag.compression == "message" else sink
    for i, stored in enumerate(bag.files):
        sink.place = Place(stored)
        with _decompressed(stored, bag.compression == "file", sink.place) as path:
            offset = ids + (i << 20)  # a storage file's channel ids stay below 2^20
            if bag.storage == "sqlite3":
                _scan_db3(path, target, sink.place, offset)
            else:
                with path.open("rb") as stream:
                    found = scan(stream, sink.place, target, limits, ids=offset)
                if found.method == "linear":
                    method = "linear"
    return method


# --- SQLite ------------------------------------------------------------------------------------


def _scan_db3(path: Path, sink: RecordSink, place: Place, ids: int) -> None:
    import apsw
    from rosbags.interfaces import MessageDefinitionFormat
    from rosbags.rosbag2.errors import ReaderError
    from rosbags.rosbag2.storage_sqlite3 import Sqlite3Reader

    reader = Sqlite3Reader(path)
    try:
        reader.open()
        connections = list(reader.connections)
    except (ReaderError, apsw.Error) as exc:
        cause = exc.__cause__ if isinstance(exc, ReaderError) else exc
        if isinstance(cause, apsw.CorruptError):
            raise place.error(f"the database is damaged ({cause})", hint=_DAMAGED_DB) from None
        raise place.error(
            f"not a rosbag2 database ({_first_line(exc)})",
            hint="is this a rosbag2 .db3 file? SQLite storage holds tables topics and messages",
        ) from None
    except Exception as exc:  # rosbags parses the database's text (QoS YAML, names): anything
        raise _unreadable(place, exc, None) from None
    formats = {MessageDefinitionFormat.MSG: "ros2msg", MessageDefinitionFormat.IDL: "ros2idl"}
    try:
        for conn in connections:
            encoding = getattr(conn.ext, "serialization_format", "")
            fields = (conn.topic, conn.msgtype, encoding)
            if not all(isinstance(f, str) for f in fields) or type(conn.id) is not int:
                raise place.error(
                    f"the topics table holds a row that is no topic: {fields!r}", hint=_DAMAGED_DB
                )
            gid = ids + conn.id
            schema = Schema(
                id=gid,
                name=conn.msgtype,
                encoding=formats.get(conn.msgdef.format, ""),
                data=conn.msgdef.data.encode(),
            )
            channel = Channel(
                id=gid, schema_id=gid, topic=conn.topic, message_encoding=encoding, metadata={}
            )
            sink.channel(channel, schema)
        topics = set(sink.topics_to_read())
        wanted = [c for c in connections if c.topic in topics]
        if wanted:
            _feed_rows(_rows(reader.messages(wanted), place, sink), ids, sink, place)
    finally:
        reader.close()


def _rows(
    rows: Iterator[tuple[Any, Any, Any]], place: Place, sink: RecordSink
) -> Iterator[tuple[Any, Any, Any]]:
    """``rows`` of rosbags' reader, whatever it raises reading a damaged database an
    IngestError (the sink's own errors pass through: they are raised outside this generator)."""
    while True:
        try:
            row = next(rows)
        except StopIteration:
            return
        except Exception as exc:  # apsw's errors, text that is not UTF-8, …
            raise _unreadable(place, exc, sink.last_time) from None
        yield row


def _unreadable(place: Place, exc: Exception, t_ns: int | None) -> IngestError:
    return place.error(
        f"the database cannot be read ({type(exc).__name__}: {_first_line(exc)})",
        t_ns,
        _DAMAGED_DB,
    )


def _feed_rows(
    rows: Iterator[tuple[Any, Any, Any]], ids: int, sink: RecordSink, place: Place
) -> None:
    """The rows ``(connection, timestamp, data)`` of the messages table as batches."""
    channels: list[int] = []
    times: list[int] = []
    parts: list[bytes] = []
    for conn, timestamp, data in rows:
        if type(timestamp) is not int or not 0 <= timestamp <= MAX_TIME_NS:
            raise place.error(
                f"a message has timestamp {timestamp!r}: log times are integer nanoseconds "
                "from 1970 to 2262",
                sink.last_time,
                _DAMAGED_DB,
            )
        if type(data) is not bytes:
            raise place.error(
                f"a message's data is {type(data).__name__}, not bytes", timestamp, _DAMAGED_DB
            )
        channels.append(ids + conn.id)
        times.append(timestamp)
        parts.append(data)
        if len(parts) == _BATCH:
            sink.messages(_batch(channels, times, parts))
            channels, times, parts = [], [], []
    if parts:
        sink.messages(_batch(channels, times, parts))


def _batch(channels: list[int], times: list[int], parts: list[bytes]) -> Messages:
    lengths = np.fromiter((len(p) for p in parts), dtype=np.int64, count=len(parts))
    end = np.cumsum(lengths)
    return Messages(
        b"".join(parts),
        np.array(channels, dtype=np.int64),
        np.array(times, dtype=np.int64),
        end - lengths,
        end,
    )


def _first_line(exc: BaseException) -> str:
    text = str(exc).strip()
    return text.splitlines()[0] if text else type(exc).__name__


# --- compression -------------------------------------------------------------------------------


@contextmanager
def _decompressed(path: Path, whole: bool, place: Place) -> Iterator[Path]:
    """``path``, or (``whole``) a temporary copy of it decompressed (zstd)."""
    if not whole:
        yield path
        return
    import zstandard

    with tempfile.TemporaryDirectory(prefix="dominfer-rosbag2-") as tmp:
        target = Path(tmp) / (path.stem if path.suffix == ".zstd" else path.name)
        try:
            with path.open("rb") as src, target.open("wb") as dst:
                zstandard.ZstdDecompressor().copy_stream(src, dst)
        except zstandard.ZstdError as exc:
            raise place.error(
                f"the file does not decompress (zstd: {exc})", hint=_DAMAGED_DB
            ) from None
        yield target


class _Decompressing(SinkView):
    """A sink's view of messages compressed one by one with zstd."""

    def __init__(self, sink: RecordSink, limits: ScanLimits) -> None:
        super().__init__(sink)
        self.limit = limits.max_chunk_bytes

    def messages(self, batch: Messages) -> None:
        import zstandard

        data = batch.data
        parts = []
        rows = zip(batch.start.tolist(), batch.end.tolist(), batch.log_time.tolist(), strict=True)
        for start, end, log_time in rows:
            compressed = data[start:end]
            try:
                size = zstandard.frame_content_size(compressed)
                if size > self.limit:
                    raise IngestError(
                        f"a message claims {size} bytes decompressed, more than the "
                        f"{self.limit} of ReaderConfig.max_chunk_bytes"
                    )
                parts.append(
                    zstandard.ZstdDecompressor().decompress(compressed, max_output_size=self.limit)
                )
            except (zstandard.ZstdError, IngestError) as exc:
                raise self.place.error(
                    f"a compressed message does not decompress ({exc})", log_time, _DAMAGED_DB
                ) from None
        lengths = np.fromiter((len(p) for p in parts), dtype=np.int64, count=len(parts))
        end_at = np.cumsum(lengths)
        self.sink.messages(
            Messages(b"".join(parts), batch.channel, batch.log_time, end_at - lengths, end_at)
        )
