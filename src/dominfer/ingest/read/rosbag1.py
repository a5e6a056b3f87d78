"""The records of a ROS 1 bag (format 2.0), whole, cut short or damaged, handed to a RecordSink.

A bag (http://wiki.ros.org/Bags/Format/2.0) is the line ``#ROSBAG V2.0``, a bag header record,
then chunks of (compressed) connection and message records, each chunk followed by its index
records, and at the end, where the bag header's ``index_pos`` points, every connection and a
chunk info per chunk. A bag its recorder closed is read through that index: the connections
first, then only the chunks that hold a wanted topic, in file order. A bag without an index (its
recorder did not close it: it crashed, or was killed) is read from the start as far as it is
intact, and the sink is told where it ends, as for an MCAP file cut short; so is a bag cut short
after it was closed. A bag damaged inside is an :class:`~dominfer.errors.IngestError` naming it
and the byte where the damage is.

The records are parsed here, not by ``rosbags``' ROS 1 reader, for the same reasons as MCAP's
(:mod:`~dominfer.ingest.read.mcap_records`): that reader refuses a bag without an index, checks
the structure with ``assert``, decompresses a chunk to whatever size its data makes and hands
out one message at a time; here every length is checked against what is there before it is
read or allocated, a chunk is decompressed to at most the size it declares (and
``max_chunk_bytes``), and a chunk's messages reach the sink as one
:class:`~dominfer.ingest.read.mcap_records.Messages` batch of offsets into it.

Each connection is handed to the sink as MCAP's records of a topic: a ``Channel`` of message
encoding ``ros1`` whose metadata holds the connection's ``md5sum`` (and ``callerid`` and
``latching`` where it has them, as MCAP's ros1 profile names them), and a ``Schema`` of encoding
``ros1msg`` named by the message type, holding its definition. A message's log time is its
record's time (when the recorder received it).
"""

from __future__ import annotations

import bz2
import io
import struct
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import IO, Literal

import numpy as np
from mcap.records import Channel, Schema

from dominfer.ingest.read.mcap_records import Messages, RecordSink, ScanLimits, read_span
from dominfer.ingest.read.places import Place

MAGIC = b"#ROSBAG V2.0\n"
"""The line a ROS 1 bag of format 2.0 starts with."""
PREFIX = b"#ROSBAG V"
"""The start of every ROS 1 bag, whatever its format version."""

_MESSAGE, _BAG_HEADER, _INDEX, _CHUNK, _CHUNK_INFO, _CONNECTION = 0x02, 0x03, 0x04, 0x05, 0x06, 0x07
_U32 = struct.Struct("<I")
_TIME = struct.Struct("<II")
_NS = 1_000_000_000
COMPRESSIONS = ("none", "bz2", "lz4")
"""The chunk compressions of ROS 1 bags this reader decompresses."""

DAMAGED = (
    "the bag is damaged: copy it again from the machine that recorded it; `rosbag check FILE` "
    "on a ROS 1 machine says more"
)
TRUNCATED = (
    "read what is intact with ReaderConfig(truncated='recover'), or rebuild the index on a ROS 1 "
    "machine with `rosbag reindex FILE`"
)
NO_INDEX = "read from the start instead; `rosbag reindex FILE` on a ROS 1 machine writes the index"

# a message record's header as rosbags (op, conn, time) and as rosbag (conn, op, time) write it
_OP = b"\x04\x00\x00\x00op=\x02"
_CONN = b"\x09\x00\x00\x00conn="
_TIME_FIELD = b"\x0d\x00\x00\x00time="


_Define = Callable[[int, Channel, Schema], None]
"""Takes a connection found inside a chunk: its id, channel and schema records."""


class _DamageError(Exception):
    """Bytes of the bag are not what the format says they must be."""

    def __init__(self, what: str, offset: int, hint: str = DAMAGED) -> None:
        super().__init__(what)
        self.what = what
        self.offset = offset
        self.hint = hint


@dataclass(frozen=True)
class _ChunkInfo:
    """A chunk, as the bag's index gives it."""

    offset: int
    start_time: int  # ns
    connections: frozenset[int]


@dataclass(frozen=True)
class _Index:
    connections: dict[int, tuple[Channel, Schema]]
    chunks: tuple[_ChunkInfo, ...]


class Bag:
    """One ROS 1 bag file, opened: its header and, when it has a usable one, its index."""

    def __init__(self, stream: IO[bytes], place: Place, limits: ScanLimits, ids: int) -> None:
        """``ids``: the channel id of this bag's connection 0 (several bags read as one log give
        their connections distinct ids)."""
        self.stream = stream
        self.place = place
        self.limits = limits
        self.ids = ids
        self.size = stream.seek(0, io.SEEK_END)
        self.index: _Index | None = None
        self.unusable: str | None = None  # why the index cannot be used
        self.cut = False  # the file ends before its index: cut short after it was closed
        head = self._read(0, min(self.size, 64), "the file's first line")
        if not head:
            raise place.error("the file is empty", hint="the recorder wrote nothing")
        if not head.startswith(MAGIC):
            line = head.split(b"\n", 1)[0]
            raise place.error(
                f"a ROS 1 bag of format {line[len(PREFIX) :].decode('ascii', 'replace')!r}: only "
                "format 2.0 is read",
                hint="rewrite it as 2.0 on a ROS 1 machine with `rosbag filter IN OUT True`",
            )
        try:
            self.index_pos = self._bag_header()
        except _DamageError as exc:
            raise self._error(exc) from None
        if self.index_pos == 0:
            self.unusable = "the bag has no index: its recorder did not close it"
        elif self.index_pos > self.size:
            self.unusable = f"its index, at byte {self.index_pos}, lies past the end of the file"
            self.cut = True
        else:
            try:
                self.index = self._index()
            except _DamageError as exc:
                self.unusable = f"{exc.what} (at byte {exc.offset})"

    @property
    def start_time(self) -> int | None:
        """The log time of the bag's first chunk, when its index says."""
        if self.index is None or not self.index.chunks:
            return None
        return min(c.start_time for c in self.index.chunks)

    def _error(self, exc: _DamageError, t_ns: int | None = None) -> Exception:
        return self.place.error(
            f"the file is damaged at byte {exc.offset} of {self.size}: {exc.what}", t_ns, exc.hint
        )

    # --- feeding the sink ----------------------------------------------------------------------

    def scan(self, sink: RecordSink) -> Literal["index", "linear"]:
        """Feed the bag's connections and messages to ``sink``; how it was read."""
        if self.index is not None:
            try:
                self._scan_indexed(self.index, sink)
            except _DamageError as exc:
                raise self._error(exc, sink.last_time) from None
            return "index"
        closed = self.index_pos != 0 and not self.cut  # whole, but with a damaged index
        if closed:
            sink.index_unusable(str(self.unusable), NO_INDEX)
        try:
            self._scan_linear(sink)
        except _DamageError as exc:
            if closed:
                raise self._error(exc, sink.last_time) from None
            sink.truncated(exc.offset, TRUNCATED)
            return "linear"
        if not closed:
            sink.truncated(self.size, TRUNCATED)
        return "linear"

    def _scan_indexed(self, index: _Index, sink: RecordSink) -> None:
        for channel, schema in index.connections.values():
            sink.channel(channel, schema)
        topics = set(sink.topics_to_read())
        wanted = {c for c, (channel, _) in index.connections.items() if channel.topic in topics}
        for chunk in index.chunks:
            if not chunk.connections & wanted:
                continue
            _, fields, data_at, length, _ = self._record(chunk.offset)  # a chunk: see _index
            data = self._chunk_data(fields, data_at, length, chunk.offset)
            batch = self._split(data, chunk.offset, wanted, index.connections, None)
            if len(batch):
                sink.messages(batch)

    def _scan_linear(self, sink: RecordSink) -> None:
        connections: dict[int, tuple[Channel, Schema]] = {}

        def define(conn: int, channel: Channel, schema: Schema) -> None:
            if conn not in connections:
                connections[conn] = (channel, schema)
                sink.channel(channel, schema)

        # a whole bag's index, at its end, is known to be damaged: the chunks come before it
        end = self.index_pos if self.index_pos and not self.cut else self.size
        for op, fields, data_at, length, offset in self._records(end):
            if op == _CHUNK:
                data = self._chunk_data(fields, data_at, length, offset)
                batch = self._split(data, offset, None, connections, define)
                if len(batch):
                    sink.messages(batch)
            elif op == _CONNECTION:
                conn, channel, schema = self._connection(
                    fields, self._read(data_at, length, "a connection"), offset
                )
                define(conn, channel, schema)

    # --- records -------------------------------------------------------------------------------

    def _read(self, offset: int, length: int, what: str) -> bytes:
        return read_span(self.stream, self.size, offset, length, what, _DamageError)

    def _record(self, offset: int) -> tuple[int, dict[bytes, bytes], int, int, int]:
        """``(op, header fields, data offset, data length, next offset)`` of the record at
        ``offset``."""
        (header_length,) = _U32.unpack(self._read(offset, 4, "a record's header length"))
        header = self._read(offset + 4, header_length, "a record header")
        data_at = offset + 8 + header_length
        (length,) = _U32.unpack(self._read(data_at - 4, 4, "a record's data length"))
        if length > self.size - data_at:
            raise _DamageError(
                f"a record claims {length} bytes of data, more than the {self.size - data_at} "
                "left in the file",
                offset,
            )
        fields = _fields(header, offset)
        return _op(fields, offset), fields, data_at, length, data_at + length

    def _records(self, end: int) -> Iterator[tuple[int, dict[bytes, bytes], int, int, int]]:
        """Every record after the bag header that starts before byte ``end``, as
        :meth:`_record` gives it."""
        offset = self._after_header
        while offset < end:
            op, fields, data_at, length, after = self._record(offset)
            yield op, fields, data_at, length, offset
            offset = after

    def _bag_header(self) -> int:
        """The bag header's ``index_pos``; checks it is a readable, unencrypted bag."""
        op, fields, _, _, after = self._record(len(MAGIC))
        if op != _BAG_HEADER:
            raise _DamageError(f"the first record is not a bag header (op {op})", len(MAGIC))
        encryptor = fields.get(b"encryptor", b"")
        if encryptor:
            raise _DamageError(
                f"the bag is encrypted ({encryptor.decode('utf-8', 'replace')}): it is not read",
                len(MAGIC),
                "decrypt it on a ROS 1 machine with `rosbag decrypt FILE`",
            )
        self._after_header = after
        return _u64(fields, b"index_pos", len(MAGIC))

    def _index(self) -> _Index:
        """The connections and chunk infos at the bag's ``index_pos``."""
        connections: dict[int, tuple[Channel, Schema]] = {}
        chunks: list[_ChunkInfo] = []
        offset = self.index_pos
        while offset < self.size:
            op, fields, data_at, length, after = self._record(offset)
            if op == _CONNECTION:
                data = self._read(data_at, length, "a connection")
                conn, channel, schema = self._connection(fields, data, offset)
                connections[conn] = (channel, schema)
            elif op == _CHUNK_INFO:
                chunks.append(self._chunk_info(fields, data_at, length, offset))
            else:
                raise _DamageError(f"a record of op {op} in the index", offset)
            offset = after
        for chunk in chunks:
            unknown = sorted(chunk.connections - connections.keys())
            if unknown:
                raise _DamageError(
                    f"the chunk info of the chunk at byte {chunk.offset} names connection(s) "
                    f"{unknown} the index lacks",
                    chunk.offset,
                )
            if not self._after_header <= chunk.offset < self.index_pos:
                raise _DamageError(
                    f"a chunk info points at byte {chunk.offset}, outside the chunks",
                    chunk.offset,
                )
            if self._record(chunk.offset)[0] != _CHUNK:
                raise _DamageError(
                    f"a chunk info points at byte {chunk.offset}, which holds no chunk",
                    chunk.offset,
                )
        return _Index(connections, tuple(sorted(chunks, key=lambda c: c.offset)))

    def _chunk_info(
        self, fields: dict[bytes, bytes], at: int, length: int, offset: int
    ) -> _ChunkInfo:
        version = _u32(fields, b"ver", offset)
        if version != 1:
            raise _DamageError(f"a chunk info of version {version} (known: 1)", offset)
        count = _u32(fields, b"count", offset)
        if length != 8 * count:
            raise _DamageError(
                f"a chunk info of {count} connections holds {length} bytes, not {8 * count}",
                offset,
            )
        pairs = np.frombuffer(self._read(at, length, "a chunk info"), dtype="<u4").reshape(-1, 2)
        return _ChunkInfo(
            _u64(fields, b"chunk_pos", offset),
            _time(fields, b"start_time", offset),
            frozenset(pairs[:, 0].tolist()),
        )

    def _connection(
        self, fields: dict[bytes, bytes], data: bytes, offset: int
    ) -> tuple[int, Channel, Schema]:
        """A connection record's id, as the sink's channel and schema records."""
        conn = _u32(fields, b"conn", offset)
        topic = _text(fields, b"topic", offset)
        header = _fields(data, offset)
        kind = _text(header, b"type", offset)
        metadata = {"md5sum": _text(header, b"md5sum", offset)}
        for key in (b"callerid", b"latching"):
            if key in header:
                metadata[key.decode()] = _text(header, key, offset)
        definition = header.get(b"message_definition", b"")
        gid = self.ids + conn
        return (
            conn,
            Channel(id=gid, schema_id=gid, topic=topic, message_encoding="ros1", metadata=metadata),
            Schema(id=gid, name=kind, encoding="ros1msg", data=definition),
        )

    # --- chunks --------------------------------------------------------------------------------

    def _chunk_data(self, fields: dict[bytes, bytes], at: int, length: int, offset: int) -> bytes:
        """The chunk's records, decompressed to exactly the size it declares."""
        compression = _text(fields, b"compression", offset)
        size = _u32(fields, b"size", offset)
        if compression not in COMPRESSIONS:
            raise _DamageError(
                f"a chunk is compressed with {compression!r}, which this reader cannot "
                f"decompress (known: {', '.join(COMPRESSIONS)})",
                offset,
                "decompress the bag on a ROS 1 machine with `rosbag decompress FILE`",
            )
        if size > self.limits.max_chunk_bytes:
            raise _DamageError(
                f"a chunk claims {size} bytes decompressed, more than the "
                f"{self.limits.max_chunk_bytes} of ReaderConfig.max_chunk_bytes",
                offset,
            )
        data = self._read(at, length, "a chunk's records")
        out = _decompress(data, compression, size, offset)
        if len(out) != size:
            raise _DamageError(
                f"a chunk decompresses to {len(out)} bytes, it declares {size}", offset
            )
        return out

    def _split(
        self,
        data: bytes,
        at: int,
        wanted: set[int] | None,
        connections: dict[int, tuple[Channel, Schema]],
        define: _Define | None,
    ) -> Messages:
        """The messages on ``wanted`` connections (None: all) among the records ``data`` of the
        chunk at byte ``at``; connection records in it are handed to ``define`` (if given)."""
        channels: list[int] = []
        times: list[int] = []
        starts: list[int] = []
        ends: list[int] = []
        u32, stamp, starts_with = _U32.unpack_from, _TIME.unpack_from, data.startswith
        ids = self.ids
        pos, end = 0, len(data)
        while pos < end:
            if end - pos < 8:
                raise _DamageError(f"a record header inside the chunk is cut short (at {pos})", at)
            (header_length,) = u32(data, pos)
            head = pos + 4
            body = head + header_length + 4
            if body > end:
                raise _DamageError(
                    f"a record inside the chunk (at {pos}) claims a header of {header_length} "
                    f"bytes, more than the {end - head} left in the chunk",
                    at,
                )
            (length,) = u32(data, body - 4)
            after = body + length
            if after > end:
                raise _DamageError(
                    f"a record inside the chunk (at {pos}) claims {length} bytes of data, more "
                    f"than the {end - body} left in the chunk",
                    at,
                )
            if (
                header_length == 38
                and starts_with(_TIME_FIELD, head + 21)
                and (
                    (starts_with(_OP, head) and starts_with(_CONN, head + 8))
                    or (starts_with(_CONN, head) and starts_with(_OP, head + 13))
                )
            ):  # a message record, as the writers lay it out
                (conn,) = u32(data, head + (17 if data[head + 4] == 0x6F else 9))
                sec, nsec = stamp(data, head + 30)
                op = _MESSAGE
            else:
                fields = _fields(data[head : body - 4], at)
                op = _op(fields, at)
                if op == _MESSAGE:
                    conn = _u32(fields, b"conn", at)
                    sec, nsec = _stamp(fields, b"time", at)
            if op == _MESSAGE:
                if conn not in connections:
                    raise _DamageError(
                        f"a message (at {pos} in the chunk) is on connection {conn}, which the bag "
                        "has not defined",
                        at,
                    )
                if wanted is None or conn in wanted:
                    channels.append(ids + conn)
                    times.append(sec * _NS + nsec)
                    starts.append(body)
                    ends.append(after)
            elif op == _CONNECTION and define is not None:
                c, channel, schema = self._connection(fields, data[body:after], at)
                define(c, channel, schema)
            pos = after
        return Messages(
            data,
            np.array(channels, dtype=np.int64),
            np.array(times, dtype=np.int64),
            np.array(starts, dtype=np.int64),
            np.array(ends, dtype=np.int64),
        )


def _decompress(data: bytes, compression: str, size: int, at: int) -> bytes:
    """``data`` decompressed, to at most ``size`` bytes."""
    if compression == "none":
        return data
    if compression == "bz2":
        try:
            return bz2.BZ2Decompressor().decompress(data, max_length=size)
        except (OSError, EOFError, ValueError) as exc:
            raise _DamageError(f"a chunk does not decompress (bz2: {exc})", at) from None
    import lz4.frame  # type: ignore[import-untyped]

    try:
        out: bytes = lz4.frame.LZ4FrameDecompressor().decompress(data, max_length=size)
    except RuntimeError as exc:  # lz4's errors are RuntimeErrors
        raise _DamageError(f"a chunk does not decompress (lz4: {exc})", at) from None
    return out


# --- record headers ----------------------------------------------------------------------------


def _fields(raw: bytes, at: int) -> dict[bytes, bytes]:
    """The ``name=value`` fields of a record header (or a connection's header)."""
    out: dict[bytes, bytes] = {}
    pos, end = 0, len(raw)
    while pos < end:
        if end - pos < 4:
            raise _DamageError("a header field's length is cut short", at)
        (size,) = _U32.unpack_from(raw, pos)
        pos += 4
        if size > end - pos:
            raise _DamageError(
                f"a header field claims {size} bytes, more than the {end - pos} left in its header",
                at,
            )
        name, sep, value = raw[pos : pos + size].partition(b"=")
        if not sep:
            raise _DamageError("a header field without '='", at)
        out[name] = value
        pos += size
    return out


def _field(fields: dict[bytes, bytes], name: bytes, size: int | None, at: int) -> bytes:
    value = fields.get(name)
    if value is None:
        raise _DamageError(f"a record without its {name.decode()!r} field", at)
    if size is not None and len(value) != size:
        raise _DamageError(
            f"a record's {name.decode()!r} field holds {len(value)} bytes, not {size}", at
        )
    return value


def _op(fields: dict[bytes, bytes], at: int) -> int:
    return _field(fields, b"op", 1, at)[0]


def _u32(fields: dict[bytes, bytes], name: bytes, at: int) -> int:
    value: int = _U32.unpack(_field(fields, name, 4, at))[0]
    return value


def _u64(fields: dict[bytes, bytes], name: bytes, at: int) -> int:
    return int.from_bytes(_field(fields, name, 8, at), "little")


def _stamp(fields: dict[bytes, bytes], name: bytes, at: int) -> tuple[int, int]:
    sec, nsec = _TIME.unpack(_field(fields, name, 8, at))
    return sec, nsec


def _time(fields: dict[bytes, bytes], name: bytes, at: int) -> int:
    sec, nsec = _stamp(fields, name, at)
    return int(sec * _NS + nsec)


def _text(fields: dict[bytes, bytes], name: bytes, at: int) -> str:
    try:
        return _field(fields, name, None, at).decode("utf-8")
    except UnicodeDecodeError as exc:
        raise _DamageError(f"a record's {name.decode()!r} field is not UTF-8 ({exc})", at) from None
