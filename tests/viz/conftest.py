"""Fixtures of the viz tests: a recorded demo, its recording, a real inference report, and a
reader of .rrd files (Rerun's own, ``rerun.chunk.RrdReader``)."""

from __future__ import annotations

import os
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pytest
from typer.testing import CliRunner

from dominfer.cli.main import app
from dominfer.ingest import IngestResult, ingest
from dominfer.rollout.demonstrator import record_demo
from dominfer.viz.recording import LogRecording, write_log_recording

REAL_HOME = Path(os.path.expanduser("~"))
_RERUN_HOME_PATHS = (".config/rerun", ".local/share/rerun", ".cache/rerun", ".rerun")


def home_rerun_state() -> dict[str, float]:
    """Rerun's folders in the real home folder, with their modification times."""
    state = {}
    for rel in _RERUN_HOME_PATHS:
        path = REAL_HOME / rel
        if path.exists():
            state[rel] = max(p.stat().st_mtime for p in [path, *path.rglob("*")])
    return state


@pytest.fixture(scope="session", autouse=True)
def _home_untouched() -> Iterator[None]:
    """Fail the session if Rerun's CLI or SDK wrote into the real home folder."""
    before = home_rerun_state()
    yield
    assert home_rerun_state() == before, f"Rerun wrote into {REAL_HOME}"


@dataclass
class Rrd:
    """The chunks of one .rrd file, read back with Rerun's reader."""

    path: Path
    recordings: list[Any]
    blueprints: list[Any]
    chunks: list[Any]

    @property
    def entities(self) -> set[str]:
        """Every entity path, with Rerun's escapes (``a\\,b``) removed."""
        return {unescape(c.entity_path) for c in self.chunks}

    def batches(self, entity: str, *, static: bool | None = None) -> list[Any]:
        """The record batches of ``entity`` (static, temporal or both)."""
        return [
            c.to_record_batch()
            for c in self.chunks
            if unescape(c.entity_path) == entity and (static is None or c.is_static == static)
        ]

    def column(self, entity: str, name: str, *, static: bool | None = None) -> list[Any]:
        """The values of column ``name`` of ``entity``, over all its chunks, sorted by the
        first index column when there is one."""
        rows: list[tuple[Any, Any]] = []
        for batch in self.batches(entity, static=static):
            names = batch.schema.names
            if name not in names:
                continue
            values = batch.column(names.index(name)).to_pylist()
            index_name = next((n for n in names[1:] if ":" not in n), None)
            keys = (
                batch.column(names.index(index_name)).cast("int64").to_pylist()
                if index_name
                else [0] * len(values)
            )
            rows.extend(zip(keys, values, strict=True))
        rows.sort(key=lambda kv: kv[0])
        return [v for _, v in rows]

    def times(self, entity: str, timeline: str) -> list[int]:
        """The times (ns, or sequence numbers) of ``entity``'s rows on ``timeline``, sorted."""
        out: list[int] = []
        for batch in self.batches(entity, static=False):
            names = batch.schema.names
            if timeline in names:
                out.extend(batch.column(names.index(timeline)).cast("int64").to_pylist())
        return sorted(out)


def unescape(entity: str) -> str:
    """An entity path as written (Rerun prints ``/predicates/on/a\\,b``)."""
    return entity.replace("\\", "")


def read_rrd(path: Path) -> Rrd:
    """Read an .rrd file back with Rerun's own reader."""
    from rerun.chunk import RrdReader

    reader = RrdReader(path)
    return Rrd(path, reader.recordings(), reader.blueprints(), list(reader.stream()))


@pytest.fixture(scope="session")
def stacking_log(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A simulated stacking demonstration with two blocks and action labels."""
    path = tmp_path_factory.mktemp("viz_logs") / "stacking.mcap"
    record_demo("stacking", 2, 0, path)
    return path


@pytest.fixture(scope="session")
def ingested(stacking_log: Path) -> IngestResult:
    """The demonstration, ingested with the default settings."""
    return ingest(stacking_log)


@pytest.fixture(scope="session")
def log_recording(stacking_log: Path, tmp_path_factory: pytest.TempPathFactory) -> LogRecording:
    """The demonstration's recording."""
    return write_log_recording(stacking_log, tmp_path_factory.mktemp("viz_rrd") / "log.rrd")


@pytest.fixture(scope="session")
def log_rrd(log_recording: LogRecording) -> Rrd:
    """The demonstration's recording, read back."""
    return read_rrd(log_recording.path)


@pytest.fixture(scope="session")
def report_path(stacking_log: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """report.json of a real `dominfer infer` run on the demonstration (oracle prior)."""
    out = tmp_path_factory.mktemp("viz_infer")
    args = ["infer", str(stacking_log), "--prior", "oracle", "-k", "1", "-n", "2", "-o", str(out)]
    result = CliRunner().invoke(app, args)
    assert result.exit_code == 0, result.output
    return out / "report.json"
