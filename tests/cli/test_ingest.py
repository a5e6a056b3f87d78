from __future__ import annotations

import json
from pathlib import Path

import pytest
from typer.testing import CliRunner

from dominfer.cli.main import app
from dominfer.logic.vocabulary import Vocabulary
from dominfer.rollout.demonstrator import DemoConfig, record_demo
from dominfer.rollout.human import HumanConfig, TrackerConfig, record_human_demo

runner = CliRunner()


@pytest.fixture(scope="module")
def logs(tmp_path_factory: pytest.TempPathFactory) -> Path:
    folder = tmp_path_factory.mktemp("logs")
    record_demo("stacking", 2, 0, folder / "stacking.mcap")
    record_demo("sorting", 2, 0, folder / "sorting.mcap", DemoConfig(labels=False))
    tracker = TrackerConfig(drop_rate=0.0, hide_carried=1.0)
    record_human_demo("stacking", 2, 0, folder / "hidden.mcap", HumanConfig(tracker=tracker))
    return folder


def test_ingest_writes_the_three_outputs_and_a_summary(logs: Path, tmp_path: Path) -> None:
    result = runner.invoke(app, ["ingest", str(logs / "stacking.mcap"), "--out", str(tmp_path)])
    assert result.exit_code == 0, result.output
    assert "actions: 2 (from the labels): pick(block" in result.output
    assert "atoms that changed" in result.output
    for name in ("poses.parquet", "atoms.parquet", "trajectory.json"):
        assert (tmp_path / name).stat().st_size > 0
    trajectory = json.loads((tmp_path / "trajectory.json").read_text())
    assert [s["action"].split("(")[0] for s in trajectory["steps"]] == ["pick", "stack"]


def test_ingest_print_writes_nothing(
    logs: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    result = runner.invoke(app, ["ingest", "--print", str(logs / "sorting.mcap")])
    assert result.exit_code == 0, result.output
    assert "place(block" in result.output and "[segmented" in result.output
    assert list(tmp_path.iterdir()) == []


def test_ingest_a_folder_keeps_going_past_a_bad_file(logs: Path, tmp_path: Path) -> None:
    folder = tmp_path / "in"
    folder.mkdir()
    for name in ("stacking.mcap", "sorting.mcap"):
        (folder / name).write_bytes((logs / name).read_bytes())
    (folder / "broken.mcap").write_bytes((logs / "stacking.mcap").read_bytes()[:300])
    out = tmp_path / "out"
    result = runner.invoke(app, ["ingest", str(folder), "--out", str(out)])
    assert result.exit_code == 1
    assert "broken.mcap" in result.output
    assert "1 of 3 logs failed" in result.output
    assert sorted(p.name for p in out.iterdir()) == ["sorting", "stacking"]


def test_ingest_a_folder_keeps_going_past_an_input_that_crashes(
    logs: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from dominfer.ingest import pipeline

    folder = tmp_path / "in"
    folder.mkdir()
    for name in ("crash.mcap", "sorting.mcap", "stacking.mcap"):
        (folder / name).write_bytes((logs / name.replace("crash", "stacking")).read_bytes())
    read_log = pipeline.read_log

    def read_or_crash(path: Path, config: object = None) -> object:
        if Path(path).name == "crash.mcap":
            raise ZeroDivisionError("a bug in the reader")
        return read_log(path, config)  # type: ignore[arg-type]

    monkeypatch.setattr(pipeline, "read_log", read_or_crash)
    out = tmp_path / "out"
    result = runner.invoke(app, ["ingest", str(folder), "--out", str(out)])
    assert result.exit_code == 1, result.output
    assert result.exception is None or isinstance(result.exception, SystemExit)
    assert "crash.mcap: unexpected ZeroDivisionError: a bug in the reader" in result.output
    assert "this is a bug in dominfer: please report it" in result.output
    assert "1 of 3 logs failed" in result.output
    assert sorted(p.name for p in out.iterdir()) == ["sorting", "stacking"]  # crash came first
    for name in ("sorting", "stacking"):
        assert (out / name / "trajectory.json").stat().st_size > 0


def test_ingest_needs_out_or_print(logs: Path) -> None:
    result = runner.invoke(app, ["ingest", str(logs / "stacking.mcap")])
    assert result.exit_code == 2
    assert "--print" in result.output


def test_ingest_options_change_the_result(logs: Path, tmp_path: Path) -> None:
    slow = runner.invoke(app, ["ingest", str(logs / "stacking.mcap"), "-o", str(tmp_path / "a")])
    fast = runner.invoke(
        app, ["ingest", str(logs / "stacking.mcap"), "-o", str(tmp_path / "b"), "--rate", "10"]
    )
    assert slow.exit_code == fast.exit_code == 0
    import polars as pl

    a = pl.read_parquet(tmp_path / "a" / "atoms.parquet")
    b = pl.read_parquet(tmp_path / "b" / "atoms.parquet")
    assert a.get_column("t_start_ns").to_list() != b.get_column("t_start_ns").to_list()


# --- robot logs of other containers --------------------------------------------------------------


@pytest.fixture(scope="module")
def bags(logs: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The stacking demo as a robot's recorder writes it: split ROS 1 bags (the blocks tracked
    in one PoseArray, the gripper called tracked_hand) with a scene file beside them, and a
    rosbag2 folder."""
    from dominfer.ingest import read_log
    from dominfer.ingest.scene.scene_file import SceneFile, write_scene
    from tests.ingest.read.bags import POSE_ARRAY, content_of, write_container

    folder = tmp_path_factory.mktemp("bags")
    log = read_log(logs / "stacking.mcap")
    write_container(content_of(log), "rosbag2-sqlite3", folder / "rosbag2")
    content = content_of(log)
    messages = []
    for t, topic, value in content.messages:
        if topic == "/tf":
            blocks = [(p, q) for _, child, p, q in value if child.startswith("block")]
            messages.append((t, "/tracker/blocks", ("world", blocks)))
            renamed = {"gripper": "tracked_hand"}
            value = [
                ("world", renamed.get(c, c), p, q)
                for _, c, p, q in value
                if c not in {"block0", "block1"}
            ]
        messages.append((t, topic, value))
    content.messages = messages
    content.types["/tracker/blocks"] = POSE_ARRAY
    write_container(content, "ros1-bag", folder / "split" / "demo.bag", parts=2)
    write_scene(SceneFile.from_info(log.scene), folder / "scene.yaml")
    return folder


def test_ingest_reads_split_bags_as_one_log_with_the_reading_options(
    logs: Path, bags: Path, tmp_path: Path
) -> None:
    parts = [str(bags / "split" / f"demo_{i}.bag") for i in (0, 1)]
    options = ["--scene", str(bags / "scene.yaml"), "--gripper-frame", "tracked_hand"]
    named = ["--frame-name", "/tracker/blocks=block0,block1"]
    result = runner.invoke(app, ["ingest", "--print", *parts, *options, *named])
    assert result.exit_code == 0, result.output
    expected = runner.invoke(app, ["ingest", "--print", str(logs / "stacking.mcap")])
    steps = [line for line in result.output.splitlines() if "[label]" in line]
    assert steps == [line for line in expected.output.splitlines() if "[label]" in line]
    assert len(steps) == 2
    assert "read: ros1-bag, 2 files; encodings: ros1" in result.output
    unnamed = runner.invoke(app, ["ingest", "--print", *parts, *options])  # blocks_0, blocks_1
    assert unnamed.exit_code == 1
    said = " ".join(unnamed.output.split())
    assert "no pose for object(s) block0, block1 of the scene" in said
    assert "The log's other frames: blocks_0 (moving), blocks_1 (moving)" in said  # PoseArray's
    assert "--frame-name TOPIC=NAME" in said


def test_ingest_writes_a_folder_of_containers_one_log_each(bags: Path, tmp_path: Path) -> None:
    out = tmp_path / "out"
    scene = ["--scene", str(bags / "scene.yaml")]
    named = ["--frame-name", "/tracker/blocks=block0,block1", "--gripper-frame", "tracked_hand"]
    result = runner.invoke(app, ["ingest", str(bags), "--out", str(out), *scene, *named])
    assert result.exit_code == 0, result.output
    assert sorted(p.name for p in out.iterdir()) == ["demo", "rosbag2"]
    assert "read: rosbag2-sqlite3; encodings: cdr" in result.output
    for name in ("demo", "rosbag2"):
        trajectory = json.loads((out / name / "trajectory.json").read_text())
        assert [s["action"].split("(")[0] for s in trajectory["steps"]] == ["pick", "stack"]


def test_ingest_print_names_the_steps_no_predicate_explains(
    logs: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    whole = Vocabulary.default()
    lacking = Vocabulary(
        whole.types, tuple(s for s in whole.specs if s.name != "on"), whole.actions
    )
    plain = runner.invoke(app, ["ingest", "--print", str(logs / "stacking.mcap")])
    assert plain.exit_code == 0 and "gap:" not in plain.output
    monkeypatch.setattr(Vocabulary, "default", classmethod(lambda cls: lacking))
    result = runner.invoke(app, ["ingest", "--print", str(logs / "stacking.mcap")])
    assert result.exit_code == 0, result.output
    (line,) = [text for text in result.output.splitlines() if "gap:" in text]
    assert "step 1 stack(block" in line and "rest(s) nowhere the vocabulary can say" in line


def test_ingest_print_counts_what_was_not_seen(logs: Path, tmp_path: Path) -> None:
    hidden = str(logs / "hidden.mcap")
    result = runner.invoke(app, ["ingest", "--print", hidden])
    assert result.exit_code == 0, result.output
    (line,) = [line for line in result.output.splitlines() if "unknown:" in line]
    assert "intervals of" in line and "2 of 2 steps with unknown atoms" in line
    assert "unknown 0 before" in result.output  # each step says how many
    plain = runner.invoke(app, ["ingest", "--print", str(logs / "sorting.mcap")])
    assert "unknown" not in plain.output  # a fully observed log prints as before
    kept = runner.invoke(app, ["ingest", "--print", hidden, "--keep-last-pose"])
    assert kept.exit_code == 0 and "unknown" not in kept.output
    written = runner.invoke(app, ["ingest", hidden, "-o", str(tmp_path / "h")])
    assert "unknown:" in written.output
    import polars as pl

    atoms = pl.read_parquet(tmp_path / "h" / "atoms.parquet")
    assert set(atoms.get_column("status")) == {"true", "unknown"}
    more = runner.invoke(app, ["ingest", "--print", hidden, "--max-unseen-frames", "200"])
    assert more.exit_code == 0 and "unknown" not in more.output  # the threshold is the option's
