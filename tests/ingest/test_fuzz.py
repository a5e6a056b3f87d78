"""Fuzzing ingest in the suite: mutated bytes of generated logs end as a result or an IngestError.

The seeds are an MCAP log of dominfer's recorder, a JSON one, ROS 1 bags (uncompressed and lz4)
and a rosbag2 ``.db3`` file, these written by rosbags' writers.

A bounded run (a few seconds); ``benchmarks/fuzz_ingest.py N`` runs many more mutants, with
structured edits too, each in its own process with a time limit.
"""

from __future__ import annotations

import tempfile
from collections.abc import Iterator
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from dominfer.errors import DominferError
from dominfer.ingest import IngestConfig, ingest, read_log, write_outputs
from dominfer.ingest.atoms.series import SeriesConfig
from dominfer.ingest.read.mcap_reader import ReaderConfig
from dominfer.log_format import ActionLabel, PropertySample, SceneInfo, SceneObject
from dominfer.sim.recorder import McapRecorder
from tests.ingest.conftest import SECOND, LogWriter
from tests.ingest.read.bags import content_of, write_container

SCENE = SceneInfo(
    (
        SceneObject("table", "table", (0.9, 1.2, 0.05), fixture=True),
        SceneObject("block0", "block", (0.04, 0.04, 0.04)),
        SceneObject("block1", "block", (0.05, 0.05, 0.05)),
    ),
    task="fuzz",
    seed=0,
)
DOWN = (1.0, 0.0, 0.0, 0.0)
ID = (0.0, 0.0, 0.0, 1.0)
# a short clock keeps every example fast, whatever the mutation does to the times
CONFIG = IngestConfig(series=SeriesConfig(rate_hz=10.0, max_ticks=5_000))
# ROS containers hold no scene record
BAG_CONFIG = IngestConfig(reader=ReaderConfig(scene=SCENE), series=CONFIG.series)


def _poses(k: int) -> dict[str, tuple[tuple[float, float, float], tuple[float, ...]]]:
    held = 10 <= k < 20
    z = 0.09 if held else 0.3
    block0 = (0.4, 0.2 * (k >= 15), 0.02 + 0.05 * held + 0.05 * (k >= 20))
    return {
        "table": ((0.6, 0.0, -0.025), ID),
        "block0": (block0, ID),
        "block1": ((0.4, 0.2, 0.025), ID),
        "gripper": ((0.4, block0[1], z), DOWN),
    }


@pytest.fixture(scope="module")
def seeds() -> Iterator[list[tuple[bytes, IngestConfig]]]:
    """A recorder log (protobuf, zstd, labels, properties), a JSON log (lz4), and the recorder
    log as ROS 1 bags (uncompressed, lz4) and as a rosbag2 .db3 file (labels and properties as
    std_msgs/String), each with the config that reads it."""
    with tempfile.TemporaryDirectory() as tmp:
        recorded = Path(tmp) / "recorded.mcap"
        with McapRecorder(recorded, SCENE, chunk_size=2048) as rec:
            for k in range(30):
                t = k * SECOND // 10
                rec.write_poses(t, _poses(k))  # type: ignore[arg-type]
                rec.write_properties(PropertySample(t, {"gripper": {"width": 0.04}}))
            rec.write_action(ActionLabel("pick", ("block0",), SECOND, 2 * SECOND))
        json_log = Path(tmp) / "json.mcap"
        with LogWriter(json_log, "json", scene=SCENE) as w:
            for k in range(30):
                items = [("world", f, p, q) for f, (p, q) in _poses(k).items()]
                w.transforms("/tf", k * SECOND // 10, items)  # type: ignore[arg-type]
        content = content_of(read_log(recorded))
        (bag,) = write_container(content, "ros1-bag", Path(tmp) / "plain.bag")
        (lz4,) = write_container(content, "ros1-bag", Path(tmp) / "lz4.bag", compression="lz4")
        (folder,) = write_container(content, "rosbag2-sqlite3", Path(tmp) / "rosbag2")
        (db3,) = folder.glob("*.db3")
        yield [
            (recorded.read_bytes(), CONFIG),
            (json_log.read_bytes(), CONFIG),
            *((p.read_bytes(), BAG_CONFIG) for p in (bag, lz4, db3)),
        ]


def _mutate(data: bytes, edits: list[tuple[str, int, int]]) -> bytes:
    out = bytearray(data)
    for kind, at, size in edits:
        if not out:
            break
        at %= len(out)
        if kind == "flip":
            out[at] ^= 1 << (size % 8)
        elif kind == "set":
            out[at : at + 8] = (size % 2**64).to_bytes(8, "little")[: len(out) - at]
        elif kind == "truncate":
            del out[at:]
        elif kind == "delete":
            del out[at : at + size]
        else:  # duplicate a span somewhere else
            span = out[at : at + size]
            out[(at * 7 + size) % len(out) : (at * 7 + size) % len(out)] = span
    return bytes(out)


_edit = st.tuples(
    st.sampled_from(["flip", "set", "truncate", "delete", "duplicate"]),
    st.integers(0, 2**20),
    st.one_of(st.integers(1, 300), st.sampled_from([2**63, 2**64 - 1, 2**40])),
)


@settings(
    max_examples=40,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
@given(which=st.integers(0, 4), edits=st.lists(_edit, min_size=1, max_size=3))
def test_a_mutated_log_ingests_or_is_an_ingest_error(
    seeds: list[tuple[bytes, IngestConfig]], which: int, edits: list[tuple[str, int, int]]
) -> None:
    data, config = seeds[which]
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "mutant.log"  # found by its content
        path.write_bytes(_mutate(data, edits))
        try:
            result = ingest(path, config)
        except DominferError:
            return  # any other exception fails the test
        written = write_outputs(result, Path(tmp) / "out")
        assert all(p.stat().st_size > 0 for p in written)


def test_the_seeds_ingest_whole(seeds: list[tuple[bytes, IngestConfig]], tmp_path: Path) -> None:
    containers = []
    for i, (data, config) in enumerate(seeds):
        path = tmp_path / f"{i}.log"
        path.write_bytes(data)
        result = ingest(path, config)
        containers.append(result.log.container)
        assert result.log.read_method == "index" and result.log.warnings == ()
        assert result.series.changed_atoms()
    assert containers == ["mcap", "mcap", "ros1-bag", "ros1-bag", "db3"]
