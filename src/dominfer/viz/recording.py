"""Write dominfer's Rerun recordings: a log's, and an inference overlay on it.

:func:`write_log_recording` ingests a log and writes it as a ``.rrd`` file
(:mod:`dominfer.viz.log_recording`); :func:`write_overlay` writes the results of an inference run
(``report.json``) for that log (:mod:`dominfer.viz.inference_overlay`). Both carry the log's
:class:`~dominfer.viz.recording_ids.RecordingIds`, so opening them together, or merging them
with ``rerun rrd merge`` (also with Rerun's own import of the log), gives one recording.

Recordings are written offline to a file sink: no viewer is spawned and nothing goes over the
network. A file is written under a temporary name and moved into place only when complete, so a
failure never leaves a half-written recording where a good one was.
"""

from __future__ import annotations

import math
import tempfile
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

from dominfer.atomic import atomic_path
from dominfer.errors import IngestError, VizError
from dominfer.ingest.pipeline import IngestConfig, IngestResult, ingest
from dominfer.logic.vocabulary import Vocabulary
from dominfer.viz.blueprint import log_blueprint, overlay_blueprint
from dominfer.viz.log_recording import LogSummary, log_ingested
from dominfer.viz.recording_ids import RecordingIds, is_mcap, recording_ids
from dominfer.viz.rerun_tool import convert_mcap, merge_rrds
from dominfer.viz.robot import robot_model

if TYPE_CHECKING:
    from dominfer.viz.inference_overlay import OverlaySummary

Progress = Callable[[str], None]
"""Called with a few words before each long step (the CLI shows them)."""


@dataclass(frozen=True)
class VizConfig:
    """How recordings are made."""

    # How the log is read and its predicate series computed (as for `dominfer ingest`).
    ingest: IngestConfig = field(default_factory=IngestConfig)
    # Rate at which validation plans executed in simulation are sampled, frames per second.
    replay_hz: float = 30.0
    # Seed of the skills' random choices (IK restarts, placements) when plans are replayed.
    replay_seed: int = 0
    # Replay the validation plans of a report in simulation (needs PyBullet); False skips it.
    replay: bool = True
    # The robot's URDF, to draw a log whose joint states come from a real robot (a ROS bag);
    # None: the URDF a dominfer log carries, if any.
    urdf: Path | None = None

    def __post_init__(self) -> None:
        if not (math.isfinite(self.replay_hz) and 0 < self.replay_hz <= 1000):
            raise VizError(f"replay_hz must lie in (0, 1000] frames per second: {self.replay_hz}")


@dataclass(frozen=True)
class LogRecording:
    """A log's recording as written: where, with which ids, and what it holds."""

    path: Path
    ids: RecordingIds
    summary: LogSummary
    ingested: IngestResult = field(repr=False)


@contextmanager
def recording_file(
    out: str | Path,
    ids: RecordingIds,
    blueprint: Any,
    *,
    rerun_import: Path | None = None,
    packages: Path | None = None,
) -> Iterator[Any]:
    """A recording stream with ``ids`` that writes to ``out`` when the block ends without error.

    The stream saves to a temporary file beside ``out`` (with ``blueprint`` as its default
    layout); the file replaces ``out`` only after the block ends and the stream is flushed.
    With ``rerun_import`` (a log), Rerun's own import of that MCAP file, with the same ids, is
    merged into ``out`` as well (``rerun mcap convert`` then ``rerun rrd merge``), its robot's
    meshes found in ``packages`` (see :func:`~dominfer.viz.rerun_tool.convert_mcap`).
    """
    if rerun_import is None:
        with _stream_to(Path(out), ids, blueprint) as rec:
            yield rec
        return
    Path(out).parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix=".dominfer-viz-", dir=Path(out).parent) as tmp_dir:
        ours = Path(tmp_dir) / "dominfer.rrd"
        with _stream_to(ours, ids, blueprint) as rec:
            yield rec
        imported = convert_mcap(rerun_import, Path(tmp_dir) / "import.rrd", ids, packages=packages)
        merge_rrds([imported, ours], out)


@contextmanager
def _stream_to(out: Path, ids: RecordingIds, blueprint: Any) -> Iterator[Any]:
    import rerun as rr

    out.parent.mkdir(parents=True, exist_ok=True)
    with atomic_path(out) as tmp:
        rec = rr.RecordingStream(
            application_id=ids.application_id,
            recording_id=ids.recording_id,
            default_enabled=True,
        )
        if not rr.is_enabled(rec):
            raise VizError(
                "Rerun logging is switched off", hint="unset the RERUN environment variable"
            )
        rec.save(tmp, default_blueprint=blueprint)
        try:
            yield rec
            rec.flush()
        finally:
            rec.disconnect()  # closes the file sink: the footer is written
        if tmp.stat().st_size == 0:
            raise VizError("Rerun wrote an empty recording", out)


def _ingest(log: Path, config: VizConfig, progress: Progress | None) -> IngestResult:
    if progress:
        progress(f"ingesting {log.name}")
    if not log.exists():
        raise VizError("no such log", log)
    return ingest(log, config.ingest, Vocabulary.default())


def _mcap_to_import(log: Path, with_import: bool) -> Path | None:
    """The log for Rerun's own importer, which reads MCAP files only."""
    if not with_import:
        return None
    if log.is_dir() or not is_mcap(log):
        raise VizError(
            "Rerun's own importer reads MCAP files only, and this log is in another container",
            log,
            "leave out --with-import",
        )
    return log


def write_log_recording(
    log: str | Path,
    out: str | Path,
    config: VizConfig | None = None,
    progress: Progress | None = None,
    *,
    with_import: bool = False,
) -> LogRecording:
    """Ingest ``log`` and write its recording to ``out`` (3D world, predicate series, actions).

    ``with_import`` merges Rerun's own import of the MCAP file (its raw topics and ``/tf``) into
    the same file. The robot is drawn from ``config.urdf``, else from the URDF the log carries
    (:mod:`dominfer.viz.robot`).

    Bad input raises a :class:`~dominfer.errors.DominferError` (an ``IngestError`` for a log that
    does not read); ``out`` is then left as it was.
    """
    cfg = config or VizConfig()
    path = Path(log)
    result = _ingest(path, cfg, progress)
    ids = recording_ids(path)
    predicates = sorted({a.predicate for a in result.series.changed_atoms()})
    if progress:
        progress(f"writing {Path(out).name}")
    extra = _mcap_to_import(path, with_import)
    with robot_model(result.log, cfg.urdf) as robot:
        packages = None if robot is None else robot.packages
        blueprint = log_blueprint(predicates)
        with recording_file(out, ids, blueprint, rerun_import=extra, packages=packages) as rec:
            summary = log_ingested(rec, result, robot)
    return LogRecording(Path(out), ids, summary, result)


def write_overlay(
    log: str | Path,
    report: str | Path,
    out: str | Path,
    config: VizConfig | None = None,
    progress: Progress | None = None,
    *,
    with_import: bool = False,
) -> OverlaySummary:
    """Write the inference results of ``report`` (report.json) for ``log`` to ``out``.

    The overlay carries ``log``'s ids; it holds the inferred domain, the scores, the search trace,
    the estimator's input graphs for ``log`` and its state at each action (``log`` is ingested
    with ``config.ingest``) and, when the report lists them, the validation plans executed in
    simulation.
    ``with_import`` merges Rerun's own import of ``log`` into the same file.
    """
    from dominfer.viz.inference_overlay import log_overlay, read_report

    cfg = config or VizConfig()
    path = Path(log)
    if not path.exists():
        raise VizError("no such log", path)
    ids = recording_ids(path)
    value = read_report(report)
    validations = len(value.validation or ())
    result: IngestResult | None = None
    try:
        result = _ingest(path, cfg, progress)
    except IngestError as exc:  # the overlay still shows the report, without the log's graphs
        skipped = f"the log's scene graphs are left out, it does not ingest: {exc}"
    predicates = None
    if result is not None:
        predicates = sorted({a.predicate for a in result.series.changed_atoms()})
    if progress:
        progress(f"writing {Path(out).name}")
    extra = _mcap_to_import(path, with_import)
    blueprint = overlay_blueprint(predicates, validations)
    with recording_file(out, ids, blueprint, rerun_import=extra) as rec:
        summary = log_overlay(rec, value, cfg, progress, result)
    if result is None:
        summary = replace(summary, notes=(*summary.notes, skipped))
    demos = [Path(d) for d in value.demos]
    if demos and not any(d.name == path.name for d in demos):
        listed = ", ".join(d.name for d in demos)
        note = f"{path.name} is not among the demos the report was inferred from ({listed})"
        summary = replace(summary, notes=(*summary.notes, note))
    return summary
