"""The records of an MCAP file, whole, cut short or damaged, handed to a :class:`RecordSink`.

A whole file (it ends with MCAP's magic and has a summary with a chunk index) is read through
its index: the summary gives the channels, schemas, metadata records and chunks, and only the
chunks that hold a topic the sink wants are read and decompressed, in file order. A file without
an index is read from the start, record by record, and so is a whole file whose summary or index
cannot be used (damaged, or inconsistent with the chunks it points at), with a warning saying
why. A file cut short (a recording that crashed) is read as far as it is intact and the sink is
told where it ends. A file that is not MCAP, or damaged inside, is an
:class:`~dominfer.errors.IngestError` naming it and the byte where the damage is.

The records are parsed here rather than by the mcap library's readers, for two reasons: every
length and size in the file is checked against what is there before anything is read or
allocated (a damaged length field would otherwise ask for exabytes, or overflow), and the
messages of a chunk reach the sink as one :class:`Messages` batch of offsets into the
decompressed chunk instead of one Python object each, which is most of the time the library's
readers take. Records are as the MCAP specification defines them (https://mcap.dev/spec); the
channel, schema and metadata values are the mcap library's record types.
"""

from __future__ import annotations

import io
import struct
import zlib
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from typing import IO, Literal, Protocol

import numpy as np
from mcap.records import Channel, Metadata, Schema
from numpy.typing import NDArray

from dominfer.ingest.read.places import Place

MAGIC = b"\x89MCAP0\r\n"
"""The bytes an MCAP file starts and ends with."""

MAX_TIME_NS = 2**63 - 1
"""The latest time dominfer can hold (int64 nanoseconds: April 2262)."""

HEADER, FOOTER, SCHEMA, CHANNEL, MESSAGE, CHUNK = 0x01, 0x02, 0x03, 0x04, 0x05, 0x06
MESSAGE_INDEX, CHUNK_INDEX, METADATA, METADATA_INDEX = 0x07, 0x08, 0x0C, 0x0D

_RECORD = struct.Struct("<BQ")  # opcode, body length
_MESSAGE = struct.Struct("<BQHIQ")  # opcode, length, channel id, sequence, log time
_MESSAGE_HEAD = 2 + 4 + 8 + 8  # channel id, sequence, log time, publish time
_FOOTER = struct.Struct("<BQQQI")  # opcode, length, summary start, summary offset start, crc
_FOOTER_AT = _FOOTER.size + len(MAGIC)  # bytes from the footer's start to the end of the file
_CHUNK_HEAD = struct.Struct("<QQQI")  # start time, end time, uncompressed size, crc
_DAMAGED = (
    "`mcap doctor FILE` shows the damage and `mcap recover FILE -o FIXED.mcap` saves what is intact"
)
TRUNCATED = (
    "read what is intact with ReaderConfig(truncated='recover'), or "
    "`mcap recover FILE -o FIXED.mcap`"
)
NO_INDEX = (
    "read from the start instead, which is slower; `mcap recover FILE -o FIXED.mcap` writes a "
    "new index"
)

IntArray = NDArray[np.int64]


@dataclass(frozen=True)
class Messages:
    """Messages read together (those of one chunk), in the order the file holds them.

    Message ``i`` is channel ``channel[i]``'s, logged at ``log_time[i]`` (int64 ns), and its
    bytes are ``data[start[i]:end[i]]``.
    """

    data: bytes
    channel: IntArray
    log_time: IntArray
    start: IntArray
    end: IntArray

    def __len__(self) -> int:
        return len(self.channel)

    def take(self, rows: NDArray[np.intp]) -> Messages:
        """The messages at ``rows``, in that order, sharing ``data``."""
        return Messages(
            self.data, self.channel[rows], self.log_time[rows], self.start[rows], self.end[rows]
        )


class RecordSink(Protocol):
    """What takes the records of a file (of any container: their topics come as MCAP channel
    and schema records, their messages as :class:`Messages`)."""

    place: Place  # the file being read, set by whoever reads it

    @property
    def last_time(self) -> int | None:
        """Log time of the last message taken, for error messages."""

    def channel(self, channel: Channel, schema: Schema | None) -> None:
        """A channel, before any of its messages."""

    def metadata(self, record: Metadata) -> None:
        """A metadata record."""

    def messages(self, batch: Messages) -> None:
        """Messages (through the index: only chunks holding :meth:`topics_to_read`)."""

    def topics_to_read(self) -> list[str]:
        """The topics whose messages are wanted, once every channel is known."""

    def truncated(self, size: int, hint: str) -> None:
        """The file ends at byte ``size``, before its closing records; ``hint`` says how to
        recover the rest (in the container's tools)."""

    def index_unusable(self, why: str, hint: str) -> None:
        """The file is whole but its index cannot be used (``why``): it is read from the start;
        ``hint`` says how to repair the index."""


@dataclass(frozen=True)
class ScanLimits:
    """Bounds on what reading one file may allocate, checked before allocating."""

    # Largest decompressed chunk, in bytes; a chunk that claims more is refused unread.
    max_chunk_bytes: int = 1 << 30


@dataclass
class Scan:
    """How a file was read: ``index`` (its summary and chunk index) or ``linear``."""

    method: Literal["index", "linear"] = "linear"
    batches: int = 0  # batches of messages read (a chunk each, or messages outside chunks)
    skipped_chunks: int = 0  # chunks the index showed to hold no wanted topic


class _DamageError(Exception):
    """Bytes of the file are not what the MCAP format says they must be."""

    def __init__(self, what: str, offset: int) -> None:
        super().__init__(what)
        self.what = what
        self.offset = offset


def read_span(
    stream: IO[bytes],
    size: int,
    offset: int,
    length: int,
    what: str,
    damaged: Callable[[str, int], Exception],
) -> bytes:
    """``length`` bytes at ``offset`` of ``stream`` (a file of ``size`` bytes); the exception
    ``damaged(message, offset)`` makes when they run past its end (a container reader's own)."""
    if offset < 0 or length < 0 or offset + length > size:
        raise damaged(
            f"{what} of {length} bytes at byte {offset} runs past the end of the file "
            f"({size} bytes)",
            offset,
        )
    stream.seek(offset)
    data = stream.read(length)
    if len(data) != length:
        raise damaged(f"{what}: the file ended while reading it", offset)
    return data


def scan(
    stream: IO[bytes],
    place: Place,
    sink: RecordSink,
    limits: ScanLimits | None = None,
    ids: int = 0,
) -> Scan:
    """Feed the records of the seekable binary ``stream`` (the file at ``place``) to ``sink``;
    ``ids`` is added to every channel id (files read into one log keep their channels apart)."""
    bounds = limits or ScanLimits()
    if ids:
        sink = _Renumbered(sink, ids)
    stream.seek(0)
    head = stream.read(len(MAGIC))
    if not head:
        raise place.error("the file is empty", hint="the recorder wrote nothing")
    if head != MAGIC:
        raise place.error(f"not an MCAP file: it starts with {head!r}")
    size = stream.seek(0, io.SEEK_END)
    stream.seek(size - len(MAGIC))
    complete = size >= 2 * len(MAGIC) and stream.read(len(MAGIC)) == MAGIC
    reader = _Reader(stream, size, bounds)
    if complete:
        try:
            index = reader.index()
        except _DamageError as exc:
            sink.index_unusable(f"{exc.what} (at byte {exc.offset})", NO_INDEX)
            index = None
        if index is not None:
            try:
                return _scan_indexed(reader, index, sink)
            except _DamageError as exc:
                raise place.error(
                    f"the file is damaged at byte {exc.offset} of {size}: {exc.what}",
                    sink.last_time,
                    _DAMAGED,
                ) from None
    return _scan_linear(reader, complete, place, sink)


# --- the index ---------------------------------------------------------------------------------


@dataclass(frozen=True)
class _ChunkAt:
    """Where a chunk's compressed records are, as its chunk index and its record agree."""

    offset: int  # of the chunk record
    records: int  # offset of its (compressed) records
    length: int  # of its compressed records
    size: int  # of its records decompressed
    crc: int
    compression: str
    channels: frozenset[int] | None  # channels with messages in it (None: not indexed)
    message_indexes: tuple[int, int] = (0, 0)  # offset and length of its message indexes


@dataclass
class _Index:
    schemas: dict[int, Schema] = field(default_factory=dict)
    channels: dict[int, Channel] = field(default_factory=dict)
    chunks: list[_ChunkAt] = field(default_factory=list)
    metadata: list[Metadata] = field(default_factory=list)


def _scan_indexed(reader: _Reader, index: _Index, sink: RecordSink) -> Scan:
    for channel in index.channels.values():
        sink.channel(channel, index.schemas.get(channel.schema_id))
    for record in index.metadata:
        sink.metadata(record)
    topics = set(sink.topics_to_read())
    wanted = {c.id for c in index.channels.values() if c.topic in topics}
    result = Scan("index")
    for chunk in index.chunks:
        if chunk.channels is not None and not chunk.channels & wanted:
            result.skipped_chunks += 1
            continue
        data = reader.chunk_records(chunk)
        result.batches += 1
        found = reader.indexed_messages(chunk, data, wanted)
        batch = found if found is not None else _split_chunk(data, chunk.offset, wanted)[0]
        if len(batch):
            sink.messages(batch)
    return result


# --- reading from the start --------------------------------------------------------------------


def _scan_linear(reader: _Reader, complete: bool, place: Place, sink: RecordSink) -> Scan:
    result = Scan("linear")
    size = reader.size
    try:
        for batch, channels, metadata in reader.records():
            for channel, schema in channels:
                sink.channel(channel, schema)
            for record in metadata:
                sink.metadata(record)
            if batch is not None:
                result.batches += 1
                if len(batch):
                    sink.messages(batch)
    except _DamageError as exc:
        if complete:
            raise place.error(
                f"the file is damaged at byte {exc.offset} of {size}: {exc.what}",
                sink.last_time,
                _DAMAGED,
            ) from None
        sink.truncated(size, TRUNCATED)
        return result
    if not complete:  # the closing records are whole and only the last magic is cut
        sink.truncated(size, TRUNCATED)
    return result


class SinkView:
    """A view of ``sink`` that passes every call on to it; a subclass changes what it must."""

    def __init__(self, sink: RecordSink) -> None:
        self.sink = sink

    @property
    def last_time(self) -> int | None:
        return self.sink.last_time

    @property
    def place(self) -> Place:
        return self.sink.place

    @place.setter
    def place(self, value: Place) -> None:
        self.sink.place = value

    def channel(self, channel: Channel, schema: Schema | None) -> None:
        self.sink.channel(channel, schema)

    def metadata(self, record: Metadata) -> None:
        self.sink.metadata(record)

    def messages(self, batch: Messages) -> None:
        self.sink.messages(batch)

    def topics_to_read(self) -> list[str]:
        return self.sink.topics_to_read()

    def truncated(self, size: int, hint: str) -> None:
        self.sink.truncated(size, hint)

    def index_unusable(self, why: str, hint: str) -> None:
        self.sink.index_unusable(why, hint)


class _Renumbered(SinkView):
    """A sink's view of a file whose channel ids are ``ids`` higher than the file says."""

    def __init__(self, sink: RecordSink, ids: int) -> None:
        super().__init__(sink)
        self.ids = ids

    def channel(self, channel: Channel, schema: Schema | None) -> None:
        renumbered = Channel(
            id=channel.id + self.ids,
            schema_id=channel.schema_id,
            topic=channel.topic,
            message_encoding=channel.message_encoding,
            metadata=channel.metadata,
        )
        self.sink.channel(renumbered, schema)

    def messages(self, batch: Messages) -> None:
        self.sink.messages(
            Messages(batch.data, batch.channel + self.ids, batch.log_time, batch.start, batch.end)
        )


# --- records -----------------------------------------------------------------------------------


_Found = tuple[Messages | None, list[tuple[Channel, Schema | None]], list[Metadata]]


class _Reader:
    """Reads records out of the file, checking every length against what is there."""

    def __init__(self, stream: IO[bytes], size: int, limits: ScanLimits) -> None:
        self.stream = stream
        self.size = size
        self.limits = limits
        self.schemas: dict[int, Schema] = {}
        self.channels: dict[int, Channel] = {}

    def read(self, offset: int, length: int, what: str) -> bytes:
        """``length`` bytes at ``offset``; _DamageError if the file ends before."""
        return read_span(self.stream, self.size, offset, length, what, _DamageError)

    def record_at(self, offset: int, end: int) -> tuple[int, int, int]:
        """``(opcode, body offset, body length)`` of the record at ``offset``, within ``end``."""
        if offset + _RECORD.size > end:
            raise _DamageError(f"a record header at byte {offset} is cut short", offset)
        opcode, length = _RECORD.unpack(self.read(offset, _RECORD.size, "a record header"))
        body = offset + _RECORD.size
        if length > end - body:
            raise _DamageError(
                f"a record (opcode 0x{opcode:02x}) claims {length} bytes, more than the "
                f"{end - body} left",
                offset,
            )
        return opcode, body, length

    # --- the summary ---------------------------------------------------------------------------

    def index(self) -> _Index | None:
        """The summary's channels, schemas, chunks and metadata, or None if the file has no
        chunk index (written without one); _DamageError if the summary cannot be trusted."""
        at = self.size - _FOOTER_AT
        if at < len(MAGIC):
            raise _DamageError("the file is too short to hold a footer", max(at, 0))
        footer = self.read(at, _FOOTER.size, "the footer")
        opcode, length, summary_start, _, crc = _FOOTER.unpack(footer)
        if opcode != FOOTER or length != _FOOTER.size - _RECORD.size:
            raise _DamageError(f"no footer record before the closing magic (opcode {opcode})", at)
        if summary_start == 0:
            return None
        if not len(MAGIC) <= summary_start <= at:
            raise _DamageError(f"the footer puts the summary at byte {summary_start}", at)
        summary = self.read(summary_start, at - summary_start, "the summary")
        if crc and zlib.crc32(footer[:-4], zlib.crc32(summary)) != crc:
            raise _DamageError("the summary's CRC does not match", summary_start)
        index = _Index()
        chunk_indexes: list[tuple[int, _Body]] = []
        metadata_at: list[tuple[int, int]] = []
        for opcode, offset, body in _records(summary, summary_start):
            if opcode == SCHEMA:
                schema = body.schema()
                index.schemas[schema.id] = schema
            elif opcode == CHANNEL:
                channel = body.channel()
                index.channels[channel.id] = channel
            elif opcode == CHUNK_INDEX:
                chunk_indexes.append((offset, body))
            elif opcode == METADATA_INDEX:
                metadata_at.append((body.u64(), body.u64()))
        if not chunk_indexes:
            return None
        for offset, body in chunk_indexes:
            index.chunks.append(self._chunk_index(body, offset, index))
        index.chunks.sort(key=lambda c: c.offset)
        if not metadata_at:  # a writer that indexes no metadata: find it between the chunks
            metadata_at = self._metadata_records()
        for offset, length in metadata_at:
            index.metadata.append(self._metadata_at(offset, length))
        return index

    def _chunk_index(self, body: _Body, at: int, index: _Index) -> _ChunkAt:
        body.u64()  # message start time
        body.u64()  # message end time
        offset, length = body.u64(), body.u64()
        message_indexes = body.u16_u64_map()
        channels = frozenset(message_indexes)
        indexes_length = body.u64()
        compression, compressed, size = body.string(), body.u64(), body.u64()
        unknown = sorted(channels - index.channels.keys())
        if unknown:
            raise _DamageError(f"the chunk index names channel(s) {unknown} the summary lacks", at)
        try:
            opcode, start, body_length = self.record_at(offset, self.size)
        except _DamageError:
            opcode = start = body_length = 0
        if opcode != CHUNK or body_length + _RECORD.size != length:
            raise _DamageError(
                f"the chunk index points at byte {offset}, which holds no chunk of {length} bytes",
                at,
            )
        chunk = self._chunk_head(start, body_length)
        if (chunk.compression, chunk.length, chunk.size) != (compression, compressed, size):
            raise _DamageError(f"the chunk index disagrees with the chunk at byte {offset}", at)
        return _ChunkAt(
            offset,
            chunk.records,
            chunk.length,
            chunk.size,
            chunk.crc,
            chunk.compression,
            channels or None,
            (min(message_indexes.values()), indexes_length) if message_indexes else (0, 0),
        )

    def _metadata_records(self) -> list[tuple[int, int]]:
        """``(offset, length)`` of every metadata record, from the record headers alone."""
        return [
            (offset, length + _RECORD.size)
            for opcode, offset, _, length in self._headers()
            if opcode == METADATA
        ]

    def _metadata_at(self, offset: int, length: int) -> Metadata:
        try:
            opcode, start, body_length = self.record_at(offset, self.size)
        except _DamageError:
            opcode = start = body_length = 0
        if opcode != METADATA or body_length + _RECORD.size != length:
            raise _DamageError(
                f"the metadata index points at byte {offset}, which holds none", offset
            )
        return _Body(self.read(start, body_length, "a metadata record"), start).metadata()

    # --- chunks --------------------------------------------------------------------------------

    def _chunk_head(self, start: int, length: int) -> _ChunkAt:
        """The chunk record whose body is ``length`` bytes at ``start``, without its records."""
        # 40 bytes of fields around the compression's name: read again if the name is longer
        fixed = _CHUNK_HEAD.size + 4 + 8
        head = _Body(self.read(start, min(length, fixed + 24), "a chunk header"), start)
        if len(head.data) >= _CHUNK_HEAD.size + 4:
            (named,) = struct.unpack_from("<I", head.data, _CHUNK_HEAD.size)
            if fixed + named > len(head.data):
                head = _Body(self.read(start, min(length, fixed + named), "a chunk header"), start)
        head.limit = length
        _, _, size, crc = head.unpack(_CHUNK_HEAD)
        compression = head.string()
        records_length = head.u64()
        records = start + head.pos
        if records_length != length - head.pos:
            raise _DamageError(
                f"the chunk's records claim {records_length} bytes, its record holds "
                f"{length - head.pos}",
                start,
            )
        if compression not in ("", "zstd", "lz4"):
            raise _DamageError(
                f"the chunk is compressed with {compression!r}, which this reader cannot "
                "decompress (known: zstd, lz4, none)",
                start,
            )
        if size > self.limits.max_chunk_bytes:
            raise _DamageError(
                f"the chunk claims {size} bytes decompressed, more than the "
                f"{self.limits.max_chunk_bytes} of ReaderConfig.max_chunk_bytes",
                start,
            )
        return _ChunkAt(start - _RECORD.size, records, records_length, size, crc, compression, None)

    def chunk_records(self, chunk: _ChunkAt) -> bytes:
        """The decompressed records of ``chunk``, checked against its size and CRC."""
        data = self.read(chunk.records, chunk.length, "a chunk's records")
        out = _decompress(data, chunk.compression, chunk.size, chunk.offset)
        if chunk.crc and zlib.crc32(out) != chunk.crc:
            raise _DamageError("the chunk's records do not match its CRC", chunk.offset)
        return out

    def indexed_messages(self, chunk: _ChunkAt, data: bytes, wanted: set[int]) -> Messages | None:
        """The messages of ``wanted`` channels in the decompressed records ``data`` of
        ``chunk``, found through its message indexes without walking the records; None when it
        has none, or they do not account for every message of the chunk (then walk it)."""
        at, length = chunk.message_indexes
        if not length:
            return None
        offsets, channels = [], []
        try:
            for opcode, _, body in _records(self.read(at, length, "message indexes"), at):
                if opcode != MESSAGE_INDEX:
                    continue
                channel_id, size = body.u16(), body.u32()
                if size % 16:
                    return None
                entries = np.frombuffer(body.take(size), dtype="<u8").reshape(-1, 2)
                offsets.append(entries[:, 1])
                channels.append(np.full(len(entries), channel_id, dtype=np.int64))
        except _DamageError:  # message indexes are not covered by the chunk's CRC
            return None
        if not offsets:
            return None
        found = np.concatenate(offsets)
        if not len(found) or int(found.max()) > len(data) - _MESSAGE.size:
            return None  # (unsigned: an offset of a damaged index past 2^63 is caught here too)
        order = np.argsort(found, kind="stable")
        offset, channel = found[order].astype(np.int64), np.concatenate(channels)[order]
        head = _Headers(data)
        length_of = head.u64[offset + 1]
        end = offset + _RECORD.size + length_of.astype(np.int64)
        ok = (
            (head.u8[offset] == MESSAGE)
            & (length_of >= _MESSAGE_HEAD)
            & (length_of <= len(data))
            & (head.u16[offset + 9] == channel)
        )
        if not ok.all() or (end[:-1] > offset[1:]).any() or end[-1] > len(data):
            return None
        # the bytes between the indexed messages must hold records, none of them a message
        gaps = np.flatnonzero(np.r_[offset[0] != 0, end[:-1] != offset[1:], end[-1] != len(data)])
        bounds = np.r_[0, end]
        starts_at = np.r_[offset, len(data)]
        for g in gaps.tolist():
            if not _no_messages(data, int(bounds[g]), int(starts_at[g])):
                return None
        log_time = head.u64[offset + 15]
        if (log_time > MAX_TIME_NS).any():
            _time(int(log_time.max()), chunk.offset)
        keep = np.isin(channel, list(wanted))
        return Messages(
            data,
            channel[keep],
            log_time[keep].astype(np.int64),
            (offset + _RECORD.size + _MESSAGE_HEAD)[keep],
            end[keep],
        )

    # --- everything, from the start ------------------------------------------------------------

    def records(self) -> Iterator[_Found]:
        """What each record from the start holds, as far as the file is intact: messages
        outside chunks come in batches, flushed before any other record."""
        pending: list[tuple[int, int, bytes]] = []  # messages outside chunks
        try:
            for opcode, offset, body, length in self._headers():
                if opcode == MESSAGE:
                    pending.append(self._message(offset, body, length))
                    if len(pending) < 4096:
                        continue
                if pending:
                    yield _pending(pending), [], []
                    pending = []
                if opcode == CHUNK:
                    chunk = self._chunk_head(body, length)
                    batch, found = _split_chunk(self.chunk_records(chunk), chunk.offset, None, self)
                    yield batch, found, []
                elif opcode in (SCHEMA, CHANNEL, METADATA):
                    record = _Body(self.read(body, length, "a record"), body)
                    if opcode == SCHEMA:
                        schema = record.schema()
                        self.schemas[schema.id] = schema
                    elif opcode == CHANNEL:
                        yield None, [self._known_channel(record.channel())], []
                    else:
                        yield None, [], [record.metadata()]
        except _DamageError:
            if pending:  # what was read before the damage is intact
                yield _pending(pending), [], []
            raise
        if pending:
            yield _pending(pending), [], []

    def _headers(self) -> Iterator[tuple[int, int, int, int]]:
        """``(opcode, offset, body offset, body length)`` of each record up to the footer."""
        offset = len(MAGIC)
        while True:
            opcode, body, length = self.record_at(offset, self.size)
            if opcode == FOOTER:
                return
            yield opcode, offset, body, length
            offset = body + length

    def _message(self, offset: int, body: int, length: int) -> tuple[int, int, bytes]:
        """``(channel id, log time, bytes)`` of the message record at ``offset``."""
        if length < _MESSAGE_HEAD:
            raise _DamageError(f"a message record of {length} bytes", offset)
        data = self.read(body, length, "a message")
        channel, _, log_time = struct.unpack_from("<HIQ", data)
        return channel, _time(log_time, offset), data[_MESSAGE_HEAD:]

    def _known_channel(self, channel: Channel) -> tuple[Channel, Schema | None]:
        """``channel`` with its schema (None if no record before it defines it)."""
        return channel, self.schemas.get(channel.schema_id)


class _Headers:
    """Views of a chunk's records at any byte offset: bytes, 2- and 8-byte little-endian
    unsigned integers (padded, so that a view may start near the end)."""

    def __init__(self, data: bytes) -> None:
        padded = data + bytes(8)
        count = len(data) + 1
        self.u8 = np.frombuffer(padded, dtype=np.uint8)
        self.u16: NDArray[np.uint16] = np.ndarray((count,), "<u2", padded, 0, (1,))
        self.u64: NDArray[np.uint64] = np.ndarray((count,), "<u8", padded, 0, (1,))


def _no_messages(data: bytes, start: int, end: int) -> bool:
    """Whether ``data[start:end]`` is whole records, none of them a message."""
    pos = start
    while pos < end:
        if end - pos < _RECORD.size:
            return False
        opcode, length = _RECORD.unpack_from(data, pos)
        if opcode == MESSAGE or length > end - pos - _RECORD.size:
            return False
        pos += _RECORD.size + length
    return pos == end


def _pending(pending: list[tuple[int, int, bytes]]) -> Messages:
    """Messages read one record each, as one batch."""
    lengths = np.array([len(d) for _, _, d in pending], dtype=np.int64)
    end = np.cumsum(lengths)
    return Messages(
        b"".join(d for _, _, d in pending),
        np.array([c for c, _, _ in pending], dtype=np.int64),
        np.array([t for _, t, _ in pending], dtype=np.int64),
        end - lengths,
        end,
    )


def _time(log_time: int, offset: int) -> int:
    if log_time > MAX_TIME_NS:
        raise _DamageError(
            f"a message has log time {log_time} ns, after the year 2262 (at most {MAX_TIME_NS})",
            offset,
        )
    return log_time


def _split_chunk(
    data: bytes, at: int, wanted: set[int] | None, reader: _Reader | None = None
) -> tuple[Messages, list[tuple[Channel, Schema | None]]]:
    """The messages of the decompressed records ``data`` of the chunk at byte ``at`` on the
    channels ``wanted`` (None: all), and the channels it defines (read only with ``reader``,
    which keeps the schemas)."""
    channels: list[int] = []
    times: list[int] = []
    starts: list[int] = []
    ends: list[int] = []
    found: list[tuple[Channel, Schema | None]] = []
    head = _MESSAGE.unpack_from
    pos, end = 0, len(data)
    while pos < end:
        if end - pos >= _MESSAGE.size:
            opcode, length, channel, _, log_time = head(data, pos)
        elif end - pos >= _RECORD.size:
            opcode, length = _RECORD.unpack_from(data, pos)
            channel = log_time = 0
        else:
            raise _DamageError(f"a record header inside the chunk is cut short (at {pos})", at)
        body = pos + _RECORD.size
        if length > end - body:
            raise _DamageError(
                f"a record inside the chunk (at {pos}, opcode 0x{opcode:02x}) claims {length} "
                f"bytes, more than the {end - body} left in the chunk",
                at,
            )
        if opcode == MESSAGE:
            if length < _MESSAGE_HEAD:
                raise _DamageError(f"a message record of {length} bytes inside the chunk", at)
            if wanted is None or channel in wanted:
                channels.append(channel)
                times.append(log_time)
                starts.append(body + _MESSAGE_HEAD)
                ends.append(body + length)
        elif reader is not None and opcode in (SCHEMA, CHANNEL):
            record = _Body(data[body : body + length], at)
            if opcode == SCHEMA:
                schema = record.schema()
                reader.schemas[schema.id] = schema
            else:
                found.append(reader._known_channel(record.channel()))
        pos = body + length
    if times:
        _time(max(times), at)
    batch = Messages(
        data,
        np.array(channels, dtype=np.int64),
        np.array(times, dtype=np.int64),
        np.array(starts, dtype=np.int64),
        np.array(ends, dtype=np.int64),
    )
    return batch, found


def _decompress(data: bytes, compression: str, size: int, at: int) -> bytes:
    """``data`` decompressed to exactly ``size`` bytes, never allocating more."""
    if compression == "":
        out = data
    elif compression == "zstd":
        import zstandard

        try:
            declared = zstandard.frame_content_size(data)
            if declared not in (-1, size):
                raise _DamageError(
                    f"the chunk's zstd frame declares {declared} bytes, the chunk {size}", at
                )
            out = zstandard.ZstdDecompressor().decompress(data, max_output_size=size)
        except zstandard.ZstdError as exc:
            raise _DamageError(f"the chunk does not decompress (zstd: {exc})", at) from None
    else:
        import lz4.frame  # type: ignore[import-untyped]

        try:
            declared = lz4.frame.get_frame_info(data).get("content_size", 0)
            if declared not in (0, size):
                raise _DamageError(
                    f"the chunk's lz4 frame declares {declared} bytes, the chunk {size}", at
                )
            decompressor = lz4.frame.LZ4FrameDecompressor()
            out = decompressor.decompress(data, max_length=size)
        except RuntimeError as exc:  # lz4's errors are RuntimeErrors
            raise _DamageError(f"the chunk does not decompress (lz4: {exc})", at) from None
    if len(out) != size:
        raise _DamageError(f"the chunk decompresses to {len(out)} bytes, it claims {size}", at)
    return out


# --- record bodies -----------------------------------------------------------------------------


def _records(data: bytes, at: int) -> Iterator[tuple[int, int, _Body]]:
    """``(opcode, offset, body)`` of each record in ``data`` (which starts at byte ``at``)."""
    pos, end = 0, len(data)
    while pos < end:
        if end - pos < _RECORD.size:
            raise _DamageError("a record header is cut short", at + pos)
        opcode, length = _RECORD.unpack_from(data, pos)
        body = pos + _RECORD.size
        if length > end - body:
            raise _DamageError(
                f"a record (opcode 0x{opcode:02x}) claims {length} bytes, more than the "
                f"{end - body} left",
                at + pos,
            )
        yield opcode, at + pos, _Body(data[body : body + length], at + body)
        pos = body + length


class _Body:
    """A cursor over one record's body, every read checked against its length."""

    def __init__(self, data: bytes, at: int) -> None:
        self.data = data
        self.at = at  # the body's offset in the file, for messages
        self.pos = 0
        self.limit = len(data)

    def take(self, n: int) -> bytes:
        if n < 0 or n > self.limit - self.pos or self.pos + n > len(self.data):
            raise _DamageError(
                f"a field of {n} bytes runs past the end of its record "
                f"({self.limit - self.pos} bytes left)",
                self.at,
            )
        out = self.data[self.pos : self.pos + n]
        self.pos += n
        return out

    def unpack(self, layout: struct.Struct) -> tuple[int, ...]:
        values: tuple[int, ...] = layout.unpack(self.take(layout.size))
        return values

    def u16(self) -> int:
        return int.from_bytes(self.take(2), "little")

    def u32(self) -> int:
        return int.from_bytes(self.take(4), "little")

    def u64(self) -> int:
        return int.from_bytes(self.take(8), "little")

    def string(self) -> str:
        raw = self.take(self.u32())
        try:
            return raw.decode("utf-8")
        except UnicodeDecodeError as exc:
            raise _DamageError(f"a string field is not UTF-8 ({exc})", self.at) from None

    def string_map(self) -> dict[str, str]:
        length = self.u32()
        end = self.pos + length
        out: dict[str, str] = {}
        while self.pos < end:
            key = self.string()
            out[key] = self.string()
        if self.pos != end:
            raise _DamageError("a map field does not end where its length says", self.at)
        return out

    def u16_u64_map(self) -> dict[int, int]:
        length = self.u32()
        if length % 10:
            raise _DamageError(
                f"a channel-offset map of {length} bytes (not a multiple of 10)", self.at
            )
        out: dict[int, int] = {}
        for _ in range(length // 10):
            key = self.u16()
            out[key] = self.u64()
        return out

    def schema(self) -> Schema:
        schema_id, name, encoding = self.u16(), self.string(), self.string()
        return Schema(id=schema_id, name=name, encoding=encoding, data=self.take(self.u32()))

    def channel(self) -> Channel:
        channel_id, schema_id = self.u16(), self.u16()
        topic, encoding = self.string(), self.string()
        return Channel(
            id=channel_id,
            schema_id=schema_id,
            topic=topic,
            message_encoding=encoding,
            metadata=self.string_map(),
        )

    def metadata(self) -> Metadata:
        name = self.string()
        return Metadata(name=name, metadata=self.string_map())
