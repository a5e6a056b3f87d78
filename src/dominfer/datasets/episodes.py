"""One episode of a dataset, made by a worker: record or read a log, ingest it, label it.

A job (:class:`EpisodeJob`) is either a problem to generate (task, objects, seed) or a log to
build from. :func:`run_job` does it and leaves its result in the work folder as
``ep-<index>/``: ``record.json`` (:class:`~dominfer.datasets.episode_record.EpisodeRecord`:
the episode's rows of ``episodes``, ``transitions``, ``problems`` and ``labels``, or the error
of a log that failed to ingest) and, when there is a log, ``log.mcap``, ``poses.parquet``,
``properties.parquet`` and ``atoms.parquet``. The folder is written under a temporary name and
renamed into place, so a finished episode is either there whole or not at all: a killed run
resumes by running the jobs that have no folder.

Jobs run in worker processes (local pool or Ray), so they are plain picklable values and
:func:`run_job` is a module-level function.
"""

from __future__ import annotations

import copyreg
import dataclasses
import enum
import json
import math
import os
import shutil
import tempfile
import types
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from dominfer.datasets.episode_record import RECORD, EpisodeRecord, EpisodeRows
from dominfer.datasets.labels import Label, LabelConfig, label_problem
from dominfer.datasets.manifest import sha256_file
from dominfer.errors import DatasetError, DominferError
from dominfer.ingest.pipeline import IngestConfig, IngestResult, ingest
from dominfer.logic.atoms import Atom
from dominfer.logic.task_problem import TaskProblem
from dominfer.logic.tasks import TASKS, sample_problem
from dominfer.logic.vocabulary import Vocabulary
from dominfer.rollout.demonstrator import DemoConfig, record_demo

LOG = "log.mcap"
POSES = "poses.parquet"
PROPERTIES = "properties.parquet"
ATOMS = "atoms.parquet"
# How far a log's first poses and sizes may be from the sampled problem of its task and seed for
# the log to count as a demonstration of that problem (tracker noise), metres.
POSE_TOLERANCE_M = 0.02
SIZE_TOLERANCE_M = 0.002


@dataclass(frozen=True)
class EpisodeJob:
    """One episode to make: a problem to generate, or a log to build from."""

    index: int  # the episode's index in the version
    task: str | None = None  # generate: the task; build: None (read from the log)
    n_objects: int | None = None
    seed: int | None = None
    log: str | None = None  # build: the source log's path

    @property
    def folder(self) -> str:
        """The name of the episode's folder in the work folder."""
        return f"ep-{self.index:06d}"


@dataclass(frozen=True)
class EpisodeConfig:
    """What every job of one build shares."""

    demo: DemoConfig = field(default_factory=DemoConfig)
    ingest: IngestConfig = field(default_factory=IngestConfig)
    label: LabelConfig = field(default_factory=LabelConfig)
    # Compute domain labels (the TAMP check); False keeps every episode unlabelled.
    labels: bool = True
    # The fingerprint the workers' vocabulary must have (the default vocabulary's).
    vocabulary_fingerprint: str = ""


def _mappingproxy(items: dict[Any, Any]) -> types.MappingProxyType[Any, Any]:
    return types.MappingProxyType(items)


def _pickle_mappingproxy(proxy: types.MappingProxyType[Any, Any]) -> tuple[Any, ...]:
    return _mappingproxy, (dict(proxy),)


# The frozen configs keep their mappings read-only as MappingProxyType, which pickle cannot send
# to a worker process as it is: send it as the dict it wraps, rewrapped on arrival.
copyreg.pickle(types.MappingProxyType, _pickle_mappingproxy)


def jsonable(value: Any) -> Any:
    """A config value as JSON: dataclasses as dicts, enums by value, sets sorted, inf as text."""
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: jsonable(getattr(value, f.name)) for f in dataclasses.fields(value)}
    if isinstance(value, enum.Enum):
        return jsonable(value.value)
    if isinstance(value, Mapping):
        return {str(k): jsonable(v) for k, v in sorted(value.items(), key=lambda kv: str(kv[0]))}
    if isinstance(value, frozenset | set):
        return sorted(jsonable(v) for v in value)
    if isinstance(value, tuple | list):
        return [jsonable(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return str(value)
    return value


def run_job(job: EpisodeJob, config: EpisodeConfig, work: str) -> str:
    """Make episode ``job`` into ``work/<job.folder>`` unless it is there; returns its status."""
    target = Path(work) / job.folder
    if (target / RECORD).exists():
        return EpisodeRecord.read(target).status
    vocab = Vocabulary.default()
    if config.vocabulary_fingerprint and vocab.fingerprint() != config.vocabulary_fingerprint:
        raise DatasetError(
            "this worker's vocabulary differs from the driver's",
            hint="run every worker with the same dominfer version",
        )
    stage = Path(tempfile.mkdtemp(prefix=f".{job.folder}.", suffix=".tmp", dir=work))
    try:
        if job.log is None:
            record = _generate(job, config, vocab, stage)
        else:
            record = _build(job, config, vocab, stage)
        record.write(stage)
        _place(stage, target)
    finally:
        shutil.rmtree(stage, ignore_errors=True)
    return record.status


def _place(stage: Path, target: Path) -> None:
    """Rename ``stage`` to ``target``; if another worker got there first, keep its copy (a job's
    output is determined by the job, so both are the same)."""
    try:
        os.rename(stage, target)
    except OSError:
        if not (target / RECORD).exists():
            raise


def _generate(
    job: EpisodeJob, config: EpisodeConfig, vocab: Vocabulary, stage: Path
) -> EpisodeRecord:
    if job.task is None or job.n_objects is None or job.seed is None:
        raise DatasetError(f"generate job {job.index} needs a task, an object count and a seed")
    problem = sample_problem(job.task, job.n_objects, job.seed)
    try:
        record_demo(job.task, job.n_objects, job.seed, stage / LOG, config.demo, vocab)
    except DominferError as exc:
        (stage / LOG).unlink(missing_ok=True)
        return _record(job, problem, None, None, "demo_failed", "generated", str(exc), vocab)
    result = ingest(stage / LOG, config.ingest, vocab)
    label = label_problem(problem, vocab, config.label) if config.labels else None
    _write_tables(result, stage)
    status = "unlabelled" if label is None else label.status
    return _record(job, problem, result, label, status, "generated", "", vocab, stage)


def _build(job: EpisodeJob, config: EpisodeConfig, vocab: Vocabulary, stage: Path) -> EpisodeRecord:
    source = Path(str(job.log))
    try:
        shutil.copyfile(source, stage / LOG)
        result = ingest(stage / LOG, config.ingest, vocab)
    except (DominferError, OSError) as exc:
        (stage / LOG).unlink(missing_ok=True)
        sha = sha256_file(source) if source.is_file() else None
        return EpisodeRecord.failure(job.index, source.name, sha, str(exc))
    problem = _known_problem(result)
    label = None
    if problem is not None and config.labels:
        label = label_problem(problem, vocab, config.label)
    status = "unlabelled" if label is None else label.status
    _write_tables(result, stage)
    return _record(job, problem, result, label, status, source.name, "", vocab, stage)


def _known_problem(result: IngestResult) -> TaskProblem | None:
    """The sampled problem a log records, when its scene names a known task and seed and the
    sample has the log's objects; else None (the log is kept unlabelled)."""
    scene = result.log.scene
    if scene.task is None or scene.seed is None or scene.task not in TASKS:
        return None
    movables = sum(not o.fixture for o in scene.objects)
    try:
        problem = sample_problem(scene.task, movables, scene.seed)
    except DominferError:
        return None
    if sorted((o.name, o.type) for o in problem.objects) != sorted(
        (o.name, o.type) for o in scene.objects
    ):
        return None
    first = result.log.poses.sort("t_ns").group_by("frame", maintain_order=True).first()
    at = {row["frame"]: (row["x"], row["y"], row["z"]) for row in first.iter_rows(named=True)}
    sizes = {o.name: o.size for o in scene.objects}
    for o in problem.objects:
        if max(abs(a - b) for a, b in zip(o.size, sizes[o.name], strict=True)) > SIZE_TOLERANCE_M:
            return None
        seen = at.get(o.name)
        if not o.fixture and (seen is None or math.dist(seen, o.position) > POSE_TOLERANCE_M):
            return None
    return problem


def _write_tables(result: IngestResult, stage: Path) -> None:
    result.log.poses.write_parquet(stage / POSES)
    result.log.properties.write_parquet(stage / PROPERTIES)
    result.series.intervals().write_parquet(stage / ATOMS)


def _atoms(state: frozenset[Atom]) -> list[str]:
    return sorted(str(a) for a in state)


def _record(
    job: EpisodeJob,
    problem: TaskProblem | None,
    result: IngestResult | None,
    label: Label | None,
    status: str,
    origin: str,
    detail: str,
    vocab: Vocabulary,
    stage: Path | None = None,
) -> EpisodeRecord:
    """The episode's rows (``episode_index`` and ``source_log`` are set on assembly)."""
    scene = result.log.scene if result is not None else None
    if problem is not None:
        episode_id = problem.name
        task_name: str | None = problem.task
        seed: int | None = problem.seed
        n_objects = problem.n_objects
        objects = [o.name for o in problem.objects]
    else:
        if scene is None:
            raise DatasetError(f"episode {job.index} has neither a problem nor a log")
        episode_id = Path(origin).stem
        task_name, seed = scene.task, scene.seed
        n_objects = sum(not o.fixture for o in scene.objects)
        objects = [o.name for o in scene.objects]
    steps = result.trajectory.steps if result is not None else ()
    episode = {
        "episode_id": episode_id,
        "task": task_name,
        "seed": seed,
        "n_objects": n_objects,
        "objects": objects,
        "source_sha256": None if stage is None else sha256_file(stage / LOG),
        "origin": origin,
        "label_status": status,
        "steps_from": "none" if not steps else result.method if result else "none",
        "num_steps": len(steps),
        "num_frames": 0 if result is None else result.series.num_steps,
        "start_ns": None if result is None else result.log.start_ns,
        "end_ns": None if result is None else result.log.end_ns,
        "detail": detail or (label.detail if label is not None else ""),
    }
    transitions = [
        {
            "step": i,
            "action": s.action.name,
            "arguments": list(s.action.objects),
            "pre": _atoms(s.pre),
            "post": _atoms(s.post),
            "start_ns": s.start_ns,
            "end_ns": s.end_ns,
            "source": s.source,
            "confidence": s.confidence,
        }
        for i, s in enumerate(steps)
    ]
    rows = EpisodeRows(
        episode,
        tuple(transitions),
        _problem_row(episode_id, problem, result, vocab),
        _label_row(episode_id, task_name, status, label, vocab),
    )
    return EpisodeRecord(status, job.index, rows, has_log=stage is not None)


def _problem_row(
    episode_id: str, problem: TaskProblem | None, result: IngestResult | None, vocab: Vocabulary
) -> dict[str, Any]:
    if problem is not None:
        return {
            "problem_id": episode_id,
            "task": problem.task,
            "seed": problem.seed,
            "n_objects": problem.n_objects,
            "objects": [o.name for o in problem.objects],
            "types": [o.type for o in problem.objects],
            "sizes": [list(o.size) for o in problem.objects],
            "positions": [list(o.position) for o in problem.objects],
            "yaws": [o.yaw for o in problem.objects],
            "properties": [json.dumps(dict(o.properties), sort_keys=True) for o in problem.objects],
            "initial_atoms": _atoms(problem.initial_state(vocab)),
            "goal_atoms": _atoms(problem.goal),
            "problem_json": problem.to_json(),
        }
    if result is None:
        raise DatasetError(f"problem {episode_id} has neither a problem nor a log")
    scene = result.log.scene
    first = result.log.poses.sort("t_ns").group_by("frame", maintain_order=True).first()
    at = {row["frame"]: [row["x"], row["y"], row["z"]] for row in first.iter_rows(named=True)}
    return {
        "problem_id": episode_id,
        "task": scene.task,
        "seed": scene.seed,
        "n_objects": sum(not o.fixture for o in scene.objects),
        "objects": [o.name for o in scene.objects],
        "types": [o.type for o in scene.objects],
        "sizes": [list(o.size) for o in scene.objects],
        "positions": [at.get(o.name) for o in scene.objects],
        "yaws": [None for _ in scene.objects],
        "properties": ["{}" for _ in scene.objects],
        "initial_atoms": _atoms(result.trajectory.initial_state),
        "goal_atoms": [],
        "problem_json": None,
    }


def _label_row(
    episode_id: str, task_name: str | None, status: str, label: Label | None, vocab: Vocabulary
) -> dict[str, Any]:
    vectors = None if label is None else label.vectors(vocab)
    return {
        "problem_id": episode_id,
        "task": task_name,
        "status": status,
        "y_p": None if vectors is None else vectors[0],
        "y_a": None if vectors is None else vectors[1],
        "predicates": [] if label is None else list(label.predicates),
        "actions": [] if label is None else list(label.actions),
        "domain_actions": [] if label is None else list(label.domain_actions),
        "method": None if label is None else "greedy-removal",
        "tried": [] if label is None else list(label.tried),
        "tamp_checks": 0 if label is None else label.tamp_checks,
        "queries": 0 if label is None else label.queries,
        "cached_queries": 0 if label is None else label.cached_queries,
        "task_planner_calls": 0 if label is None else label.task_planner_calls,
        "detail": "" if label is None else label.detail,
        "time_s": None if label is None else label.time_s,  # kept out of the tables
    }
