from __future__ import annotations

from pathlib import Path

import numpy as np
import polars as pl
import pytest

from dominfer.errors import DominferError, IngestError, VizError
from dominfer.ingest import IngestConfig, IngestResult, SeriesConfig, write_outputs
from dominfer.log_format import GRIPPER_FRAME, PropertySample, SceneInfo, SceneObject
from dominfer.logic.atoms import Atom
from dominfer.sim.recorder import McapRecorder
from dominfer.viz.log_recording import (
    ACTIONS,
    LOG_TIMELINE,
    atom_entity,
    finger_centers,
    object_entity,
)
from dominfer.viz.recording import LogRecording, VizConfig, write_log_recording
from dominfer.viz.recording_ids import recording_ids

from .conftest import Rrd, read_rrd


def test_the_recording_carries_the_logs_ids_and_a_blueprint(
    log_recording: LogRecording, log_rrd: Rrd, stacking_log: Path
) -> None:
    ids = recording_ids(stacking_log)
    assert log_recording.ids == ids
    [store] = log_rrd.recordings
    assert (store.application_id, store.recording_id) == (ids.application_id, ids.recording_id)
    assert len(log_rrd.blueprints) == 1


def test_every_object_and_the_gripper_move_at_the_logs_timestamps(
    log_rrd: Rrd, ingested: IngestResult
) -> None:
    poses = ingested.log.poses
    frames = [*ingested.log.scene.names, GRIPPER_FRAME]
    robot = {f for f in poses.get_column("frame").unique() if f.startswith("panda_")}
    assert set(poses.get_column("frame").unique()) == set(frames) | robot  # test_robot.py
    assert not any(object_entity(link) in log_rrd.entities for link in robot)
    for frame in frames:
        entity = object_entity(frame)
        expected = poses.filter(pl.col("frame") == frame).sort("t_ns")
        assert log_rrd.times(entity, LOG_TIMELINE) == expected.get_column("t_ns").to_list()
        xyz = np.array(log_rrd.column(entity, "Transform3D:translation", static=False))[:, 0]
        np.testing.assert_allclose(xyz, expected.select("x", "y", "z").to_numpy(), atol=1e-6)
        quat = np.array(log_rrd.column(entity, "Transform3D:quaternion", static=False))[:, 0]
        np.testing.assert_allclose(
            quat, expected.select("qx", "qy", "qz", "qw").to_numpy(), atol=1e-6
        )


def test_objects_are_boxes_with_the_scenes_sizes_and_colours(
    log_rrd: Rrd, ingested: IngestResult
) -> None:
    for obj in ingested.log.scene.objects:
        entity = object_entity(obj.name)
        [half] = log_rrd.column(entity, "Boxes3D:half_sizes", static=True)
        np.testing.assert_allclose(np.array(half).ravel(), np.array(obj.size) / 2, atol=1e-7)
        [labels] = log_rrd.column(entity, "Boxes3D:labels", static=True)
        assert labels == [obj.name]
        [colors] = log_rrd.column(entity, "Boxes3D:colors", static=True)
        assert obj.color is not None
        rgba = colors[0]  # packed 0xRRGGBBAA
        assert ((rgba >> 24) & 0xFF) == round(255 * obj.color[0])
    assert object_entity("table") in log_rrd.entities
    # The fingers follow the logged gripper width.
    width = ingested.log.properties.filter(pl.col("property") == "width").sort("t_ns")
    centers = log_rrd.column(f"{object_entity(GRIPPER_FRAME)}/fingers", "Boxes3D:centers")
    assert len(centers) == width.height
    gaps = [abs(c[1][1] - c[0][1]) for c in centers]
    expected = finger_centers(width.get_column("value").to_numpy()).reshape(-1, 2, 3)
    np.testing.assert_allclose(gaps, expected[:, 1, 1] - expected[:, 0, 1], atol=1e-6)
    assert max(gaps) - min(gaps) > 0.01  # the gripper closed on a block and opened again


def _switches(times: list[int], values: list[float]) -> list[int]:
    return [t for i, t in enumerate(times) if i and values[i] != values[i - 1]]


def test_a_series_per_changing_atom_switching_where_atoms_parquet_says(
    log_rrd: Rrd, ingested: IngestResult, tmp_path: Path
) -> None:
    write_outputs(ingested, tmp_path)
    intervals = pl.read_parquet(tmp_path / "atoms.parquet")
    series = ingested.series
    changed = series.changed_atoms()
    assert (
        Atom("on", ("block0", "block1")) in changed or Atom("on", ("block1", "block0")) in changed
    )
    predicate_entities = {e for e in log_rrd.entities if e.startswith("/predicates/")}
    assert predicate_entities == {atom_entity(a) for a in changed}
    for atom in changed:
        entity = atom_entity(atom)
        times = log_rrd.times(entity, LOG_TIMELINE)
        values = [v[0] for v in log_rrd.column(entity, "Scalars:scalars", static=False)]
        assert set(values) <= {0.0, 1.0}
        rows = intervals.filter(pl.col("atom") == str(atom))
        bounds = set(rows.get_column("t_start_ns")) | set(rows.get_column("t_end_ns"))
        bounds -= {series.start_ns, series.end_ns}
        assert _switches(times, values) == sorted(bounds), atom
        # The first point is the atom's value at the first tick.
        assert times[0] == series.start_ns
        assert values[0] == float(series.column(atom)[0])
    [names] = log_rrd.column(atom_entity(changed[0]), "SeriesLines:names", static=True)
    assert names == [str(changed[0])]


def test_action_segments_with_their_pre_and_post_images(
    log_rrd: Rrd, ingested: IngestResult
) -> None:
    steps = ingested.trajectory.steps
    assert str(steps[0].action).startswith("pick(")
    texts = [t[0] for t in log_rrd.column(ACTIONS, "TextLog:text", static=False)]
    times = log_rrd.times(ACTIONS, LOG_TIMELINE)
    assert times == sorted([s.start_ns for s in steps] + [s.end_ns for s in steps])
    starts = [t for t in texts if "pre:" in t]
    assert len(starts) == len(steps)
    for step, text in zip(steps, starts, strict=True):
        assert str(step.action) in text
        pre = text.split("pre:")[1].split("\n")[0].split()
        post = text.split("post:")[1].split()
        assert pre == sorted(map(str, step.pre))
        assert post == sorted(map(str, step.post))
        for atom in step.added:
            assert f"+{atom}" in text


def test_the_rate_option_changes_the_switch_times(stacking_log: Path, tmp_path: Path) -> None:
    config = VizConfig(ingest=IngestConfig(series=SeriesConfig(rate_hz=10.0)))
    slow = write_log_recording(stacking_log, tmp_path / "slow.rrd", config)
    fast = write_log_recording(stacking_log, tmp_path / "fast.rrd")
    atom = Atom("holding", (str(slow.ingested.trajectory.steps[0].action.objects[0]),))
    a = read_rrd(slow.path).times(atom_entity(atom), LOG_TIMELINE)
    b = read_rrd(fast.path).times(atom_entity(atom), LOG_TIMELINE)
    assert a != b and len(a) == len(b)


def test_a_corrupt_log_is_an_error_and_leaves_the_old_recording(
    stacking_log: Path, tmp_path: Path
) -> None:
    broken = tmp_path / "broken.mcap"
    broken.write_bytes(stacking_log.read_bytes()[:300])
    out = tmp_path / "out.rrd"
    out.write_bytes(b"an older recording")
    with pytest.raises(IngestError, match=r"broken\.mcap"):
        write_log_recording(broken, out)
    assert out.read_bytes() == b"an older recording"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["broken.mcap", "out.rrd"]
    not_mcap = tmp_path / "text.mcap"
    not_mcap.write_text("hello")
    with pytest.raises(DominferError, match="not an MCAP file"):
        write_log_recording(not_mcap, tmp_path / "other.rrd")
    assert not (tmp_path / "other.rrd").exists()


def test_a_missing_log_is_a_viz_error(tmp_path: Path) -> None:
    with pytest.raises(VizError, match=r"missing\.mcap: no such log"):
        write_log_recording(tmp_path / "missing.mcap", tmp_path / "x.rrd")
    assert list(tmp_path.iterdir()) == []


def test_a_log_with_a_static_table_properties_and_no_gripper(tmp_path: Path) -> None:
    scene = SceneInfo(
        (
            SceneObject("table", "table", (0.9, 1.2, 0.05), fixture=True),
            SceneObject("a", "food", (0.04, 0.04, 0.04), (0.9, 0.5, 0.1, 1.0)),
        ),
        task="grilling",
        seed=0,
    )
    path = tmp_path / "human.mcap"
    with McapRecorder(path, scene) as rec:
        rec.write_static_transform(0, "table", ((0.6, 0.0, -0.025), (0.0, 0.0, 0.0, 1.0)))
        for k in range(20):
            t = k * 50_000_000
            rec.write_poses(t, {"a": ((0.5, 0.01 * k, 0.02), (0.0, 0.0, 0.0, 1.0))})
            rec.write_properties(PropertySample(t, {"a": {"temperature": 20.0 + 5 * k}}))
    made = write_log_recording(path, tmp_path / "human.rrd")
    rrd = read_rrd(made.path)
    table = object_entity("table")
    assert rrd.times(table, LOG_TIMELINE) == []  # /tf_static: one static transform
    [[xyz]] = rrd.column(table, "Transform3D:translation", static=True)
    np.testing.assert_allclose(xyz, (0.6, 0.0, -0.025))
    assert len(rrd.times(object_entity("a"), LOG_TIMELINE)) == 20
    temperature = rrd.column("/object_properties/a/temperature", "Scalars:scalars")
    assert [v[0] for v in temperature] == [20.0 + 5 * k for k in range(20)]
    assert not any(e.startswith(object_entity(GRIPPER_FRAME)) for e in rrd.entities)
    assert made.summary.frames == 2
    # Without labels the actions are segmented from the data (here: the food heating up).
    steps = made.ingested.trajectory.steps
    assert made.summary.actions == len(steps) >= 1
    texts = [t[0] for t in rrd.column(ACTIONS, "TextLog:text")]
    assert "segmented, confidence" in texts[0] and str(steps[0].action) in texts[0]


def test_an_atom_unknown_while_its_object_was_hidden_has_a_gap(tmp_path: Path) -> None:
    from dominfer.rollout.human import HumanConfig, TrackerConfig, record_human_demo

    tracker = TrackerConfig(drop_rate=0.0, hide_carried=1.0)
    demo = record_human_demo("stacking", 2, 0, tmp_path / "h.mcap", HumanConfig(tracker=tracker))
    made = write_log_recording(demo.path, tmp_path / "h.rrd")
    series = made.ingested.series
    rrd = read_rrd(made.path)
    gaps = 0
    for atom in series.changed_atoms():
        entity = atom_entity(atom)
        times = rrd.times(entity, LOG_TIMELINE)
        values = [v[0] for v in rrd.column(entity, "Scalars:scalars", static=False)]
        unknown = series.unknown_column(atom)
        for t, v in zip(times, values, strict=True):
            index = series.index_at_or_before(t)
            assert np.isnan(v) == unknown[index], (atom, t)
        gaps += int(np.isnan(values).sum())
    assert gaps > 0  # the carried cube's atoms are unknown while it is hidden
