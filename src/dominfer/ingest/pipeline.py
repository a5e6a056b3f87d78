"""One log, end to end: read it, check its scene against it, evaluate the predicate series,
extract the logical trajectory.

``ingest(path)`` runs the steps; ``write_outputs`` stores what they produced in a folder:
``poses.parquet`` (the pose table), ``atoms.parquet`` (atom intervals: where each atom was true,
and with a ``status`` column where it was unknown too, for a log whose tracker lost a frame; see
:data:`~dominfer.ingest.tables.ATOM_STATUS_SCHEMA`) and ``trajectory.json`` (the logical
trajectory, human-readable). The three are written into a staging folder and moved
into place together (:func:`~dominfer.atomic.atomic_folder`), so a failure leaves the previous
outputs as they were, never a mix of old and new files.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from pathlib import Path

from dominfer.atomic import atomic_folder
from dominfer.errors import IngestError
from dominfer.ingest.atoms.series import AtomSeries, SeriesConfig, evaluate
from dominfer.ingest.atoms.trajectory import LogicalTrajectory, from_labels
from dominfer.ingest.read.mcap_reader import LogPaths, ReaderConfig, read_log
from dominfer.ingest.scene.checks import check_log, no_action_reasons
from dominfer.ingest.segment.segmentation import SegmentationConfig, segment
from dominfer.ingest.tables import IngestedLog
from dominfer.log_format import PLUGINS_EXTRA
from dominfer.logic.plugin_loading import parse_plugins_text, require_plugins
from dominfer.logic.vocabulary import Vocabulary

OUTPUT_FILES = ("poses.parquet", "atoms.parquet", "trajectory.json")


@dataclass(frozen=True)
class IngestConfig:
    """How a log is ingested: reading, the predicate series, and segmentation without labels."""

    reader: ReaderConfig = field(default_factory=ReaderConfig)
    series: SeriesConfig = field(default_factory=SeriesConfig)
    segmentation: SegmentationConfig = field(default_factory=SegmentationConfig)
    # Segment the log from its data even when it carries action labels.
    ignore_labels: bool = False


@dataclass(frozen=True)
class IngestResult:
    """What ingesting one log produced."""

    log: IngestedLog
    series: AtomSeries
    trajectory: LogicalTrajectory

    @property
    def method(self) -> str:
        """How the actions were obtained: ``labels`` or ``segmented``."""
        steps = self.trajectory.steps
        labelled = bool(steps) and all(s.source == "label" for s in steps)
        return "labels" if labelled else "segmented"

    def no_action_reasons(self) -> tuple[str, ...]:
        """Why the trajectory has no action (what never moved, what never rested); empty when
        it has actions. See :func:`~dominfer.ingest.scene.checks.no_action_reasons`."""
        if self.trajectory.steps:
            return ()
        reasons = no_action_reasons(self.log, self.series)
        return reasons or ("the objects moved and rested, but no move matched an action",)

    def require_actions(self) -> None:
        """IngestError saying why, when the trajectory has no action (for a caller that asked
        for one: ``dominfer ingest``, ``infer``)."""
        reasons = self.no_action_reasons()
        if reasons:
            raise IngestError(
                f"no action found: {'; '.join(reasons)}",
                file=self.log.source,
                hint="`dominfer ingest --print LOG` shows the states it read, and `dominfer viz "
                "LOG` draws the scene's boxes on the log's poses",
            )

    def summary(self) -> str:
        """A few lines about the log: duration, objects, changing atoms, actions, repairs."""
        log = self.log
        duration = (log.end_ns - log.start_ns) / 1e9
        movables = [o.name for o in log.scene.objects if not o.fixture]
        changed = self.series.changed_atoms()
        steps = self.trajectory.steps
        how = {"labels": "from the labels", "segmented": "segmented from the data"}[self.method]
        how = how if steps else "none found"
        lines = [
            f"{log.source}: {duration:.1f} s, {len(log.scene.objects)} objects "
            f"({len(movables)} movable: {', '.join(movables)})",
            f"  {self.read_line()}",
            f"  atoms that changed: {len(changed)} of {len(self.series.atoms)}",
        ]
        unknown = self.unknown_summary()
        if unknown:
            lines.append(f"  {unknown}")
        lines.append(
            f"  actions: {len(steps)} ({how}): "
            + ", ".join(str(s.action) for s in steps[:8])
            + (" …" if len(steps) > 8 else "")
        )
        lines.extend(f"  why: {reason}" for reason in self.no_action_reasons())
        for warning in log.warnings:
            lines.append(f"  warning: {warning}")
        return "\n".join(lines)

    def read_line(self) -> str:
        """What was read: the container, its files, the message encodings, the joints."""
        log = self.log
        files = len(log.files)
        parts = f", {files} files" if files > 1 else ""
        joints = log.joints.get_column("joint").n_unique()
        joined = f"; {joints} joints" if joints else ""
        encodings = ", ".join(log.encodings) or "none"
        return f"read: {log.container}{parts}; encodings: {encodings}{joined}"

    def unknown_summary(self) -> str | None:
        """One line counting what was not observed: the unknown intervals, the atoms they cover,
        and the steps with unknown atoms; None for a fully observed log."""
        series = self.series
        if not series.has_unknown:
            return None
        intervals = series.unknown_intervals()
        lengths = (intervals["t_end_ns"] - intervals["t_start_ns"]).to_numpy()
        seconds = float(lengths.sum()) / 1e9
        steps = self.trajectory.steps
        partial = sum(1 for s in steps if s.pre_unknown or s.post_unknown)
        inferred = sum(1 for s in steps if s.source == "inferred")
        text = (
            f"unknown: {intervals.height} intervals of {len(series.unknown_atoms())} atoms "
            f"({seconds:.1f} atom-seconds not observed); {partial} of {len(steps)} steps with "
            "unknown atoms"
        )
        return text + (f", {inferred} inferred from the rests" if inferred else "")


def ingest(
    path: LogPaths,
    config: IngestConfig | None = None,
    vocabulary: Vocabulary | None = None,
) -> IngestResult:
    """Read the log at ``path`` (a file or folder, or the files of one recording: see
    :func:`~dominfer.ingest.read.mcap_reader.read_log`), check its scene against it
    (:func:`~dominfer.ingest.scene.checks.check_log`: an IngestError naming the fix when they do
    not fit), evaluate every classifier on it, and extract its logical trajectory (from the
    action labels when the log has them, else by segmentation). A trajectory without actions is
    returned as it is; :meth:`IngestResult.require_actions` says why it has none."""
    cfg = config or IngestConfig()
    vocab = vocabulary or Vocabulary.default()
    log = read_log(path, cfg.reader)
    if log.scene.extra.get(PLUGINS_EXTRA):  # a recording of a plugin's task needs the plugin
        require_plugins(parse_plugins_text(log.scene.extra[PLUGINS_EXTRA]), log.files[0])
    found = check_log(log)  # a scene that does not fit the log stops here, with the fix named
    if found:
        log = replace(log, warnings=(*log.warnings, *found))
    series = evaluate(log, vocab, cfg.series)
    if log.labelled and not cfg.ignore_labels:
        trajectory = from_labels(series, log.actions)
    else:
        trajectory = segment(log, series, vocab, cfg.segmentation)
    return IngestResult(log, series, trajectory)


def write_outputs(result: IngestResult, out_dir: str | Path) -> tuple[Path, ...]:
    """Write ``poses.parquet``, ``atoms.parquet`` and ``trajectory.json`` into ``out_dir``,
    all three or none."""
    folder = Path(out_dir)
    with atomic_folder(folder, OUTPUT_FILES) as stage:
        poses, atoms, trajectory = (stage / name for name in OUTPUT_FILES)
        result.log.poses.write_parquet(poses)
        result.series.table().write_parquet(atoms)
        trajectory.write_text(result.trajectory.to_json(), encoding="utf-8")
    return tuple(folder / name for name in OUTPUT_FILES)
