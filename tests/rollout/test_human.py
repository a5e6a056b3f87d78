"""The human-demonstration generator: hand-like moves, tracker noise and losses, three formats."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import polars as pl
import pytest

from dominfer.errors import SimError
from dominfer.ingest import IngestConfig, ingest, read_log
from dominfer.ingest.capture.tracker import import_poses
from dominfer.ingest.read.mcap_reader import ReaderConfig
from dominfer.ingest.scene.scene_file import read_scene, reader_config
from dominfer.log_format import GRIPPER_FRAME
from dominfer.logic.atoms import Atom
from dominfer.logic.geometry import rotation_matrices
from dominfer.rollout.human import (
    HumanConfig,
    MotionConfig,
    Placements,
    TrackerConfig,
    place_objects,
    record_human_demo,
)
from dominfer.rollout.human_motion import synthesize
from dominfer.rollout.human_tracker import HAND_COVER_S, track

CLEAN = HumanConfig(tracker=TrackerConfig(noise_mm=0.0, noise_deg=0.0, drop_rate=0.0))


@pytest.fixture(scope="module")
def stacking() -> Placements:
    return place_objects("stacking", 3, 1)


def test_the_truth_is_the_reference_plan_in_moves(stacking: Placements) -> None:
    motion = synthesize(stacking)
    plan = [s.action for s in stacking.steps]
    assert list(motion.actions) == plan and len(motion.moves) == len(plan) // 2
    for move in motion.moves:
        grasp, release = move.actions
        assert grasp.name == "pick" and release.name == "stack"
        assert grasp.objects[0] == release.objects[0] == move.object
    assert all(a.end_ns < b.start_ns for a, b in zip(motion.moves, motion.moves[1:], strict=False))
    # the objects end where the plan put them, and the goal holds there
    final = {o.name: (motion.positions[o.name][-1], o.size) for o in stacking.problem.movables}
    for atom in stacking.problem.goal:
        (top, size), (below, _) = final[atom.objects[0]], final[atom.objects[1]]
        assert np.allclose(top[:2], below[:2], atol=0.005)
        assert top[2] - below[2] == pytest.approx(size[2], abs=0.003)


def test_moves_are_hand_like(stacking: Placements) -> None:
    config = MotionConfig(tilt_deg=20.0)
    motion = synthesize(stacking, config)
    for move in motion.moves:
        span = (motion.times_ns >= move.start_ns) & (motion.times_ns <= move.end_ns)
        p, q = motion.positions[move.object][span], motion.quaternions[move.object][span]
        start, end = p[0], p[-1]
        assert p[:, 2].max() > max(start[2], end[2]) + 0.04  # lifted over the others
        speeds = np.linalg.norm(np.diff(p, axis=0), axis=1) * 30
        assert speeds.max() > 2 * np.median(speeds)  # uneven speed
        up = rotation_matrices(q)[:, 2, 2]
        assert np.degrees(np.arccos(up.min())) > 3.0  # tilted in the hand
        assert motion.handled[move.object][span].any()
    still = ~np.any([motion.handled[n] for n in motion.handled], axis=0)
    assert still[: round(30 * config.idle_s)].all()  # the person waits before the first move


def test_the_tracker_adds_its_noise_and_loses_frames_in_runs(stacking: Placements) -> None:
    motion = synthesize(stacking)
    config = TrackerConfig(noise_mm=3.0, noise_deg=3.0, drop_rate=0.1, drop_run_s=0.2)
    clean = track(motion, TrackerConfig(noise_mm=0.0, noise_deg=0.0, drop_rate=0.0))
    noisy = track(motion, config)
    for name in motion.positions:
        error = noisy.positions[name] - clean.positions[name]
        assert np.std(error) * 1000 == pytest.approx(3.0, rel=0.15)
        seen = noisy.seen[name]
        assert 1 - seen.mean() == pytest.approx(0.1, abs=0.01)
        runs = np.diff(np.flatnonzero(np.diff(np.concatenate([[1], seen, [1]]).astype(int))))
        assert runs[::2].mean() > 2  # lost frames come in runs, not one by one
    assert track(motion, config).seen.keys() == noisy.seen.keys()
    again = track(motion, config)
    assert all(np.array_equal(again.positions[n], noisy.positions[n]) for n in motion.positions)


@pytest.mark.parametrize("fmt", ["mcap", "ros2", "foundationpose"])
def test_every_format_reads_back_as_the_same_poses(
    fmt: str, stacking: Placements, tmp_path: Path
) -> None:
    out = tmp_path / ("demo" if fmt == "foundationpose" else "demo.mcap")
    demo = record_human_demo("stacking", 3, 1, out, CLEAN, format=fmt, placements=stacking)
    scene = read_scene(demo.scene_file)
    assert scene.fixed_poses().keys() == {"table"}
    if fmt == "foundationpose":
        log_path = tmp_path / "imported.mcap"
        import_poses(out, log_path, scene)
        log = read_log(log_path)
    elif fmt == "ros2":
        with pytest.raises(Exception, match="--scene"):
            read_log(out)  # a tracker's bag says nothing of the objects
        log = read_log(out, reader_config(scene))
    else:
        log = read_log(out)  # the record and the fixtures ride along
    assert GRIPPER_FRAME not in log.frames and not log.labelled
    motion = demo.motion
    for name, want in motion.positions.items():
        got = log.poses.filter(pl.col("frame") == name).sort("t_ns")
        assert got.height == len(want)
        assert np.allclose(got.select("x", "y", "z").to_numpy(), want, atol=1e-6)


def test_the_scene_file_and_an_unknown_task(stacking: Placements, tmp_path: Path) -> None:
    demo = record_human_demo("stacking", 3, 1, tmp_path / "d.mcap", placements=stacking)
    scene = read_scene(demo.scene_file)
    assert scene.task == "stacking" and scene.seed == 1
    assert [o.name for o in scene.objects] == [o.name for o in stacking.problem.objects]
    with pytest.raises(SimError, match="held tool"):
        place_objects("painting", 3, 0)
    with pytest.raises(SimError, match="placements are of"):
        record_human_demo("stacking", 2, 1, tmp_path / "e.mcap", placements=stacking)


def test_a_kitchen_demo_shows_the_process_in_its_properties(tmp_path: Path) -> None:
    demo = record_human_demo("washing", 2, 0, tmp_path / "wash.mcap", CLEAN)
    assert [a.name for a in demo.actions] == ["pick", "put_in_sink", "wash"] * 2
    result = ingest(demo.path, IngestConfig(reader=ReaderConfig()))
    final = result.series.state_at(-1)
    assert {Atom.parse("cleaned(food0)"), Atom.parse("in_sink(food1)")} <= final
    assert result.trajectory.actions == demo.actions


# --- occlusions ------------------------------------------------------------------------------


def test_the_hand_hides_what_it_carries(stacking: Placements) -> None:
    motion = synthesize(stacking)
    times = motion.times_ns
    cover = round(HAND_COVER_S * 1e9)
    whole = track(motion, replace(CLEAN.tracker, hide_carried=1.0))
    most = track(motion, replace(CLEAN.tracker, hide_carried=0.6))
    for move in motion.moves:
        seen = whole.seen[move.object]
        covered = (times >= move.start_ns - cover) & (times <= move.end_ns + cover)
        assert not seen[covered].any()  # seen only where it rests before and after
        assert seen[(times < move.start_ns - cover - 10**8)][-3:].all()
        assert seen[(times > move.end_ns + cover + 10**8)][:3].all()
        hidden = ~most.seen[move.object][covered]
        assert 0.5 < hidden.mean() < 0.7 and not hidden[:3].any() and hidden[len(hidden) // 2]
    untouched = track(motion, CLEAN.tracker)
    assert all(untouched.seen[n].all() for n in untouched.seen)


def test_a_resting_object_is_hidden_behind_another_for_seconds(stacking: Placements) -> None:
    motion = synthesize(stacking)
    times = motion.times_ns
    tracker = replace(CLEAN.tracker, hide_resting_s=2.0, hidden_resting=2)
    seen = track(motion, tracker).seen
    hidden = {name: ~s for name, s in seen.items() if not s.all()}
    assert len(hidden) == 2
    starts = {m.start_ns for m in motion.moves}
    for name, lost in hidden.items():
        assert not (lost & motion.handled[name]).any()  # hidden while it rests
        first = int(np.flatnonzero(lost)[0])
        assert times[first] in starts  # from the moment another object's carry starts
        assert lost.sum() <= 2.0 * 30 + 1
    # the rest of the tracker is the same: the other frames and their noise
    plain = track(motion, CLEAN.tracker)
    for name in motion.positions:
        assert np.array_equal(track(motion, tracker).positions[name], plain.positions[name])


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("hide_carried", 1.5),
        ("hide_carried", -0.1),
        ("hide_resting_s", -1.0),
        ("hidden_resting", -1),
    ],
)
def test_bad_occlusions_are_refused(field: str, value: float) -> None:
    with pytest.raises(SimError, match=field):
        TrackerConfig(**{field: value})
