"""The scene checked against its log before any work: each mistake a newcomer makes in a scene
file stops with an error that names the fix, and a log without actions says why."""

from __future__ import annotations

import re
from pathlib import Path

import pytest
from typer.testing import CliRunner

from dominfer.cli.main import app
from dominfer.errors import IngestError
from dominfer.ingest import ingest
from dominfer.ingest.pipeline import IngestConfig
from dominfer.ingest.scene.checks import known_object_types
from dominfer.ingest.scene.scene_file import read_scene, reader_config
from tests.ingest.scene.conftest import HandDemo

runner = CliRunner()
TABLE = re.compile(r"  - name: table\n(    .*\n)+")


def _scene(demo: HandDemo, folder: Path, edit: str = "", table: bool = True) -> Path:
    text = demo.scene_file.read_text()
    if not table:
        text = TABLE.sub("", text)
    for change in filter(None, edit.split(";")):
        old, new = change.split("=>")
        assert old in text, old
        text = text.replace(old, new)
    path = folder / "scene.yaml"
    path.write_text(text)
    return path


def _ingest(demo: HandDemo, scene: Path) -> None:
    ingest(demo.path, IngestConfig(reader=reader_config(read_scene(scene))))


def test_the_readme_s_scene_ingests_to_the_four_moves(hand_demo: HandDemo, tmp_path: Path) -> None:
    scene = read_scene(_scene(hand_demo, tmp_path))
    result = ingest(hand_demo.path, IngestConfig(reader=reader_config(scene)))
    assert len(result.trajectory.steps) == 4 and result.no_action_reasons() == ()


def test_a_scene_without_the_table_says_so_and_where_the_table_would_stand(
    hand_demo: HandDemo, tmp_path: Path
) -> None:
    scene = read_scene(_scene(hand_demo, tmp_path, table=False))
    result = ingest(hand_demo.path, IngestConfig(reader=reader_config(scene)))
    assert any("no table" in str(w) for w in result.log.warnings)  # said when read
    with pytest.raises(IngestError, match="the scene has no table nor any other fixture") as e:
        result.require_actions()  # and the first reason why no action was found
    said = str(e.value)
    assert "add the table to the scene file" in said
    # the suggested entry stands under the objects: its top within a few mm of z = 0
    z = float(re.search(r"pose: \{position: \[[-\d.]+, [-\d.]+, ([-\d.]+)\]", said).group(1))
    assert abs(z + 0.025) < 0.006


def test_sizes_in_millimetres_are_named_as_such(hand_demo: HandDemo, tmp_path: Path) -> None:
    scene = _scene(hand_demo, tmp_path, "[0.04, 0.04, 0.04]=>[40, 40, 40]")
    with pytest.raises(IngestError, match="sizes look like millimetres") as e:
        _ingest(hand_demo, scene)
    assert "give sizes in metres: [0.04, 0.04, 0.04]" in str(e.value)
    scene = _scene(hand_demo, tmp_path, "[0.04, 0.04, 0.04]=>[4, 4, 4]")
    with pytest.raises(IngestError, match="sizes look like centimetres"):
        _ingest(hand_demo, scene)
    table = _scene(hand_demo, tmp_path, "[0.9, 1.2, 0.05]=>[900, 1200, 50]")
    with pytest.raises(IngestError, match="sizes look like millimetres: 'table'"):
        _ingest(hand_demo, table)


def test_an_unknown_type_is_refused_when_the_scene_is_read(
    hand_demo: HandDemo, tmp_path: Path
) -> None:
    scene = _scene(hand_demo, tmp_path, "type: block=>type: cube")
    with pytest.raises(IngestError, match=r"unknown object type 'cube' \(did you mean 'block'\?\)"):
        read_scene(scene)  # before any log is read
    with pytest.raises(IngestError) as e:
        read_scene(scene)
    assert "of block0, block1, block2" in str(e.value)
    assert "known object types: " + ", ".join(known_object_types()) in str(e.value)
    assert "dominfer vocab" in str(e.value)


def test_a_misnamed_object_lists_the_log_s_frames(hand_demo: HandDemo, tmp_path: Path) -> None:
    scene = _scene(hand_demo, tmp_path, "name: block0=>name: blok0")
    with pytest.raises(IngestError, match=r"no pose for object\(s\) blok0 of the scene") as e:
        _ingest(hand_demo, scene)
    said = str(e.value)
    assert "block0 (moving), camera (static)" in said
    assert "'blok0' → 'block0'?" in said  # the nearest frame
    assert "give a fixture nothing tracks (the table) its `pose`" in said


def test_a_log_without_actions_says_why_and_ingest_exits_1(
    hand_demo: HandDemo, tmp_path: Path
) -> None:
    # the table 12 cm too high: nothing ever rests on it, and the bottom cube never moves
    scene = _scene(hand_demo, tmp_path, "0.0, -0.025]=>0.0, 0.1]")
    result = ingest(hand_demo.path, IngestConfig(reader=reader_config(read_scene(scene))))
    assert result.trajectory.steps == ()
    reasons = result.no_action_reasons()
    assert any("block2 never moved" in r for r in reasons)
    assert any(r.startswith("block2 never rests on anything") for r in reasons)
    printed = runner.invoke(app, ["ingest", "--print", str(hand_demo.path), "--scene", str(scene)])
    assert printed.exit_code == 1
    assert "0 step(s)" in printed.output  # the trajectory is shown, then why it is empty
    assert "error: " in printed.output and "no action found: " in printed.output
    out = tmp_path / "out"
    written = runner.invoke(
        app, ["ingest", str(hand_demo.path), "--scene", str(scene), "--out", str(out)]
    )
    assert written.exit_code == 1 and "why: block2 never moved" in written.output
    assert (out / "trajectory.json").is_file()  # what was read is still written


def test_print_shows_times_from_the_log_s_start_absolute_on_request(hand_demo: HandDemo) -> None:
    args = ["ingest", "--print", str(hand_demo.path), "--scene", str(hand_demo.scene_file)]
    relative = runner.invoke(app, args)
    absolute = runner.invoke(app, [*args, "--absolute-times"])
    assert relative.exit_code == absolute.exit_code == 0, relative.output
    first = re.search(r"^\s+0\s+([\d.]+)-", relative.output, re.M)
    stamped = re.search(r"^\s+0\s+([\d.]+)-", absolute.output, re.M)
    assert first and stamped
    assert 0 < float(first.group(1)) < 10  # seconds into the demo
    assert float(stamped.group(1)) > 1.6e9  # the tracker's Unix time
