"""Build a version from logs, or generate one from the simulator: the library entry points.

``generate(root, name, GenerateConfig(...))`` samples ``per_task`` problems of each task (object
counts cycling through ``objects``, seeds ``seed, seed + 1, …`` per task), records a scripted
demonstration of each to MCAP, ingests and labels it (:mod:`dominfer.datasets.labels`).
``build(root, name, logs, BuildConfig(...))`` ingests existing logs (simulated or human,
with or without action labels); a log whose scene names a known task and seed is labelled, one
without is kept as ``unlabelled``, one that fails to ingest is skipped and recorded in the
manifest's ``skipped``.

Both run their episode jobs on an executor (:mod:`dominfer.executor`) into a work
folder ``<root>/<name>/.work/<config hash>/``, one finished episode per folder, then assemble the
tables and write the version in one step (:func:`~dominfer.datasets.store.write_version`) and
remove the work folder. A killed run, started again with the same config, finds the finished
episodes there and runs only the others; a config that was already built returns that version
unchanged. The tables depend only on the config and the sources, never on the executor, the
number of workers or the order jobs finished in, so the content fingerprint does too.
"""

from __future__ import annotations

import datetime as dt
import fcntl
import json
import os
import shutil
import time
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager, suppress
from dataclasses import dataclass, field
from functools import partial
from pathlib import Path
from typing import Any

import polars as pl

from dominfer import __version__
from dominfer.datasets.episode_record import RECORD, EpisodeRecord
from dominfer.datasets.episodes import (
    ATOMS,
    LOG,
    POSES,
    PROPERTIES,
    EpisodeConfig,
    EpisodeJob,
    jsonable,
    run_job,
)
from dominfer.datasets.labels import LabelConfig
from dominfer.datasets.manifest import (
    DATASET_FORMAT,
    DatasetInfo,
    FileEntry,
    Manifest,
    SourceLog,
    TableInfo,
    config_hash,
    sha256_file,
)
from dominfer.datasets.store import (
    check_name,
    next_version,
    parse_version,
    read_manifest,
    versions,
    write_version,
)
from dominfer.datasets.tables import TABLES, frame, schema_text, table_file
from dominfer.errors import DatasetError
from dominfer.executor import ExecutorConfig, parallel_map
from dominfer.ingest.pipeline import IngestConfig
from dominfer.logic.tasks import TASKS, task
from dominfer.logic.vocabulary import Vocabulary
from dominfer.rollout.demonstrator import DemoConfig

Progress = Callable[[int, int], None]  # (finished, total), called in the driver


@dataclass(frozen=True)
class GenerateConfig:
    """What ``generate`` samples and how it labels it."""

    # Tasks to sample, in this order (episode indices follow it).
    tasks: tuple[str, ...]
    # Problems per task.
    per_task: int = 30
    # Object counts, cycled through per task: 2 3 4 gives 2, 3, 4, 2, 3, 4, ...
    objects: tuple[int, ...] = (2, 3, 4)
    # Seed of a task's first problem; the i-th problem of a task has seed + i.
    seed: int = 0
    demo: DemoConfig = field(default_factory=DemoConfig)
    ingest: IngestConfig = field(default_factory=IngestConfig)
    label: LabelConfig = field(default_factory=LabelConfig)

    def __post_init__(self) -> None:
        if not self.tasks:
            raise DatasetError("generate needs at least one task")
        for name in self.tasks:
            task(name)  # an unknown name lists the known ones
        if len(set(self.tasks)) != len(self.tasks):
            raise DatasetError(f"a task is listed twice in {list(self.tasks)}")
        if self.per_task < 1:
            raise DatasetError(f"per_task must be >= 1, got {self.per_task}")
        if not self.objects:
            raise DatasetError("give at least one object count")
        for name in self.tasks:
            low, high = TASKS[name].min_objects, TASKS[name].max_objects
            bad = [n for n in self.objects if not low <= n <= high]
            if bad:
                raise DatasetError(
                    f"task {name} takes {low} to {high} objects, got {bad}", field="objects"
                )

    def jobs(self) -> list[EpisodeJob]:
        """Every episode to generate, in index order."""
        out: list[EpisodeJob] = []
        for name in self.tasks:
            for i in range(self.per_task):
                n = self.objects[i % len(self.objects)]
                out.append(EpisodeJob(len(out), name, n, self.seed + i))
        return out

    def to_dict(self) -> dict[str, Any]:
        """The config as a JSON value (manifest, config hash)."""
        return {
            "kind": "generate",
            "tasks": list(self.tasks),
            "per_task": self.per_task,
            "objects": list(self.objects),
            "seed": self.seed,
            "demo": jsonable(self.demo),
            "ingest": jsonable(self.ingest),
            "label": self.label.to_dict(),
        }


@dataclass(frozen=True)
class BuildConfig:
    """How ``build`` ingests and labels existing logs."""

    ingest: IngestConfig = field(default_factory=IngestConfig)
    label: LabelConfig = field(default_factory=LabelConfig)
    # Compute domain labels for logs of a known task and seed (the TAMP check).
    labels: bool = True

    def to_dict(self) -> dict[str, Any]:
        """The config as a JSON value (the sources are added by ``build``)."""
        return {
            "kind": "build",
            "ingest": jsonable(self.ingest),
            "label": self.label.to_dict() if self.labels else None,
        }


@dataclass(frozen=True)
class BuildResult:
    """What ``generate`` or ``build`` produced."""

    path: Path
    manifest: Manifest
    reused: bool  # the config was built before: that version is returned unchanged
    ran: int  # episode jobs run by this call (not found finished in the work folder)
    resumed: int  # episode jobs found finished in the work folder
    time_s: float

    @property
    def ref(self) -> str:
        """``name@version``."""
        return f"{self.manifest.name}@{self.manifest.version}"


def generate(
    root: str | Path,
    name: str,
    config: GenerateConfig,
    *,
    version: str | None = None,
    executor: ExecutorConfig | None = None,
    progress: Progress | None = None,
) -> BuildResult:
    """Generate version ``name@version`` in the simulator (module docstring)."""
    vocab = Vocabulary.default()
    episode = EpisodeConfig(config.demo, config.ingest, config.label, True, vocab.fingerprint())
    build_info = {**config.to_dict(), "vocabulary": vocab.fingerprint(), "format": DATASET_FORMAT}
    build_info["config_hash"] = config_hash(build_info)
    build_info["seeds"] = {
        t: [config.seed, config.seed + config.per_task - 1] for t in config.tasks
    }
    return _make(root, name, version, config.jobs(), episode, build_info, executor, progress)


def build(
    root: str | Path,
    name: str,
    logs: Sequence[str | Path],
    config: BuildConfig | None = None,
    *,
    version: str | None = None,
    executor: ExecutorConfig | None = None,
    progress: Progress | None = None,
) -> BuildResult:
    """Build version ``name@version`` from MCAP logs or folders of them (module docstring)."""
    cfg = config or BuildConfig()
    vocab = Vocabulary.default()
    files = _log_files(logs)
    episode = EpisodeConfig(DemoConfig(), cfg.ingest, cfg.label, cfg.labels, vocab.fingerprint())
    build_info = {
        **cfg.to_dict(),
        "vocabulary": vocab.fingerprint(),
        "format": DATASET_FORMAT,
        "sources": [{"name": p.name, "sha256": sha256_file(p)} for p in files],
    }
    build_info["config_hash"] = config_hash(build_info)
    jobs = [EpisodeJob(i, log=str(p)) for i, p in enumerate(files)]
    return _make(root, name, version, jobs, episode, build_info, executor, progress)


def _log_files(logs: Sequence[str | Path]) -> list[Path]:
    files: list[Path] = []
    for item in logs:
        path = Path(item)
        if path.is_dir():
            files.extend(sorted(path.rglob("*.mcap")))
        elif path.is_file():
            files.append(path)
        else:
            raise DatasetError("no such log or folder", file=path)
    if not files:
        raise DatasetError("no MCAP logs found", file=", ".join(map(str, logs)))
    return files


def find_built(root: str | Path, name: str, config_hash_: str) -> str | None:
    """The version of ``name`` built from the config with this hash, if there is one."""
    for v in reversed(versions(root, name)):
        if read_manifest(Path(root) / name / v).config_hash == config_hash_:
            return v
    return None


@contextmanager
def _locked(work: Path) -> Iterator[None]:
    """Hold the work folder's lock: one run per config at a time (freed when a process dies)."""
    work.mkdir(parents=True, exist_ok=True)
    with open(work / "lock", "w") as lock:
        try:
            fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise DatasetError(
                "another run is building this config", file=work, hint="wait for it to finish"
            ) from None
        yield


def _make(
    root: str | Path,
    name: str,
    version: str | None,
    jobs: list[EpisodeJob],
    episode: EpisodeConfig,
    build_info: dict[str, Any],
    executor: ExecutorConfig | None,
    progress: Progress | None,
) -> BuildResult:
    started = time.perf_counter()
    check_name(name)
    if version is not None:
        parse_version(version)
    chash = str(build_info["config_hash"])
    built = find_built(root, name, chash)
    if built is not None and version in (None, built):
        folder = Path(root) / name / built
        return BuildResult(folder, read_manifest(folder), True, 0, 0, 0.0)
    if version is not None and version in versions(root, name):
        raise DatasetError(
            f"dataset {name}@{version} exists and was built from another config",
            file=Path(root) / name / version,
            hint="versions are immutable; choose another --version",
        )
    work = Path(root) / name / ".work" / chash[:16]
    with _locked(work):
        (work / "config.json").write_text(json.dumps(build_info, indent=1), encoding="utf-8")
        finished = {j.index for j in jobs if (work / j.folder / RECORD).is_file()}
        todo = [j for j in jobs if j.index not in finished]
        count = len(finished)
        if progress is not None:
            progress(count, len(jobs))
        run = partial(run_job, config=episode, work=str(work))
        for _status in parallel_map(run, todo, executor or ExecutorConfig()):
            count += 1
            if progress is not None:
                progress(count, len(jobs))
        target_version = version or next_version(root, name)
        elapsed = time.perf_counter() - started
        stats = {
            "time_s": round(elapsed, 3),
            "episodes_run": len(todo),
            "episodes_resumed": len(finished),
        }
        path = write_version(
            root,
            name,
            target_version,
            lambda stage: _assemble(stage, work, jobs, name, target_version, build_info, stats),
        )
    shutil.rmtree(work, ignore_errors=True)
    _remove_empty(work.parent)
    manifest = read_manifest(path)
    return BuildResult(
        path, manifest, False, len(todo), len(finished), time.perf_counter() - started
    )


def _remove_empty(folder: Path) -> None:
    with suppress(OSError):
        folder.rmdir()


def _assemble(
    stage: Path,
    work: Path,
    jobs: list[EpisodeJob],
    name: str,
    version: str,
    build_info: dict[str, Any],
    stats: dict[str, Any],
) -> Manifest:
    """Write the tables and logs of the finished episodes into ``stage``; return the manifest."""
    vocab = Vocabulary.default()
    rows: dict[str, list[dict[str, Any]]] = {t: [] for t in TABLES}
    parts: dict[str, list[pl.DataFrame]] = {"poses": [], "properties": [], "atoms": []}
    sources: list[SourceLog] = []
    skipped: list[dict[str, str]] = []
    label_stats = {"tamp_checks": 0, "queries": 0, "label_time_s": 0.0}
    (stage / "logs").mkdir()
    index = 0  # episode indices of the version: skipped logs leave no gap
    for job in jobs:
        folder = work / job.folder
        record = EpisodeRecord.read(folder)
        made = record.rows
        if made is None:  # its log failed to ingest ("None": it could not even be read)
            skipped.append(
                {"source": record.origin, "sha256": str(record.sha256), "error": record.error}
            )
            continue
        episode = dict(made.episode)
        episode["episode_index"] = index
        episode["source_log"] = None
        if record.has_log:
            rel = f"logs/episode_{index:06d}.mcap"
            _link(folder / LOG, stage / rel)
            episode["source_log"] = rel
            sources.append(
                SourceLog(rel, str(episode["source_sha256"]), str(episode["origin"]), index)
            )
            for table, file in (("poses", POSES), ("properties", PROPERTIES), ("atoms", ATOMS)):
                part = pl.read_parquet(folder / file)
                parts[table].append(
                    part.select(pl.lit(index, pl.Int64).alias("episode_index"), pl.all())
                )
        rows["episodes"].append(episode)
        rows["transitions"].extend({**t, "episode_index": index} for t in made.transitions)
        rows["problems"].append({**made.problem, "episode_index": index})
        label = {**made.label, "episode_index": index}
        label_stats["tamp_checks"] += int(label["tamp_checks"])
        label_stats["queries"] += int(label["queries"])
        label_stats["label_time_s"] += float(label.pop("time_s") or 0.0)
        rows["labels"].append(label)
        index += 1
    files: list[FileEntry] = []
    counts: dict[str, int] = {}
    for table, schema in TABLES.items():
        if table in parts:
            df = (
                pl.concat(parts[table], how="vertical")
                if parts[table]
                else pl.DataFrame(schema=schema)
            )
            df = df.select(list(schema)).cast(schema)  # type: ignore[arg-type]
        else:
            df = frame(table, rows[table])
        path = stage / table_file(table)
        df.write_parquet(path, statistics=True)
        counts[table] = df.height
        files.append(
            FileEntry(table_file(table), sha256_file(path), path.stat().st_size, df.height)
        )
    for source in sources:
        path = stage / source.path
        files.append(FileEntry(source.path, source.sha256, path.stat().st_size))
    episodes = rows["episodes"]
    per_task: dict[str, int] = {}
    statuses: dict[str, int] = {}
    for e in episodes:
        per_task[str(e["task"])] = per_task.get(str(e["task"]), 0) + 1
        statuses[str(e["label_status"])] = statuses.get(str(e["label_status"]), 0) + 1
    info = DatasetInfo(
        total_episodes=len(episodes),
        total_transitions=counts["transitions"],
        total_pose_rows=counts["poses"],
        total_frames=sum(int(e["num_frames"]) for e in episodes),
        tasks=per_task,
        label_status=statuses,
        predicates=tuple(vocab.predicate_names),
        actions=tuple(vocab.action_names),
        tables={t: TableInfo(table_file(t), schema_text(t)) for t in TABLES},
        logs_path="logs/episode_{episode_index:06d}.mcap",
    )
    stats = {**stats, **label_stats}
    stats["label_time_s"] = round(float(stats["label_time_s"]), 3)
    return Manifest(
        name=name,
        version=version,
        created=dt.datetime.now(dt.UTC).isoformat(timespec="seconds"),
        dominfer_version=__version__,
        vocabulary_fingerprint=vocab.fingerprint(),
        plugins=vocab.plugins(),
        build=build_info,
        files=tuple(files),
        sources=tuple(sources),
        info=info,
        skipped=tuple(skipped),
        stats=stats,
    )


def _link(source: Path, target: Path) -> None:
    """Hard-link ``source`` to ``target`` (same file system), else copy it."""
    try:
        os.link(source, target)
    except OSError:
        shutil.copyfile(source, target)
