from __future__ import annotations

import os
import shutil
import subprocess
import sys
from collections import defaultdict
from pathlib import Path

import pytest
from mcap.reader import make_reader

from dominfer.errors import SimError
from dominfer.log_format import (
    ACTIONS_TOPIC,
    GRIPPER_FRAME,
    JOINT_STATES_TOPIC,
    ROBOT_DESCRIPTION_TOPIC,
    TF_TOPIC,
    JointState,
    RobotDescription,
)
from dominfer.logic.action import GroundAction
from dominfer.logic.tasks import TASKS
from dominfer.logic.vocabulary import Vocabulary, true_atoms
from dominfer.rollout import demonstrator
from dominfer.rollout.demonstrator import DemoConfig, DemoResult, record_demo
from dominfer.sim.ik import ARM_JOINT_NAMES, FINGER_JOINT_NAMES
from dominfer.sim.robot_description import panda_description
from dominfer.sim.skills import SkillFailure, SkillResult
from dominfer.sim.world import Fidelity
from tests.sim.conftest import read_log

VOCAB = Vocabulary.default()


def _goal_holds_in_log(result: DemoResult) -> None:
    log = read_log(result.path)
    final = true_atoms(VOCAB.evaluate(log.final_scene()), 0)
    unmet = result.problem.goal - final
    assert not unmet, f"{result.problem.task}: goal unmet in the log: {sorted(map(str, unmet))}"


@pytest.mark.parametrize("name", sorted(TASKS))
@pytest.mark.parametrize("n", [2, 3, 4])
def test_every_task_records_a_demo_whose_goal_holds_in_the_log(
    name: str, n: int, tmp_path: Path
) -> None:
    result = record_demo(name, n, seed=0, out=tmp_path / "demo.mcap")
    _goal_holds_in_log(result)
    log = read_log(result.path)
    assert [(a.name, a.arguments) for a in log.actions] == [
        (t.action.name, t.action.objects) for t in result.transitions
    ]
    assert log.scene.task == name and log.scene.seed == 0
    assert set(log.poses) == {o.name for o in result.problem.objects} | {GRIPPER_FRAME}
    assert len(log.poses[GRIPPER_FRAME]) == result.frames


@pytest.mark.slow
@pytest.mark.parametrize("name", ["stacking", "hanoi", "cooking"])
@pytest.mark.parametrize("n", [2, 3, 4])
def test_full_fidelity_demos(name: str, n: int, tmp_path: Path) -> None:
    config = DemoConfig(fidelity=Fidelity.FULL)
    result = record_demo(name, n, seed=1, out=tmp_path / "demo.mcap", config=config)
    _goal_holds_in_log(result)
    assert read_log(result.path).scene.extra["fidelity"] == "full"


def test_transitions_hold_the_states_around_each_action(tmp_path: Path) -> None:
    result = record_demo("stacking", 2, seed=0, out=tmp_path / "demo.mcap")
    first = result.transitions[0]
    assert first.action.name == "pick"
    (block,) = first.action.objects
    assert {str(a) for a in first.post - first.pre} >= {f"holding({block})"}
    assert {str(a) for a in first.pre - first.post} >= {"hand_empty()", f"on_table({block})"}
    for before, after in zip(result.transitions, result.transitions[1:], strict=False):
        assert before.post == after.pre
        assert before.end_ns <= after.start_ns
    assert result.queries == len(result.plan)
    assert result.final_state == result.transitions[-1].post


def test_variant_actions_are_recorded_as_their_skill(tmp_path: Path) -> None:
    result = record_demo("cooking", 2, seed=0, out=tmp_path / "demo.mcap")
    assert any(step.name == "pick__from_sink" for step in result.plan)
    names = {a.name for a in read_log(result.path).actions}
    assert "pick" in names and not any("__" in n for n in names)


def test_no_labels_leaves_actions_out(tmp_path: Path) -> None:
    result = record_demo("sorting", 2, 0, tmp_path / "d.mcap", DemoConfig(labels=False))
    log = read_log(result.path)
    assert ACTIONS_TOPIC not in log.channels
    assert TF_TOPIC in log.channels
    _goal_holds_in_log(result)


def test_noise_and_drops_imitate_a_tracker(tmp_path: Path) -> None:
    clean = read_log(record_demo("stacking", 3, 0, tmp_path / "clean.mcap").path)
    noisy_cfg = DemoConfig(pose_noise_m=0.003, pose_noise_deg=3.0, drop_rate=0.1)
    noisy = read_log(record_demo("stacking", 3, 0, tmp_path / "noisy.mcap", noisy_cfg).path)
    assert 0.8 * clean.tf_messages < noisy.tf_messages < 0.97 * clean.tf_messages
    # the gripper's pose comes from the robot, exactly; objects get tracker noise
    clean_by_t = {t: pos for t, pos, _ in clean.poses["block0"]}
    errors = [
        max(abs(a - b) for a, b in zip(pos, clean_by_t[t], strict=True))
        for t, pos, _ in noisy.poses["block0"]
    ]
    assert 0.001 < sorted(errors)[len(errors) // 2] < 0.01
    clean_grip = {t: pos for t, pos, _ in clean.poses[GRIPPER_FRAME]}
    assert all(clean_grip[t] == pos for t, pos, _ in noisy.poses[GRIPPER_FRAME])


def test_same_seed_same_log(tmp_path: Path) -> None:
    a = record_demo("unstacking", 3, 5, tmp_path / "a.mcap")
    b = record_demo("unstacking", 3, 5, tmp_path / "b.mcap")
    assert a.path.read_bytes() == b.path.read_bytes()


def test_a_failing_skill_writes_no_file_and_keeps_the_old_one(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    path = tmp_path / "demo.mcap"
    record_demo("stacking", 2, 0, path)
    good = path.read_bytes()

    def broken(self: object, action: object) -> SkillResult:
        return SkillResult(action, SkillFailure.NO_PATH, "simulated failure")  # type: ignore[arg-type]

    monkeypatch.setattr(demonstrator.SkillRunner, "execute", broken)
    with pytest.raises(SimError, match=r"failed in simulation: .*pick\(block.\): no collision"):
        record_demo("stacking", 2, 0, path)
    assert path.read_bytes() == good
    assert sorted(p.name for p in tmp_path.iterdir()) == ["demo.mcap"]


def test_replanning_lets_a_demo_route_around_a_motion_failure(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    real = demonstrator.SkillRunner.execute
    calls: list[object] = []

    def first_fails(self: demonstrator.SkillRunner, action: GroundAction) -> SkillResult:
        calls.append(action)
        if len(calls) == 1:
            return SkillResult(action, SkillFailure.NO_PATH, "simulated failure")
        return real(self, action)

    monkeypatch.setattr(demonstrator.SkillRunner, "execute", first_fails)
    with pytest.raises(SimError, match="replanning budget spent"):
        record_demo("stacking", 2, 0, tmp_path / "a.mcap")
    calls.clear()
    result = record_demo("stacking", 2, 0, tmp_path / "b.mcap", DemoConfig(max_replans=1))
    assert result.problem.goal <= result.final_state
    # the failed first step is forbidden there: the replan starts with another action
    assert result.plan.steps[0] != calls[0]
    with pytest.raises(SimError, match="max_replans"):
        DemoConfig(max_replans=-1)


def test_bad_config_is_refused() -> None:
    with pytest.raises(SimError, match="drop_rate"):
        DemoConfig(drop_rate=1.5)
    with pytest.raises(SimError, match="rate_hz"):
        DemoConfig(rate_hz=0)


def test_the_arm_is_recorded_at_the_pose_rate_with_its_description(tmp_path: Path) -> None:
    result = record_demo("stacking", 2, 0, tmp_path / "demo.mcap")
    log = read_log(result.path)
    assert {JOINT_STATES_TOPIC, ROBOT_DESCRIPTION_TOPIC} <= log.channels
    with result.path.open("rb") as f:
        reader = make_reader(f)
        states = [
            JointState.from_cdr(m.data)
            for _, _, m in reader.iter_messages(topics=[JOINT_STATES_TOPIC])
        ]
        attachments = {a.name: a.data for a in reader.iter_attachments()}
    pose_times = [t for t, _, _ in log.poses[GRIPPER_FRAME]]
    assert [s.t_ns for s in states] == pose_times and len(states) == result.frames
    assert {s.names for s in states} == {(*ARM_JOINT_NAMES, *FINGER_JOINT_NAMES)}
    assert len({s.positions for s in states}) > 10  # the arm moves
    assert RobotDescription.from_attachments(attachments) == panda_description()
    # the links are on /tf at every sample; the scene's objects keep their own messages
    assert [t for t, _, _ in log.links["panda_link7"]] == pose_times
    assert log.tf_messages == result.frames


def test_rerun_reads_a_recorded_demo_as_transforms(tmp_path: Path) -> None:
    rerun = Path(sys.executable).with_name("rerun")
    if not rerun.exists():
        found = shutil.which("rerun")
        if found is None:
            pytest.skip("the rerun CLI is not installed")
        rerun = Path(found)
    result = record_demo("hanoi", 2, 0, tmp_path / "hanoi.mcap")
    rrd = tmp_path / "hanoi.rrd"
    # the log's attachments, written out, are the package its /robot_description names
    package = tmp_path / "packages"
    with result.path.open("rb") as f:
        for attachment in make_reader(f).iter_attachments():
            (package / attachment.name).parent.mkdir(parents=True, exist_ok=True)
            (package / attachment.name).write_bytes(attachment.data)
    env = {
        **os.environ,
        "XDG_CONFIG_HOME": str(tmp_path / "config"),
        "XDG_DATA_HOME": str(tmp_path / "data"),
        "ROS_PACKAGE_PATH": str(package),
    }
    proc = subprocess.run(
        [str(rerun), "mcap", "convert", str(result.path), "-o", str(rrd)],
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 0, proc.stderr
    import rerun.chunk

    counts: dict[str, int] = defaultdict(int)
    meshes = set()
    for chunk in rerun.chunk.RrdReader(rrd).stream():
        batch = chunk.to_record_batch()
        if "Transform3D:child_frame" in batch.schema.names:
            for [child] in batch.column("Transform3D:child_frame").to_pylist():
                counts[child] += 1
        if "Asset3D:blob" in batch.schema.names:  # the URDF's meshes, from /robot_description
            meshes.add(chunk.entity_path.split("/")[-2])
    for obj in result.problem.objects:
        assert counts[obj.name] == result.frames, obj.name
    assert counts[GRIPPER_FRAME] == result.frames
    # the arm's links: the moving ones at every sample, the fixed ones once
    for link in (f"panda_link{i}" for i in range(1, 8)):
        assert counts[link] == result.frames, link
    assert counts["panda_link0"] == counts["panda_hand"] == 1
    assert meshes == {f"panda_link{i}" for i in range(8)} | {
        "panda_hand",
        "panda_leftfinger",
        "panda_rightfinger",
    }


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(set(TASKS) - {"hanoi"}))
def test_nine_object_demos(name: str, tmp_path: Path) -> None:
    result = record_demo(name, 9, seed=2, out=tmp_path / "demo.mcap")
    _goal_holds_in_log(result)


@pytest.mark.slow
def test_a_five_disk_hanoi_demo(tmp_path: Path) -> None:
    result = record_demo("hanoi", 5, seed=0, out=tmp_path / "demo.mcap")
    assert len(result.plan) >= 62  # at least 2 × (2^5 − 1) pick-and-place steps
    _goal_holds_in_log(result)


def test_an_unknown_motion_planner_is_refused() -> None:
    with pytest.raises(SimError, match="unknown motion planner 'magic'"):
        DemoConfig(motion_planner="magic")
