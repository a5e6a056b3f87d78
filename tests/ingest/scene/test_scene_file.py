"""The scene file: YAML and JSON, round trips, the table's pose, and errors that say what to do."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import pytest

from dominfer.errors import IngestError
from dominfer.ingest import ingest
from dominfer.ingest.pipeline import IngestConfig
from dominfer.ingest.read.mcap_reader import ReaderConfig, read_log
from dominfer.ingest.scene.scene_file import (
    SceneEntry,
    SceneFile,
    read_scene,
    reader_config,
    write_scene,
)
from dominfer.log_format import SceneInfo, SceneObject
from dominfer.logic.atoms import Atom
from dominfer.rollout.human_tracker import Observation
from tests.ingest.conftest import SECOND, LogWriter
from tests.ingest.scene.conftest import HandDemo

SCENE_YAML = """\
# a human demonstration of stacking: two cubes seen by a tracker, the table known
task: stacking
objects:
  - name: cube_a
    type: block
    size: [0.04, 0.04, 0.04]
    color: [0.85, 0.15, 0.15, 1.0]
  - {name: cube_b, type: block, size: [0.05, 0.05, 0.05]}
  - name: table
    type: table
    size: [0.9, 1.2, 0.05]
    fixture: true
    pose: {position: [0.6, 0.0, -0.025]}
"""

ID = (0.0, 0.0, 0.0, 1.0)


def _write(folder: Path, text: str, name: str = "scene.yaml") -> Path:
    path = folder / name
    path.write_text(text)
    return path


def _cubes_log(path: Path, *, stacked_at: int = 20) -> Path:
    """cube_a set onto cube_b at sample ``stacked_at`` of 40 (0.1 s apart), no table frame and
    no scene record: what a tracker's log holds."""
    with LogWriter(path, "protobuf", scene=None) as w:
        for k in range(40):
            a = (0.5, 0.0, 0.07) if k >= stacked_at else (0.5, 0.2, 0.02)
            items = [("world", "cube_a", a, ID), ("world", "cube_b", (0.5, 0.0, 0.025), ID)]
            w.transforms("/tf", k * SECOND // 10, items)
    return path


def test_yaml_and_json_spellings_read_the_same(tmp_path: Path) -> None:
    yaml = read_scene(_write(tmp_path, SCENE_YAML))
    assert yaml.scene_info().names == ("cube_a", "cube_b", "table")
    assert yaml.task == "stacking" and yaml.seed is None
    assert yaml.entry("cube_b").object.color is None  # colour is optional
    assert yaml.entry("table").object.fixture and not yaml.entry("cube_a").object.fixture
    assert yaml.fixed_poses() == {"table": ((0.6, 0.0, -0.025), ID)}
    as_json = read_scene(_write(tmp_path, yaml.to_json(), "scene.json"))
    assert as_json.scene_info() == yaml.scene_info()
    assert as_json.fixed_poses() == yaml.fixed_poses()


def test_round_trips_through_both_writers(tmp_path: Path) -> None:
    scene = read_scene(_write(tmp_path, SCENE_YAML))
    for name in ("again.yaml", "again.json"):
        again = read_scene(write_scene(scene, tmp_path / name))
        assert again.scene_info() == scene.scene_info()
        assert again.fixed_poses() == scene.fixed_poses()
        assert [o.markers for o in again.objects] == [o.markers for o in scene.objects]
    info = SceneInfo(
        (SceneObject("a", "block", (0.04, 0.04, 0.04)), SceneObject("t", "table", (1, 1, 0.1))),
        task="sorting",
        seed=7,
    )
    made = SceneFile.from_info(info, {"t": ((0.5, 0.0, -0.05), ID)})
    again = read_scene(write_scene(made, tmp_path / "made.yaml"))
    assert again.scene_info() == info and again.fixed_poses() == made.fixed_poses()


COLUMNS_YAML = (
    SCENE_YAML
    + """\
lerobot_columns:
  cube_a: {position: [0, 1, 2], quaternion: [3, 4, 5, 6]}
  cube_b: {feature: observation.environment_state, position: [b_x, b_y, b_z], dirt: 3}
  gripper: {position: [7, 8, 9], width: gripper_width}
"""
)


def test_the_lerobot_columns_read_and_round_trip(tmp_path: Path) -> None:
    scene = read_scene(_write(tmp_path, COLUMNS_YAML))
    assert dict(scene.lerobot_columns["cube_a"]) == {
        "position": (0, 1, 2),
        "quaternion": (3, 4, 5, 6),
    }
    assert scene.lerobot_columns["cube_b"]["feature"] == "observation.environment_state"
    assert scene.lerobot_columns["cube_b"]["dirt"] == 3
    assert scene.lerobot_columns["gripper"]["width"] == "gripper_width"
    for name in ("again.yaml", "again.json"):
        assert read_scene(write_scene(scene, tmp_path / name)).lerobot_columns == (
            scene.lerobot_columns
        )
    assert not read_scene(_write(tmp_path, SCENE_YAML, "plain.yaml")).lerobot_columns


@pytest.mark.parametrize(
    ("columns", "message"),
    [
        ("  cube_c: {position: [0, 1, 2]}\n", "cube_c: not an object of the scene"),
        ("  cube_a: {quaternion: [3, 4, 5, 6]}\n", "needs 'position'"),
        ("  cube_a: {position: [0, 1]}\n", "position takes 3 column"),
        ("  cube_a: {position: [0, 1, 2], spin: 3}\n", "unknown key"),
        ("  cube_a: {position: [0, 1, -2]}\n", "an index"),
    ],
)
def test_bad_lerobot_columns_say_where(tmp_path: Path, columns: str, message: str) -> None:
    path = _write(tmp_path, SCENE_YAML + "lerobot_columns:\n" + columns)
    with pytest.raises(IngestError, match=message) as caught:
        read_scene(path)
    assert "lerobot_columns" in str(caught.value)


def test_the_json_of_older_ingest_scene_files_still_reads(tmp_path: Path) -> None:
    old = {
        "objects": [
            {"name": "cube_a", "type": "block", "size": [0.04] * 3, "color": None, "fixture": False}
        ],
        "task": "stacking",
        "seed": 2,
    }
    scene = read_scene(_write(tmp_path, json.dumps(old), "old.json"))
    assert scene.scene_info() == SceneInfo(
        (SceneObject("cube_a", "block", (0.04, 0.04, 0.04)),), "stacking", 2
    )


def test_the_table_pose_comes_from_the_scene_file(tmp_path: Path) -> None:
    log = _cubes_log(tmp_path / "tracker.mcap")
    config = reader_config(read_scene(_write(tmp_path, SCENE_YAML)))
    read = read_log(log, config)
    assert "table" in read.frames and read.scene.task == "stacking"
    table = read.poses.filter(read.poses["frame"] == "table")
    assert table.height == 1 and table.row(0, named=True)["z"] == -0.025
    result = ingest(log, IngestConfig(reader=config))
    first, last = result.series.state_at(0), result.series.state_at(-1)
    assert {Atom.parse("on_table(cube_a)"), Atom.parse("on_table(cube_b)")} <= first
    assert Atom.parse("on(cube_a,cube_b)") in last and Atom.parse("on_table(cube_b)") in last
    # without the table's pose the table is nowhere: said when read, an error when evaluated
    bare = IngestConfig(reader=replace(config, fixed_poses={}))
    assert any("without a pose" in str(w) for w in read_log(log, bare.reader).warnings)
    with pytest.raises(IngestError, match=r"no pose for object\(s\) table of the scene"):
        ingest(log, bare)


def test_a_frame_the_log_poses_wins_over_the_fixed_pose_which_must_agree(tmp_path: Path) -> None:
    log = _cubes_log(tmp_path / "tracker.mcap")
    scene = read_scene(_write(tmp_path, SCENE_YAML))

    def placed(pose: tuple[float, float, float]) -> SceneFile:
        return SceneFile(
            tuple(
                SceneEntry(o.object, pose=(pose, ID)) if o.name == "cube_a" else o
                for o in scene.objects
            ),
            scene.task,
        )

    read = read_log(log, reader_config(placed((0.505, 0.2, 0.02))))  # where it starts, ±5 mm
    cube = read.poses.filter(read.poses["frame"] == "cube_a")
    assert cube.height == 40 and cube["z"].max() == pytest.approx(0.07)
    (said,) = [str(w) for w in read.warnings if "is not used" in str(w)]
    assert "frame 'cube_a'" in said and "agree within 5 mm" in said
    with pytest.raises(IngestError, match=r"places 'cube_a' at \(0\.500, 0\.200, 0\.300\)") as e:
        read_log(log, reader_config(placed((0.5, 0.2, 0.3))))
    assert "never poses that frame there" in str(e.value)
    assert "drop `pose` from 'cube_a' in the scene file" in str(e.value)


def test_a_log_without_a_scene_names_the_option_and_the_field(tmp_path: Path) -> None:
    log = _cubes_log(tmp_path / "tracker.mcap")
    with pytest.raises(IngestError, match=r"no 'dominfer\.scene' metadata") as caught:
        read_log(log)
    assert "--scene" in str(caught.value) and "ReaderConfig(scene=" in str(caught.value)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("objects: []\n", "no objects"),
        ("objects:\n  - {name: a, type: block}\n", r"needs a size \[x, y, z\]"),
        ("objects:\n  - {name: a, size: [1, 1, 1]}\n", "needs a 'type'"),
        ("objects:\n  - {name: a, type: block, size: [1, 1]}\n", "size must be 3 numbers"),
        ("objects:\n  - {name: a, type: block, size: [1, 1, 1], colour: [1, 0, 0, 1]}\n", "colour"),
        ("objects:\n  - {name: a, type: block, size: [1, 1, 1], fixture: maybe}\n", "fixture"),
        ("format_version: 9\nobjects:\n  - {name: a, type: block, size: [1, 1, 1]}\n", "upgrade"),
        ("seed: x\nobjects:\n  - {name: a, type: block, size: [1, 1, 1]}\n", "seed must be"),
        (
            "objects:\n  - {name: t, type: table, size: [1, 1, 1], pose: {position: [0, 0]}}\n",
            "position must be 3 numbers",
        ),
        (
            "objects:\n  - {name: a, type: block, size: [1, 1, 1]}\n"
            "  - {name: a, type: block, size: [1, 1, 1]}\n",
            "listed twice",
        ),
    ],
)
def test_bad_scene_files_say_where(tmp_path: Path, text: str, message: str) -> None:
    path = _write(tmp_path, text)
    with pytest.raises(IngestError, match=message) as caught:
        read_scene(path)
    assert str(path) in str(caught.value)


def test_a_missing_or_misnamed_file(tmp_path: Path) -> None:
    with pytest.raises(IngestError, match="not found"):
        read_scene(tmp_path / "none.yaml")
    with pytest.raises(IngestError, match=r"\.yaml, \.yml or \.json"):
        write_scene(read_scene(_write(tmp_path, SCENE_YAML)), tmp_path / "scene.txt")


def test_the_readme_example_reads(tmp_path: Path) -> None:
    import re

    readme = (Path(__file__).resolve().parents[3] / "README.md").read_text()
    example, lerobot = re.findall(r"^```yaml\n(.*?)^```", readme, re.S | re.M)
    columns = read_scene(_write(tmp_path, lerobot, "lerobot.yaml")).lerobot_columns
    assert set(columns) == {"block0", "block1", "gripper"} and columns["gripper"]["width"] == 14
    (tmp_path / "meshes").mkdir()
    box = ["v 0 0 0", "v .08 0 0", "v .08 .08 0", "v 0 .08 0"]
    box += ["v 0 0 .1", "v .08 0 .1", "v .08 .08 .1", "v 0 .08 .1"]
    box += ["f 1 4 3 2", "f 5 6 7 8", "f 1 2 6 5", "f 2 3 7 6", "f 3 4 8 7", "f 4 1 5 8"]
    (tmp_path / "meshes" / "mug.obj").write_text("\n".join(box) + "\n")
    scene = read_scene(_write(tmp_path, example))
    assert scene.entry("mug").object.size == pytest.approx((0.08, 0.08, 0.1))
    assert scene.fixed_poses()["table"] == ((0.6, 0.0, -0.025), ID)


def _frames_at_the_bottom(demo: HandDemo) -> Observation:
    """The tracker's view with each cube's frame at the centre of its bottom face: the box
    centre minus half its height along the cube's own z axis."""
    from dominfer.logic.geometry import rotation_matrices

    sizes = {o.name: o.size for o in demo.motion.problem.objects}
    positions = {
        name: p - rotation_matrices(demo.seen.quaternions[name]) @ (0.0, 0.0, sizes[name][2] / 2)
        for name, p in demo.seen.positions.items()
    }
    return Observation(positions, demo.seen.quaternions, demo.seen.seen)


def test_a_tracker_whose_frames_sit_at_the_cubes_bottoms_gives_the_same_trajectory(
    hand_demo: HandDemo, tmp_path: Path
) -> None:
    from dominfer.rollout.human_files import write_recording

    bag, plain = write_recording(
        hand_demo.motion, _frames_at_the_bottom(hand_demo), tmp_path / "bottom.mcap", "ros2"
    )
    text = plain.read_text()
    assert "origin" not in text
    said = _write(
        tmp_path, text.replace("    type: block\n", "    type: block\n    origin: bottom\n")
    )
    scene = read_scene(said)
    assert scene.entry("block0").box_offset == (0.0, 0.0, 0.02)  # the centre, from the frame
    centred = ingest(
        hand_demo.path, IngestConfig(reader=reader_config(read_scene(hand_demo.scene_file)))
    )
    bottom = ingest(bag, IngestConfig(reader=reader_config(scene)))
    assert len(centred.trajectory.actions) == 4
    assert bottom.trajectory.actions == centred.trajectory.actions
    assert bottom.trajectory.initial_state == centred.trajectory.initial_state
    assert bottom.trajectory.final_state == centred.trajectory.final_state
    a, b = (r.log.poses.filter(r.log.poses["frame"] == "block1") for r in (centred, bottom))
    assert (a["z"] - b["z"]).abs().max() < 1e-9  # moved back to the box centre exactly
    # the same frames read as box centres put every cube 2 cm into what it stands on
    wrong = ingest(bag, IngestConfig(reader=reader_config(read_scene(plain))))
    assert wrong.trajectory.initial_state != centred.trajectory.initial_state
    # written back, the scene keeps the convention
    again = read_scene(write_scene(scene, tmp_path / "again.yaml"))
    assert (
        again.box_offsets() == scene.box_offsets() == {f"block{i}": (0, 0, 0.02) for i in range(3)}
    )


def test_origins_explicit_and_wrong(tmp_path: Path) -> None:
    base = "objects:\n  - {name: a, type: block, size: [0.04, 0.06, 0.1], origin: %s}\n"
    assert read_scene(_write(tmp_path, base % "top")).entry("a").box_offset == (0, 0, -0.05)
    offset = read_scene(_write(tmp_path, base % "[0.01, 0, -0.05]")).entry("a").box_offset
    assert offset == (-0.01, 0, 0.05)
    with pytest.raises(IngestError, match=r"unknown origin 'base'; give center, bottom, top"):
        read_scene(_write(tmp_path, base % "base"))
    with pytest.raises(IngestError, match=r"outside the box .* in metres"):
        read_scene(_write(tmp_path, base % "[0, 0, -50]"))  # millimetres


def test_a_dominfer_log_s_poses_are_not_moved_again(tmp_path: Path) -> None:
    from tests.ingest.conftest import SCENE

    path = tmp_path / "sim.mcap"
    with LogWriter(path, "protobuf", scene=SCENE) as w:
        for k in range(10):
            w.transforms("/tf", k * SECOND // 10, [("world", "block0", (0.5, 0, 0.02), ID)])
            w.transforms("/tf", k * SECOND // 10, [("world", "block1", (0.5, 0.2, 0.025), ID)])
    config = ReaderConfig(box_offsets={"block0": (0.0, 0.0, 0.02)})
    read = read_log(path, config)
    assert read.poses.filter(read.poses["frame"] == "block0")["z"].to_list() == [0.02] * 10
    assert any("box centres already" in str(w) for w in read.warnings)
