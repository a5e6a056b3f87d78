"""Tests of ``dominfer.ingest.read.rosbag2``: compressed rosbag2 folders read as plain ones; damaged
databases and metadata are IngestErrors naming the file, never sqlite's or rosbags' own."""

from __future__ import annotations

import math
import sqlite3
from pathlib import Path

import pytest
from polars.testing import assert_frame_equal

from dominfer.errors import IngestError
from dominfer.ingest.read.mcap_reader import ReaderConfig, read_log
from dominfer.ingest.tables import IngestedLog
from dominfer.log_format import SceneInfo, SceneObject
from tests.ingest.read.bags import Content, write_container

SECOND = 1_000_000_000
SCENE = SceneInfo((SceneObject("block0", "block", (0.04, 0.04, 0.04)),), task="stacking")
ID = (0.0, 0.0, 0.0, 1.0)


def _content(ticks: int = 300) -> Content:
    messages = []
    for k in range(ticks):
        t = 5 * SECOND + k * SECOND // 30
        x = 0.4 + 0.1 * math.sin(k / 40)
        items = [("world", "block0", (x, 0.1, 0.02), ID), ("world", "gripper", (x, 0.1, 0.3), ID)]
        messages.append((t, "/tf", items))
    return Content(messages, SCENE)


@pytest.fixture(scope="module")
def plain(tmp_path_factory: pytest.TempPathFactory) -> IngestedLog:
    folder = tmp_path_factory.mktemp("plain") / "bag"
    (path,) = write_container(_content(), "rosbag2-sqlite3", folder)
    return read_log(path)


@pytest.mark.parametrize("storage", ["sqlite3", "mcap"])
@pytest.mark.parametrize("mode", ["MESSAGE", "FILE"])
def test_a_compressed_bag_reads_as_a_plain_one(
    plain: IngestedLog, storage: str, mode: str, tmp_path: Path
) -> None:
    from rosbags.rosbag2 import CompressionFormat, CompressionMode, StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore

    from tests.ingest.read import bags

    store = get_typestore(Stores.ROS2_HUMBLE)
    plugin = StoragePlugin.SQLITE3 if storage == "sqlite3" else StoragePlugin.MCAP
    writer = Writer(tmp_path / "bag", version=9, storage_plugin=plugin)
    writer.set_compression(getattr(CompressionMode, mode), CompressionFormat.ZSTD)
    with writer:
        tf = writer.add_connection("/tf", "tf2_msgs/msg/TFMessage", typestore=store)
        for t, _, items in _content().messages:
            msg = store.types["tf2_msgs/msg/TFMessage"](
                [bags._transform_stamped(store.types, item, t, 0, ros1=False) for item in items]
            )
            writer.write(tf, t, store.serialize_cdr(msg, "tf2_msgs/msg/TFMessage"))
    log = read_log(tmp_path / "bag", ReaderConfig(scene=SCENE))
    assert log.container == f"rosbag2-{storage}"
    assert_frame_equal(log.poses, plain.poses)


def _db3(tmp_path: Path) -> Path:
    (folder,) = write_container(_content(), "rosbag2-sqlite3", tmp_path / "bag")
    (db3,) = folder.glob("*.db3")
    return db3


def test_a_damaged_database_is_an_ingest_error(tmp_path: Path) -> None:
    db3 = _db3(tmp_path)
    data = bytearray(db3.read_bytes())
    for page in range(2, len(data) // 4096):  # every page after the schema's, overwritten
        data[page * 4096 : page * 4096 + 64] = b"\xff" * 64
    db3.write_bytes(bytes(data))
    with pytest.raises(IngestError, match=r"bag\.db3: the database is damaged .*malformed"):
        read_log(tmp_path / "bag")


def test_rows_that_are_no_messages_are_ingest_errors(tmp_path: Path) -> None:
    db3 = _db3(tmp_path)
    with sqlite3.connect(db3) as db:
        db.execute("UPDATE messages SET data = 'text' WHERE id = 5")
    db.close()
    with pytest.raises(IngestError, match=r"bag\.db3 at t=\d+ ns: a message's data is str"):
        read_log(db3, ReaderConfig(scene=SCENE))
    with sqlite3.connect(db3) as db:
        db.execute("UPDATE messages SET data = x'00', timestamp = -1 WHERE id = 5")
    db.close()
    with pytest.raises(IngestError, match="a message has timestamp -1: log times are integer"):
        read_log(db3, ReaderConfig(scene=SCENE))


def test_metadata_naming_what_is_not_read_is_an_error(tmp_path: Path) -> None:
    db3 = _db3(tmp_path)
    metadata = db3.parent / "metadata.yaml"
    text = metadata.read_text()
    metadata.write_text(
        text.replace("storage_identifier: sqlite3", "storage_identifier: rosbag_v2")
    )
    with pytest.raises(IngestError, match=r"storage is 'rosbag_v2': read are sqlite3, mcap"):
        read_log(db3.parent)
    metadata.write_text(
        text.replace("compression_mode: ''", "compression_mode: FILE").replace(
            "compression_format: ''", "compression_format: lz4"
        )
    )
    with pytest.raises(IngestError, match="compressed by file with 'lz4'"):
        read_log(db3.parent)


@pytest.mark.parametrize(
    ("column", "value"),
    [
        ("name", "CAST(x'ff2f7466' AS TEXT)"),  # not UTF-8
        ("offered_qos_profiles", "'- 5'"),  # YAML, but no QoS profile
        ("name", "x'2f7466'"),  # bytes, not a name
    ],
)
def test_a_topics_table_rosbags_cannot_read_is_an_ingest_error(
    column: str, value: str, tmp_path: Path
) -> None:
    db3 = _db3(tmp_path)
    with sqlite3.connect(db3) as db:
        db.execute(f"UPDATE topics SET {column} = {value}")
    db.close()
    with pytest.raises(IngestError, match=r"bag\.db3: (the database cannot be read|the topics)"):
        read_log(db3, ReaderConfig(scene=SCENE))
