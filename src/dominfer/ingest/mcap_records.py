"""The records of an MCAP file, whole, cut short or damaged, handed to a :class:`RecordSink`.

A whole file (it ends with MCAP's magic and has a chunk index) is read through its index: only
the chunks of the topics the sink wants are decompressed, in the order the file holds them. A
file without an index, or cut short (a recording that crashed), is read from the start, record
by record, as far as it is intact; the sink is told where a cut file ends. A file that is not
MCAP, or damaged inside, is an :class:`~dominfer.errors.IngestError` naming it.
"""

from __future__ import annotations

import io
import struct
from typing import IO, Protocol

from mcap.exceptions import McapError
from mcap.reader import SeekingReader
from mcap.records import Channel, Message, Metadata, Schema
from mcap.stream_reader import StreamReader
from mcap.summary import Summary

from dominfer.errors import IngestError
from dominfer.ingest.problems import Place

MAGIC = b"\x89MCAP0\r\n"
"""The bytes an MCAP file starts and ends with."""

# what the mcap library, lz4 and struct raise on bytes that are not what they should be
_READ_ERRORS = (McapError, struct.error, ValueError, RuntimeError, EOFError, KeyError, IndexError)
_DAMAGED = (
    "`mcap doctor FILE` shows the damage and `mcap recover FILE -o FIXED.mcap` saves what is intact"
)


class RecordSink(Protocol):
    """What takes the records of a file."""

    last_time: int | None  # log time of the last message taken, for error messages

    def channel(self, channel: Channel, schema: Schema | None) -> None:
        """A channel, before any of its messages."""

    def metadata(self, record: Metadata) -> None:
        """A metadata record."""

    def message(self, message: Message) -> None:
        """A message (through the index: only those of :meth:`topics_to_read`)."""

    def topics_to_read(self) -> list[str]:
        """The topics whose messages are wanted, once every channel is known."""

    def truncated(self, size: int) -> None:
        """The file ends at byte ``size``, before its closing records."""


def scan(stream: IO[bytes], place: Place, sink: RecordSink) -> None:
    """Feed the records of the seekable binary ``stream`` (the file at ``place``) to ``sink``."""
    head = stream.read(len(MAGIC))
    if not head:
        raise place.error("the file is empty", hint="the recorder wrote nothing")
    if head != MAGIC:
        raise place.error(
            f"not an MCAP file: it starts with {head!r}",
            hint="convert ROS 1 bags and ROS 2 .db3 bags with `mcap convert` first",
        )
    size = stream.seek(0, io.SEEK_END)
    stream.seek(size - len(MAGIC))
    complete = size >= 2 * len(MAGIC) and stream.read(len(MAGIC)) == MAGIC
    if complete:
        try:
            reader = SeekingReader(stream, record_size_limit=size)
            summary = reader.get_summary()
        except _READ_ERRORS:
            summary = None  # a damaged summary: the data section may still be whole
        if summary is not None and summary.chunk_indexes:
            _scan_indexed(reader, summary, place, sink)
            return
    _scan_stream(stream, size, complete, place, sink)


def _scan_indexed(reader: SeekingReader, summary: Summary, place: Place, sink: RecordSink) -> None:
    for channel in summary.channels.values():
        sink.channel(channel, summary.schemas.get(channel.schema_id))
    try:
        for record in reader.iter_metadata():
            sink.metadata(record)
        topics = sink.topics_to_read()
        for _, _, message in reader.iter_messages(topics=topics, log_time_order=False):
            sink.message(message)
    except IngestError:
        raise
    except _READ_ERRORS as exc:
        raise place.error(
            f"the file is damaged ({type(exc).__name__}: {exc})", sink.last_time, _DAMAGED
        ) from None


def _scan_stream(
    stream: IO[bytes], size: int, complete: bool, place: Place, sink: RecordSink
) -> None:
    stream.seek(0)
    schemas: dict[int, Schema] = {}
    try:
        for record in StreamReader(stream, record_size_limit=size).records:
            if isinstance(record, Message):
                sink.message(record)
            elif isinstance(record, Channel):
                sink.channel(record, schemas.get(record.schema_id))
            elif isinstance(record, Schema):
                schemas[record.id] = record
            elif isinstance(record, Metadata):
                sink.metadata(record)
    except IngestError:
        raise
    except _READ_ERRORS as exc:
        if complete:
            raise place.error(
                f"the file is damaged near byte {stream.tell()} of {size} "
                f"({type(exc).__name__}: {exc})",
                sink.last_time,
                _DAMAGED,
            ) from None
        sink.truncated(size)
        return
    if not complete:  # the closing records are whole and only the last magic is cut
        sink.truncated(size)
