"""Per-task summaries of a version (label statuses, label sets) and the diff of two versions."""

from __future__ import annotations

import shutil
from collections import Counter
from pathlib import Path

from dominfer.datasets import Dataset
from dominfer.datasets.build import BuildConfig, GenerateConfig, build, generate
from dominfer.datasets.summary import (
    CountChange,
    FileChange,
    LabelSet,
    diff_versions,
    label_sets,
    task_summaries,
)
from dominfer.log_format import SceneInfo
from dominfer.logic.tasks import task
from tests.ingest.conftest import SCENE, LogWriter, reference_poses


def test_label_sets_count_the_labelled_problems_of_each_task(tiny_root: Path) -> None:
    ds = Dataset.open(tiny_root, "tiny@1.0.0")
    sets = label_sets(ds)
    assert set(sets) == {"stacking", "washing"}
    assert sum(sets["stacking"].values()) == sum(sets["washing"].values()) == 2
    labels = ds.table("labels").row(2, named=True)  # the first washing problem
    assert sets["washing"][LabelSet(tuple(labels["predicates"]), tuple(labels["actions"]))] >= 1
    reference = task("washing").reference_domain()
    for found in sets["washing"]:
        assert set(found.predicates) <= reference.predicate_names
        assert set(found.actions) <= reference.action_names


def test_task_summaries_give_statuses_and_the_most_frequent_label_set_first(
    tiny_root: Path,
) -> None:
    ds = Dataset.open(tiny_root, "tiny@1.0.0")
    summaries = task_summaries(ds)
    assert [(s.task, s.problems, s.statuses) for s in summaries] == [
        ("stacking", 2, (("labelled", 2),)),
        ("washing", 2, (("labelled", 2),)),
    ]
    for summary in summaries:
        counts = [n for _, n in summary.label_sets]
        assert counts == sorted(counts, reverse=True) and sum(counts) == 2
        assert Counter(dict(summary.label_sets)) == label_sets(ds)[summary.task]


def test_a_log_without_a_task_counts_only_its_own_statuses(tiny_root: Path, tmp_path: Path) -> None:
    logs = tmp_path / "logs"
    shutil.copytree(tiny_root / "tiny" / "1.0.0" / "logs", logs)
    poses = reference_poses(20)
    with LogWriter(logs / "human.mcap", "protobuf", SceneInfo(SCENE.objects)) as w:  # no task
        for k in range(20):
            items = [("world", f, p, q) for f, samples in poses.items() for _, p, q in [samples[k]]]
            w.transforms("/tf", poses["block0"][k][0], items)
    result = build(tmp_path / "ds", "mixed", [logs], BuildConfig(labels=False))
    summaries = task_summaries(Dataset.open(tmp_path / "ds", result.ref))
    assert [(s.task, s.problems, s.statuses, s.label_sets) for s in summaries] == [
        ("None", 1, (("unlabelled", 1),), ()),
        ("stacking", 2, (("unlabelled", 2),), ()),
        ("washing", 2, (("unlabelled", 2),), ()),
    ]


def test_a_version_against_itself_is_the_same_with_no_details(tiny_root: Path) -> None:
    ds = Dataset.open(tiny_root, "tiny@1.0.0")
    found = diff_versions(ds, ds)
    assert found.same and found.left == found.right == "tiny@1.0.0"
    assert found.files == found.tasks == found.label_sets == ()
    assert not found.build_config_differs


def test_diff_names_the_files_tasks_and_label_sets_that_differ(
    tiny_root: Path, tmp_path: Path
) -> None:
    root = tmp_path / "root"
    shutil.copytree(tiny_root, root)
    generate(root, "tiny", GenerateConfig(("stacking",), per_task=1, objects=(2,)), version="2.0.0")
    left, right = Dataset.open(root, "tiny@1.0.0"), Dataset.open(root, "tiny@2.0.0")
    found = diff_versions(left, right)
    assert not found.same and (found.left, found.right) == ("tiny@1.0.0", "tiny@2.0.0")
    changes = {f.path: f.change for f in found.files}
    assert changes["episodes.parquet"] == "changed"
    assert changes["logs/episode_000003.mcap"] == "removed"  # the second washing problem
    assert "logs/episode_000000.mcap" not in changes  # the same first stacking demonstration
    assert FileChange("logs/episode_000001.mcap", "removed") in found.files
    assert [f.path for f in found.files] == sorted(changes)
    assert found.build_config_differs
    assert found.tasks == (CountChange("stacking", 2, 1), CountChange("washing", 2, 0))
    washing = [c for c in found.label_sets if c.task == "washing"]
    assert len(washing) == 1 and washing[0].only_right == frozenset()
    assert washing[0].only_left == frozenset(label_sets(left)["washing"])
    # the other way round, what was removed is added
    back = diff_versions(right, left)
    assert FileChange("logs/episode_000003.mcap", "added") in back.files
    assert back.tasks == (CountChange("stacking", 1, 2), CountChange("washing", 0, 2))
