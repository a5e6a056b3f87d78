"""Tests of ``dominfer.ingest.read.mcap_records``: the index is used, damage of every kind is named.

Damaged files are made by hand (records written with the mcap library's record types, or bytes
of a whole file changed), so that each test knows exactly what is wrong and where.
"""

from __future__ import annotations

import json
import struct
import zlib
from pathlib import Path

import pytest
import zstandard
from mcap.data_stream import RecordBuilder
from mcap.records import (
    Channel,
    Chunk,
    DataEnd,
    Footer,
    Header,
    McapRecord,
    Message,
    Metadata,
    Schema,
)
from mcap.stream_reader import StreamReader, breakup_chunk
from polars.testing import assert_frame_equal

from dominfer.errors import IngestError
from dominfer.ingest.read import mcap_records
from dominfer.ingest.read.mcap_reader import ReaderConfig, read_log
from dominfer.log_format import SCENE_METADATA
from tests.ingest.conftest import SCENE, SECOND, LogWriter, write_reference

MAGIC = mcap_records.MAGIC
ID = (0.0, 0.0, 0.0, 1.0)
MESSAGE = struct.Struct("<BQHIQQ")  # opcode, length, channel, sequence, log time, publish time


def whole(*records: McapRecord) -> bytes:
    """A whole MCAP file of ``records``, ending with a footer without a summary."""
    builder = RecordBuilder()
    for record in (*records, DataEnd(0), Footer(0, 0, 0)):
        record.write(builder)
    return MAGIC + builder.end() + MAGIC


def message(channel: int, log_time: int, data: bytes, length: int | None = None) -> bytes:
    """A message record as it lies inside a chunk (``length`` overrides its length field)."""
    size = 2 + 4 + 8 + 8 + len(data) if length is None else length
    return MESSAGE.pack(0x05, size, channel, 0, log_time, log_time) + data


def a_log(chunk: bytes, compression: str = "", size: int | None = None) -> bytes:
    """A whole file: the scene, a JSON /tf channel and one chunk holding ``chunk``."""
    schema = Schema(id=1, name="foxglove.FrameTransforms", encoding="jsonschema", data=b"{}")
    channel = Channel(id=1, schema_id=1, topic="/tf", message_encoding="json", metadata={})
    data = zstandard.compress(chunk) if compression == "zstd" else chunk
    return whole(
        Header(profile="", library="tests"),
        Metadata(name=SCENE_METADATA, metadata=SCENE.to_metadata()),
        schema,
        channel,
        Chunk(
            compression=compression,
            data=data,
            message_start_time=0,
            message_end_time=0,
            uncompressed_crc=zlib.crc32(chunk),
            uncompressed_size=len(chunk) if size is None else size,
        ),
    )


def pose(t_s: int) -> bytes:
    transform = {
        "timestamp": {"sec": t_s, "nsec": 0},
        "parent_frame_id": "world",
        "child_frame_id": "block0",
        "translation": {"x": 0.5, "y": 0.0, "z": 0.02},
        "rotation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0},
    }
    return json.dumps({"transforms": [transform]}).encode()


def chunk_offsets(data: bytes) -> list[int]:
    """Offsets of the chunk records of a file, walking its records from the start."""
    out, pos = [], len(MAGIC)
    while pos < len(data) - len(MAGIC):
        opcode, length = struct.unpack_from("<BQ", data, pos)
        if opcode == 0x06:
            out.append(pos)
        if opcode == 0x02:
            break
        pos += 9 + length
    return out


def summary_records(data: bytes) -> list[tuple[int, int]]:
    """``(opcode, offset)`` of each record of a file's summary section."""
    footer = len(data) - len(MAGIC) - 29
    (start,) = struct.unpack_from("<Q", data, footer + 9)
    out, pos = [], start
    while pos < footer:
        opcode, length = struct.unpack_from("<BQ", data, pos)
        out.append((opcode, pos))
        pos += 9 + length
    return out


def without_summary_crc(data: bytearray) -> bytearray:
    data[-len(MAGIC) - 4 : -len(MAGIC)] = bytes(4)
    return data


# --- the index ---------------------------------------------------------------------------------


def test_an_intact_log_is_read_through_its_index(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    path, _ = write_reference(tmp_path / "log.mcap", "protobuf")

    def no_linear_scan(*args: object) -> None:
        raise AssertionError("the linear scan ran")

    with monkeypatch.context() as patch:
        patch.setattr(mcap_records, "_scan_linear", no_linear_scan)
        log = read_log(path)
    assert log.read_method == "index" and log.warnings == ()
    assert log.poses.height == 60
    plain, _ = write_reference(tmp_path / "plain.mcap", "protobuf", chunked=False)
    unindexed = read_log(plain)
    assert unindexed.read_method == "linear" and unindexed.warnings == ()
    assert_frame_equal(unindexed.poses, log.poses)


def test_only_chunks_holding_a_wanted_topic_are_decompressed(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    with LogWriter(tmp_path / "log.mcap", "protobuf", chunk_size=2048) as w:
        image = w.schema("sensor_msgs/msg/Image", "ros2msg", b"uint8[] data")
        for k in range(20):  # chunks of images only, then chunks of poses only
            w.raw("/camera/image", image, "cdr", bytes(1500), k * SECOND)
        for k in range(20):
            w.transforms("/tf", k * SECOND, [("world", "block0", (0.5, 0.0, 0.02), ID)])
    decompressed = []
    chunk_records = mcap_records._Reader.chunk_records

    def counted(self: mcap_records._Reader, chunk: mcap_records._ChunkAt) -> bytes:
        decompressed.append(chunk.offset)
        return chunk_records(self, chunk)

    monkeypatch.setattr(mcap_records._Reader, "chunk_records", counted)
    log = read_log(tmp_path / "log.mcap")
    assert log.read_method == "index" and log.poses.height == 20
    with (tmp_path / "log.mcap").open("rb") as f:  # which chunks hold poses, says the library
        chunks = [r for r in StreamReader(f, emit_chunks=True).records if isinstance(r, Chunk)]
    channels = [{m.channel_id for m in breakup_chunk(c) if isinstance(m, Message)} for c in chunks]
    tf = 2  # the channel ids: images 1, poses 2
    assert sum(tf in c for c in channels) == len(decompressed) < len(chunks) - 5


def records_of(data: bytes, opcode: int) -> list[int]:
    """Offsets of a file's top-level records of ``opcode``, up to the footer."""
    out, pos = [], len(MAGIC)
    while pos < len(data) - len(MAGIC):
        found, length = struct.unpack_from("<BQ", data, pos)
        if found == opcode:
            out.append(pos)
        if found == 0x02:
            break
        pos += 9 + length
    return out


def test_message_indexes_that_miss_a_message_are_not_trusted(tmp_path: Path) -> None:
    path, _ = write_reference(tmp_path / "log.mcap", "protobuf")
    intact = read_log(path)
    data = bytearray(path.read_bytes())
    first = records_of(bytes(data), 0x07)[0]  # a chunk's message index of one channel
    (size,) = struct.unpack_from("<I", data, first + 9 + 2)
    struct.pack_into("<I", data, first + 9 + 2, size - 16)  # its last message left out
    path.write_bytes(bytes(data))
    log = read_log(path)  # the chunk is walked record by record instead
    assert log.read_method == "index" and log.warnings == ()
    assert_frame_equal(log.poses, intact.poses)
    struct.pack_into("<I", data, first + 9 + 2, size)
    struct.pack_into("<I", data, first + 9 + 2, size + 10**6)  # entries beyond its record
    path.write_bytes(bytes(data))
    assert_frame_equal(read_log(path).poses, intact.poses)
    struct.pack_into("<I", data, first + 9 + 2, size)
    for offset in (3, 2**63 + 5, 2**64 - 1, 10**6):  # its first message put somewhere else
        struct.pack_into("<Q", data, first + 9 + 6 + 8, offset)
        path.write_bytes(bytes(data))
        assert_frame_equal(read_log(path).poses, intact.poses)


def test_a_damaged_summary_falls_back_to_the_linear_scan_with_a_warning(tmp_path: Path) -> None:
    path, _ = write_reference(tmp_path / "log.mcap", "protobuf")
    intact = read_log(path)
    data = bytearray(path.read_bytes())
    (index_at, *_) = [at for opcode, at in summary_records(bytes(data)) if opcode == 0x08]
    data[index_at + 9 + 16] ^= 0x40  # the chunk index's chunk_start_offset
    (tmp_path / "crc.mcap").write_bytes(bytes(data))
    (tmp_path / "offset.mcap").write_bytes(bytes(without_summary_crc(data)))
    for name, why in (("crc", "the summary's CRC does not match"), ("offset", "points at byte")):
        log = read_log(tmp_path / f"{name}.mcap")
        assert log.read_method == "linear", name
        (warning,) = log.warnings
        assert f"{name}.mcap" in warning.where
        assert "index cannot be used" in warning.what and why in warning.what
        assert_frame_equal(log.poses, intact.poses)


# --- damage ------------------------------------------------------------------------------------


@pytest.mark.parametrize("compression", ["zstd", "lz4"])
def test_a_damaged_compressed_chunk_is_an_error_naming_the_byte(
    tmp_path: Path, compression: str
) -> None:
    path = tmp_path / "log.mcap"
    with LogWriter(path, "protobuf", compression=compression) as w:  # type: ignore[arg-type]
        for k in range(40):
            w.transforms("/tf", k * SECOND, [("world", "block0", (0.5, 0.0, 0.02 * k), ID)])
    data = bytearray(path.read_bytes())
    first = chunk_offsets(bytes(data))[0]
    records = first + 9 + 28 + 4 + len(compression) + 8  # the compressed bytes
    frame = bytearray(data)
    frame[records : records + 4] = b"\x00\x11\x22\x33"  # not a frame's magic any more
    path.write_bytes(bytes(frame))
    with pytest.raises(IngestError, match=rf"log\.mcap.*damaged at byte {first} of .*does not "):
        read_log(path)
    middle = bytearray(data)
    for i in range(records + 20, records + 60):
        middle[i] ^= 0xA5
    path.write_bytes(bytes(middle))
    with pytest.raises(IngestError, match=rf"damaged at byte {first} of .*(decompress|CRC)"):
        read_log(path)


def test_lengths_and_times_beyond_int64_are_errors_not_overflows(tmp_path: Path) -> None:
    path = tmp_path / "log.mcap"
    path.write_bytes(a_log(message(1, SECOND, pose(1), length=2**63)))
    with pytest.raises(IngestError, match=r"claims 9223372036854775808 bytes, more than"):
        read_log(path)
    path.write_bytes(a_log(message(1, 2**63, pose(1))))
    with pytest.raises(IngestError, match=r"log time 9223372036854775808 ns, after the year 2262"):
        read_log(path)
    top = bytearray(a_log(message(1, SECOND, pose(1))))
    top[len(MAGIC) + 1 : len(MAGIC) + 9] = struct.pack("<Q", 2**64 - 1)  # the header's length
    path.write_bytes(bytes(top))
    with pytest.raises(IngestError, match=r"claims 18446744073709551615 bytes, more than"):
        read_log(path)
    path.write_bytes(a_log(message(1, SECOND, pose(1))))
    assert read_log(path).poses.height == 1  # the same file, intact


def test_a_chunk_that_claims_more_than_it_holds_is_refused_before_decompressing(
    tmp_path: Path,
) -> None:
    path = tmp_path / "log.mcap"
    records = message(1, SECOND, pose(1))
    path.write_bytes(a_log(records, "zstd", size=10**15))  # a petabyte
    with pytest.raises(IngestError, match=r"claims 1000000000000000 bytes decompressed, more "):
        read_log(path)
    path.write_bytes(a_log(records, "zstd", size=len(records) + 100))
    with pytest.raises(IngestError, match=rf"zstd frame declares {len(records)} bytes"):
        read_log(path)
    path.write_bytes(a_log(records, "zstd"))
    assert read_log(path).poses.height == 1
    with pytest.raises(IngestError, match=r"more than the 100 of ReaderConfig.max_chunk_bytes"):
        read_log(path, ReaderConfig(max_chunk_bytes=100))


def test_an_unknown_compression_is_named(tmp_path: Path) -> None:
    (tmp_path / "log.mcap").write_bytes(a_log(message(1, SECOND, pose(1)), "brotli"))
    with pytest.raises(IngestError, match=r"compressed with 'brotli', which this reader cannot"):
        read_log(tmp_path / "log.mcap")


def test_a_record_cut_inside_a_chunk_is_named(tmp_path: Path) -> None:
    records = message(1, SECOND, pose(1))
    (tmp_path / "log.mcap").write_bytes(a_log(records + records[:5]))
    with pytest.raises(IngestError, match=r"a record header inside the chunk is cut short"):
        read_log(tmp_path / "log.mcap")
    (tmp_path / "log.mcap").write_bytes(a_log(records + records[:20]))
    with pytest.raises(IngestError, match=rf"claims {len(records) - 9} bytes, more than the 11 "):
        read_log(tmp_path / "log.mcap")


def test_metadata_the_summary_does_not_index_is_found(tmp_path: Path) -> None:
    from mcap.writer import IndexType, Writer

    with (tmp_path / "log.mcap").open("wb") as f:
        writer = Writer(f, index_types=IndexType.ALL & ~IndexType.METADATA)
        writer.start()
        writer.add_metadata(SCENE_METADATA, SCENE.to_metadata())
        schema = writer.register_schema("foxglove.FrameTransforms", "jsonschema", b"{}")
        channel = writer.register_channel("/tf", "json", schema)
        writer.add_message(channel, SECOND, pose(1), SECOND)
        writer.finish()
    data = (tmp_path / "log.mcap").read_bytes()
    assert 0x0D not in [opcode for opcode, _ in summary_records(data)]  # no metadata index
    log = read_log(tmp_path / "log.mcap")
    assert log.read_method == "index" and log.scene == SCENE
