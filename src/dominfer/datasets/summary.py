"""What a dataset version holds per task, and how two versions differ.

:func:`task_summaries` gives, per task, its problems by label status and the label sets found (a
label set: the predicates and actions a problem needs, by the TAMP check of
:mod:`~dominfer.datasets.labels`); :func:`diff_versions` compares two versions: their
fingerprints, the files added, removed or changed, the build configs, the problems per task and
the label sets. ``dominfer dataset show`` and ``dominfer dataset diff`` print them.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass
from typing import Literal

import polars as pl

from dominfer.datasets.dataset import Dataset


@dataclass(frozen=True, order=True)
class LabelSet:
    """The elements a labelled problem needs: its predicates and its actions, sorted."""

    predicates: tuple[str, ...]
    actions: tuple[str, ...]


def label_sets(dataset: Dataset) -> dict[str, Counter[LabelSet]]:
    """Per task, how many labelled problems have each label set."""
    labels = dataset.table("labels").filter(pl.col("status") == "labelled")
    out: dict[str, Counter[LabelSet]] = {}
    for row in labels.iter_rows(named=True):
        key = LabelSet(tuple(row["predicates"]), tuple(row["actions"]))
        out.setdefault(str(row["task"]), Counter())[key] += 1
    return out


@dataclass(frozen=True)
class TaskSummary:
    """One task of a version: its problems, their label statuses, the label sets found."""

    task: str  # "None" for logs whose scene names no task, as the manifest counts them
    problems: int
    statuses: tuple[tuple[str, int], ...]  # (label status, episodes), by status
    label_sets: tuple[tuple[LabelSet, int], ...]  # (label set, problems), most frequent first


def _statuses(dataset: Dataset) -> dict[str, Counter[str]]:
    """Per task (``"None"`` for none, as the manifest names it), its episodes' label statuses."""
    statuses: dict[str, Counter[str]] = {}
    for row in dataset.table("episodes").select("task", "label_status").iter_rows(named=True):
        statuses.setdefault(str(row["task"]), Counter())[str(row["label_status"])] += 1
    return statuses


def task_summaries(dataset: Dataset) -> tuple[TaskSummary, ...]:
    """Every task of ``dataset``, sorted by name."""
    sets = label_sets(dataset)
    return tuple(
        TaskSummary(
            task,
            statuses.total(),
            tuple(sorted(statuses.items())),
            tuple(sorted(sets.get(task, Counter()).items(), key=lambda item: (-item[1], item[0]))),
        )
        for task, statuses in sorted(_statuses(dataset).items())
    )


@dataclass(frozen=True)
class FileChange:
    """A file of one version that the other has not, or has with other content."""

    path: str
    change: Literal["added", "removed", "changed"]  # added: only in the right version


@dataclass(frozen=True)
class CountChange:
    """A task with a different number of problems in the two versions."""

    task: str
    left: int
    right: int


@dataclass(frozen=True)
class LabelSetChange:
    """A task whose label sets (or their counts) differ between the two versions."""

    task: str
    only_left: frozenset[LabelSet]
    only_right: frozenset[LabelSet]


@dataclass(frozen=True)
class VersionDiff:
    """How version ``right`` differs from ``left``; no details when their content is the same."""

    left: str  # NAME@VERSION
    right: str
    left_fingerprint: str
    right_fingerprint: str
    files: tuple[FileChange, ...] = ()  # by path
    build_config_differs: bool = False
    tasks: tuple[CountChange, ...] = ()  # by task
    label_sets: tuple[LabelSetChange, ...] = ()  # by task

    @property
    def same(self) -> bool:
        """Whether the two versions hold the same content (equal fingerprints)."""
        return self.left_fingerprint == self.right_fingerprint


def diff_versions(left: Dataset, right: Dataset) -> VersionDiff:
    """Compare two opened versions: files, build configs, problems per task, label sets."""
    ml, mr = left.manifest, right.manifest
    same = VersionDiff(left.ref, right.ref, ml.fingerprint, mr.fingerprint)
    if same.same:
        return same
    files_l = {f.path: f.sha256 for f in ml.files}
    files_r = {f.path: f.sha256 for f in mr.files}
    files: list[FileChange] = []
    for path in sorted(files_l.keys() | files_r.keys()):
        if path not in files_r:
            files.append(FileChange(path, "removed"))
        elif path not in files_l:
            files.append(FileChange(path, "added"))
        elif files_l[path] != files_r[path]:
            files.append(FileChange(path, "changed"))
    tasks_l = {task: n.total() for task, n in _statuses(left).items()}
    tasks_r = {task: n.total() for task, n in _statuses(right).items()}
    counts = tuple(
        CountChange(task, tasks_l.get(task, 0), tasks_r.get(task, 0))
        for task in sorted(tasks_l.keys() | tasks_r.keys())
        if tasks_l.get(task, 0) != tasks_r.get(task, 0)
    )
    sets_l, sets_r = label_sets(left), label_sets(right)
    changes = tuple(
        LabelSetChange(
            task,
            frozenset(sets_l.get(task, {})) - frozenset(sets_r.get(task, {})),
            frozenset(sets_r.get(task, {})) - frozenset(sets_l.get(task, {})),
        )
        for task in sorted(sets_l.keys() | sets_r.keys())
        if sets_l.get(task) != sets_r.get(task)
    )
    return VersionDiff(
        left.ref,
        right.ref,
        ml.fingerprint,
        mr.fingerprint,
        tuple(files),
        ml.config_hash != mr.config_hash,
        counts,
        changes,
    )
