"""Tests of ``dominfer.ingest.read.rosbag1``: ROS 1 bags cut short, without their index, damaged,
compressed in an unknown way, or with a definition that is not the standard one."""

from __future__ import annotations

import math
from pathlib import Path

import polars as pl
import pytest
from polars.testing import assert_frame_equal

from dominfer.errors import IngestError
from dominfer.ingest.read.mcap_reader import ReaderConfig, read_log
from dominfer.ingest.read.mcap_records import ScanLimits
from dominfer.ingest.read.places import Place
from dominfer.ingest.read.rosbag1 import Bag
from dominfer.ingest.tables import IngestedLog
from dominfer.log_format import SceneInfo, SceneObject
from tests.ingest.read.bags import Content, write_container

SECOND = 1_000_000_000
SCENE = SceneInfo((SceneObject("block0", "block", (0.04, 0.04, 0.04)),), task="stacking")
CONFIG = ReaderConfig(scene=SCENE)
ID = (0.0, 0.0, 0.0, 1.0)
TICKS = 600


def _content() -> Content:
    messages = []
    for k in range(TICKS):
        t = 1_000 * SECOND + k * SECOND // 30
        x = 0.4 + 0.1 * math.sin(k / 50)
        items = [("world", "block0", (x, 0.1, 0.02), ID), ("world", "gripper", (x, 0.1, 0.3), ID)]
        messages.append((t, "/tf", items))
    return Content(messages, SCENE)


@pytest.fixture(scope="module")
def bag(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A bag of 600 /tf messages in several chunks, uncompressed."""
    (path,) = write_container(_content(), "ros1-bag", tmp_path_factory.mktemp("bag") / "a.bag")
    return path


@pytest.fixture(scope="module")
def whole(bag: Path) -> IngestedLog:
    return read_log(bag, CONFIG)


def _copy(bag: Path, tmp_path: Path, data: bytes | None = None) -> Path:
    path = tmp_path / "copy.bag"
    path.write_bytes(bag.read_bytes() if data is None else data)
    return path


def _index_pos(data: bytes) -> int:
    at = data.index(b"index_pos=") + len(b"index_pos=")
    return int.from_bytes(data[at : at + 8], "little")


def _set_index_pos(data: bytes, value: int) -> bytes:
    at = data.index(b"index_pos=") + len(b"index_pos=")
    return data[:at] + value.to_bytes(8, "little") + data[at + 8 :]


def test_a_bag_is_read_through_its_index(whole: IngestedLog) -> None:
    assert whole.read_method == "index" and whole.warnings == ()
    assert whole.container == "ros1-bag" and whole.encodings == ("ros1",)
    assert whole.poses.filter(pl.col("frame") == "block0").height == TICKS


def test_a_bag_its_recorder_did_not_close_is_read_from_the_start(
    bag: Path, whole: IngestedLog, tmp_path: Path
) -> None:
    data = bag.read_bytes()
    path = _copy(bag, tmp_path, _set_index_pos(data, 0)[: _index_pos(data)])  # no index
    log = read_log(path, CONFIG)
    assert log.read_method == "linear"
    assert_frame_equal(log.poses, whole.poses)
    (warning,) = log.warnings
    assert "copy.bag" in warning.where and "truncated" in warning.what
    with pytest.raises(IngestError, match=r"copy\.bag: the file is truncated.*rosbag reindex"):
        read_log(path, ReaderConfig(scene=SCENE, truncated="error"))


def test_a_bag_cut_short_keeps_its_intact_chunks(
    bag: Path, whole: IngestedLog, tmp_path: Path
) -> None:
    data = bag.read_bytes()
    path = _copy(bag, tmp_path, data[: _index_pos(data) * 2 // 3])
    log = read_log(path, CONFIG)
    assert log.read_method == "linear"
    kept = log.poses.filter(pl.col("frame") == "block0").height
    assert 0 < kept < TICKS
    assert_frame_equal(log.poses, whole.poses.filter(pl.col("t_ns") <= log.end_ns))
    assert any("truncated at byte" in w.what for w in log.warnings)
    with pytest.raises(IngestError, match="before its first intact pose message"):
        read_log(_copy(bag, tmp_path, data[:5000]), CONFIG)


def test_a_damaged_index_is_read_around_with_a_warning(
    bag: Path, whole: IngestedLog, tmp_path: Path
) -> None:
    data = bytearray(bag.read_bytes())
    at = _index_pos(bytes(data))
    data[at : at + 4] = (2**31).to_bytes(4, "little")  # the index's first record claims 2 GiB
    log = read_log(_copy(bag, tmp_path, bytes(data)), CONFIG)
    assert log.read_method == "linear"
    assert_frame_equal(log.poses, whole.poses)
    (warning,) = log.warnings
    assert "index cannot be used" in warning.what and "rosbag reindex" in warning.what


def test_a_damaged_chunk_is_an_error_naming_the_file_and_byte(bag: Path, tmp_path: Path) -> None:
    data = bytearray(bag.read_bytes())
    at = data.index(b"compression=none")
    size_at = data.index(b"size=", at) + len(b"size=")
    data[size_at : size_at + 4] = (10**6).to_bytes(4, "little")  # it declares more than it holds
    path = _copy(bag, tmp_path, bytes(data))
    with pytest.raises(IngestError, match=r"copy\.bag: the file is damaged at byte \d+ of \d+: a "):
        read_log(path, CONFIG)


def test_an_unknown_compression_is_an_error_that_says_what_to_do(bag: Path, tmp_path: Path) -> None:
    path = _copy(bag, tmp_path, bag.read_bytes().replace(b"compression=none", b"compression=zstd"))
    with pytest.raises(
        IngestError, match=r"compressed with 'zstd'.*known: none, bz2, lz4.*rosbag decompress"
    ):
        read_log(path, CONFIG)


def test_a_chunk_larger_than_allowed_is_refused_before_it_is_read(bag: Path) -> None:
    with pytest.raises(IngestError, match=r"more than the 1000 of ReaderConfig\.max_chunk_bytes"):
        read_log(bag, ReaderConfig(scene=SCENE, max_chunk_bytes=1000))


def test_other_bag_versions_and_empty_files_are_errors(bag: Path, tmp_path: Path) -> None:
    path = _copy(bag, tmp_path, b"#ROSBAG V1.2\n" + bytes(100))
    with pytest.raises(
        IngestError, match=r"format '1\.2': only format 2\.0 is read.*rosbag filter"
    ):
        read_log(path, CONFIG)
    path = _copy(bag, tmp_path, b"#ROSBAG V2.0\n")
    with pytest.raises(IngestError, match=r"copy\.bag: the file is damaged at byte 13"):
        read_log(path, CONFIG)
    path.write_bytes(b"")
    with pytest.raises(IngestError, match="the file is empty"):
        read_log(path, CONFIG)


def test_a_definition_that_is_not_the_standard_one_is_not_read(tmp_path: Path) -> None:
    from rosbags.rosbag1 import Writer

    from tests.ingest.read.bags import ros1_message_bytes

    path = tmp_path / "custom.bag"
    with Writer(path) as writer:
        tf = writer.add_connection(
            "/tf", "tf2_msgs/msg/TFMessage", msgdef="int32 x", md5sum="0" * 32
        )
        writer.write(tf, SECOND, ros1_message_bytes("/tf", [("world", "b", (0, 0, 0), ID)]))
    with pytest.raises(
        IngestError,
        match=r"no pose topic can be read: /tf carries tf2_msgs/TFMessage \(ros1\), but its "
        r"definition \(MD5 0{32}\) is not the standard tf2_msgs/TFMessage",
    ):
        read_log(path, CONFIG)


def test_bags_read_as_one_keep_their_connections_apart(tmp_path: Path) -> None:
    """Two bags whose connection 0 is another topic in each."""
    content = _content()
    first = Content(content.messages[: TICKS // 2], SCENE)
    poses = [(t, "/tracker/block1", items) for t, _, items in content.messages[TICKS // 2 :]]
    (a,) = write_container(first, "ros1-bag", tmp_path / "a.bag")
    (b,) = write_container(Content(poses, SCENE), "ros1-bag", tmp_path / "b.bag")
    # b's only topic carries TFMessages too: its frames are block0 and gripper again
    log = read_log([b, a], CONFIG)
    assert log.files == (a, b)  # in the order of their start times
    assert log.poses.filter(pl.col("frame") == "block0").height == TICKS
    with a.open("rb") as stream:
        assert Bag(stream, Place(a), ScanLimits(), 0).start_time == 1_000 * SECOND


def test_an_empty_bag_has_no_pose_topic(tmp_path: Path) -> None:
    from rosbags.rosbag1 import Writer

    path = tmp_path / "empty.bag"
    with Writer(path):
        pass
    with pytest.raises(IngestError, match=r"empty\.bag: no pose topic"):
        read_log(path, CONFIG)


def _record(fields: list[tuple[bytes, bytes]], data: bytes) -> bytes:
    header = b"".join(len(k + b"=" + v).to_bytes(4, "little") + k + b"=" + v for k, v in fields)
    return len(header).to_bytes(4, "little") + header + len(data).to_bytes(4, "little") + data


@pytest.mark.parametrize(
    "order",
    [(b"conn", b"op", b"time"), (b"op", b"conn", b"time"), (b"time", b"conn", b"op")],
)
def test_message_records_are_read_whatever_their_field_order(
    order: tuple[bytes, ...], tmp_path: Path
) -> None:
    """rosbag (C++) writes a record's fields sorted by name, rosbags op first; others may not."""
    from tests.ingest.read.bags import ros1_message_bytes, ros1_typestore

    definition, md5 = ros1_typestore().generate_msgdef("tf2_msgs/msg/TFMessage")
    connection = [
        (b"topic", b"/tf"),
        (b"type", b"tf2_msgs/TFMessage"),
        (b"md5sum", md5.encode()),
        (b"message_definition", definition.encode()),
    ]
    records = _record(
        [(b"op", b"\x07"), (b"conn", bytes(4)), (b"topic", b"/tf")],
        b"".join(len(k + b"=" + v).to_bytes(4, "little") + k + b"=" + v for k, v in connection),
    )
    for k in range(5):
        t = (100 + k) * SECOND
        values = {
            b"op": b"\x02",
            b"conn": bytes(4),
            b"time": (t // SECOND).to_bytes(4, "little") + bytes(4),
        }
        body = ros1_message_bytes("/tf", [("world", "block0", (0.1 * k, 0.0, 0.02), ID)], t)
        records += _record([(name, values[name]) for name in order], body)
    chunk = _record(
        [
            (b"op", b"\x05"),
            (b"compression", b"none"),
            (b"size", len(records).to_bytes(4, "little")),
        ],
        records,
    )
    header = _record(
        [(b"op", b"\x03"), (b"index_pos", bytes(8)), (b"conn_count", bytes(4)),
         (b"chunk_count", bytes(4))],
        b" " * 4000,
    )  # fmt: skip
    path = tmp_path / "handmade.bag"
    path.write_bytes(b"#ROSBAG V2.0\n" + header + chunk)
    log = read_log(path, CONFIG)  # no index: read from the start
    assert log.poses.get_column("x").to_list() == pytest.approx([0.0, 0.1, 0.2, 0.3, 0.4])
    assert log.poses.get_column("t_ns").to_list() == [(100 + k) * SECOND for k in range(5)]


def test_an_index_pointing_at_no_chunk_is_read_around(
    bag: Path, whole: IngestedLog, tmp_path: Path
) -> None:
    data = bag.read_bytes()
    at = data.index(b"chunk_pos=", _index_pos(data)) + len(b"chunk_pos=")
    moved = data[:at] + (4096 + 13 + 1).to_bytes(8, "little") + data[at + 8 :]
    log = read_log(_copy(bag, tmp_path, moved), CONFIG)
    assert log.read_method == "linear"
    assert_frame_equal(log.poses, whole.poses)
    assert "index cannot be used" in log.warnings[0].what
