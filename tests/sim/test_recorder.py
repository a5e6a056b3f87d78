"""McapRecorder: MCAP write → read → equal, Rerun opens the poses, and failures lose nothing."""

from __future__ import annotations

import json
import math
import os
import shutil
import subprocess
import sys
from collections import defaultdict
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory

from dominfer.errors import SimError
from dominfer.log_format import (
    ACTIONS_SCHEMA,
    ACTIONS_TOPIC,
    GRIPPER_FRAME,
    GRIPPER_WIDTH,
    JOINT_STATES_TOPIC,
    PROPERTIES_SCHEMA,
    PROPERTIES_TOPIC,
    RECORDING_METADATA,
    ROBOT_DESCRIPTION_TOPIC,
    ROS2_JOINT_STATE,
    ROS2_STRING,
    SCENE_METADATA,
    TF_STATIC_TOPIC,
    TF_TOPIC,
    WORLD_FRAME,
    ActionLabel,
    JointState,
    Pose,
    PropertySample,
    RobotDescription,
    SceneInfo,
    SceneObject,
    decode_frame_transforms,
)
from dominfer.sim.ik import PandaArm
from dominfer.sim.recorder import McapRecorder
from dominfer.sim.robot_description import panda_description

N_SAMPLES = 60
PERIOD_NS = 33_333_333  # 30 Hz
OBJECTS = ("red", "blue", "table")
FRAMES = (*OBJECTS, GRIPPER_FRAME)


def make_scene() -> SceneInfo:
    """Two blocks on a table."""
    return SceneInfo(
        (
            SceneObject("red", "block", (0.04, 0.04, 0.04), (1.0, 0.0, 0.0, 1.0)),
            SceneObject("blue", "block", (0.05, 0.05, 0.05), (0.0, 0.0, 1.0, 1.0)),
            SceneObject("table", "table", (1.2, 1.6, 0.1), fixture=True),
        ),
        task="stacking",
        seed=3,
        extra={"simulator": "test"},
    )


def pose_at(i: int, frame: str) -> Pose:
    """A pose that changes with the sample index and differs between frames."""
    k = FRAMES.index(frame)
    angle = 0.05 * i + k
    position = (0.3 + 0.01 * i, -0.1 * k + 1e-7 * i, 0.02 * k + math.sin(angle) / 7)
    return position, (0.0, 0.0, math.sin(angle / 2), math.cos(angle / 2))


def make_labels() -> list[ActionLabel]:
    """pick(red), then place(red, table), covering the recording."""
    half = N_SAMPLES // 2 * PERIOD_NS
    return [
        ActionLabel("pick", ("red",), 0, half),
        ActionLabel("place", ("red", "table"), half, N_SAMPLES * PERIOD_NS),
    ]


def make_properties(i: int) -> PropertySample:
    """The gripper width and the red block's temperature at sample ``i``."""
    return PropertySample(
        i * PERIOD_NS,
        {GRIPPER_FRAME: {GRIPPER_WIDTH: 0.08 - 0.001 * i}, "red": {"temperature": 20.0 + i / 3}},
    )


def record(path: Path, **options: Any) -> None:
    """The standard small recording: 60 pose and property samples and 2 labels."""
    labels = make_labels()
    with McapRecorder(path, make_scene(), **options) as rec:
        rec.write_static_transform(0, "camera", ((1.0, 0.0, 1.5), (0.0, 0.0, 0.0, 1.0)))
        for i in range(N_SAMPLES):
            t = i * PERIOD_NS
            if labels and labels[0].end_ns <= t:
                rec.write_action(labels.pop(0))
            rec.write_poses(t, {f: pose_at(i, f) for f in FRAMES})
            rec.write_properties(make_properties(i))
        for label in labels:
            rec.write_action(label)


@pytest.fixture
def recording(tmp_path: Path) -> Path:
    path = tmp_path / "rollout.mcap"
    record(path, recording_id="rec-1", metadata={"sim.settings": {"gravity": "-9.81"}})
    return path


def read_all(path: Path) -> dict[str, Any]:
    """Everything in ``path``, decoded with the mcap library and the format's decoders."""
    out: dict[str, Any] = {"tf": [], "tf_static": [], "properties": [], "actions": []}
    with path.open("rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        out["header"] = reader.get_header()
        out["summary"] = reader.get_summary()
        out["metadata"] = {m.name: m.metadata for m in reader.iter_metadata()}
        out["attachments"] = {a.name: a for a in reader.iter_attachments()}
        for _, channel, message, decoded in reader.iter_decoded_messages(
            topics=[TF_TOPIC, TF_STATIC_TOPIC]
        ):
            key = "tf" if channel.topic == TF_TOPIC else "tf_static"
            out[key].append((message, decode_frame_transforms(decoded)))
        for schema, channel, message in reader.iter_messages(
            topics=[PROPERTIES_TOPIC, ACTIONS_TOPIC]
        ):
            assert channel.message_encoding == "json"
            assert schema is not None and schema.encoding == "jsonschema"
            if channel.topic == PROPERTIES_TOPIC:
                assert json.loads(schema.data) == json.loads(json.dumps(dict(PROPERTIES_SCHEMA)))
                out["properties"].append((message, PropertySample.from_json(message.data)))
            else:
                assert json.loads(schema.data) == json.loads(json.dumps(dict(ACTIONS_SCHEMA)))
                out["actions"].append((message, ActionLabel.from_json(message.data)))
    return out


def test_recording_reads_back_equal(recording: Path) -> None:
    data = read_all(recording)

    assert len(data["tf"]) == N_SAMPLES
    for i, (message, transforms) in enumerate(data["tf"]):
        t = i * PERIOD_NS
        assert message.log_time == message.publish_time == t
        assert [tf.child for tf in transforms] == list(FRAMES)
        for tf in transforms:
            assert tf.t_ns == t and tf.parent == WORLD_FRAME
            assert tf.pose == pose_at(i, tf.child)  # protobuf doubles: exact

    [(static_message, static)] = data["tf_static"]
    assert static_message.log_time == 0
    assert [(tf.parent, tf.child) for tf in static] == [(WORLD_FRAME, "camera")]

    assert [s for _, s in data["properties"]] == [make_properties(i) for i in range(N_SAMPLES)]
    assert all(m.log_time == m.publish_time == s.t_ns for m, s in data["properties"])

    assert [label for _, label in data["actions"]] == make_labels()
    assert [m.log_time for m, _ in data["actions"]] == [lb.start_ns for lb in make_labels()]

    assert SceneInfo.from_metadata(data["metadata"][SCENE_METADATA]) == make_scene()
    assert data["metadata"][RECORDING_METADATA] == {
        "application_id": "dominfer",
        "recording_id": "rec-1",
    }
    assert data["metadata"]["sim.settings"] == {"gravity": "-9.81"}

    stats = data["summary"].statistics
    assert stats.message_count == 2 * N_SAMPLES + 1 + 2
    assert stats.message_start_time == 0
    assert stats.message_end_time == (N_SAMPLES - 1) * PERIOD_NS
    assert {c.topic: c.message_encoding for c in data["summary"].channels.values()} == {
        TF_STATIC_TOPIC: "protobuf",
        TF_TOPIC: "protobuf",
        PROPERTIES_TOPIC: "json",
        ACTIONS_TOPIC: "json",
    }
    assert {s.name for s in data["summary"].schemas.values()} == {
        "foxglove.FrameTransforms",
        "dominfer.PropertySample",
        "dominfer.ActionLabel",
    }


def test_recorder_counts_messages(tmp_path: Path) -> None:
    with McapRecorder(tmp_path / "a.mcap", make_scene()) as rec:
        rec.write_poses(0, {"red": pose_at(0, "red")})
        rec.write_poses(0, {"red": pose_at(0, "red")})  # equal times are not backwards
        rec.write_action(make_labels()[0])
    assert rec.counts == {TF_TOPIC: 2, ACTIONS_TOPIC: 1}
    assert rec.message_count == 3


def test_compression_option_is_used(tmp_path: Path) -> None:
    for compression in ("zstd", "lz4", "none"):
        path = tmp_path / f"{compression}.mcap"
        record(path, compression=compression)
        chunks = read_all(path)["summary"].chunk_indexes
        assert chunks and {c.compression for c in chunks} == {
            "" if compression == "none" else compression
        }
        assert len(read_all(path)["tf"]) == N_SAMPLES


def test_equal_recordings_are_byte_equal(tmp_path: Path) -> None:
    record(tmp_path / "a.mcap")
    record(tmp_path / "b.mcap")
    assert (tmp_path / "a.mcap").read_bytes() == (tmp_path / "b.mcap").read_bytes()


def test_attachments_ride_along(tmp_path: Path) -> None:
    path = tmp_path / "a.mcap"
    with McapRecorder(path, make_scene()) as rec:
        rec.write_attachment("red.urdf", b"<robot name='red'/>", media_type="application/xml")
    attachment = read_all(path)["attachments"]["red.urdf"]
    assert attachment.data == b"<robot name='red'/>"
    assert attachment.media_type == "application/xml"


# --- the robot ---------------------------------------------------------------------------------


def _robot() -> RobotDescription:
    urdf = '<robot name="r"><link name="base"/></robot>'
    return RobotDescription("pkg", urdf, {"meshes/base.stl": b"solid base"}, "r.urdf")


def test_robot_topics_read_back_with_ros2s_own_decoder(tmp_path: Path) -> None:
    decoders = pytest.importorskip("mcap_ros2.decoder")
    path = tmp_path / "robot.mcap"
    states = [JointState(i * PERIOD_NS, ("j1", "j2"), (0.1 * i, -0.01 * i)) for i in range(5)]
    with McapRecorder(path, make_scene()) as rec:
        rec.write_robot_description(_robot(), 0)
        rec.write_link_transforms(0, [(WORLD_FRAME, "base", pose_at(0, "red"))], static=True)
        for i, state in enumerate(states):
            rec.write_joint_state(state)
            rec.write_link_transforms(state.t_ns, [("base", "link1", pose_at(i, "blue"))])
    with path.open("rb") as f:
        reader = make_reader(f, decoder_factories=[decoders.DecoderFactory(), DecoderFactory()])
        summary = reader.get_summary()
        assert summary is not None
        channels = {c.topic: c for c in summary.channels.values()}
        ros2 = ((JOINT_STATES_TOPIC, ROS2_JOINT_STATE), (ROBOT_DESCRIPTION_TOPIC, ROS2_STRING))
        for topic, name in ros2:
            assert channels[topic].message_encoding == "cdr"
            schema = summary.schemas[channels[topic].schema_id]
            assert (schema.name, schema.encoding) == (name, "ros2msg")
        decoded = list(reader.iter_decoded_messages())
        attachments = {a.name: a.data for a in reader.iter_attachments()}
    read = [
        (m.log_time, tuple(d.name), tuple(d.position))
        for _, c, m, d in decoded
        if c.topic == JOINT_STATES_TOPIC
    ]
    assert read == [(s.t_ns, s.names, s.positions) for s in states]
    [urdf] = [d.data for _, c, _, d in decoded if c.topic == ROBOT_DESCRIPTION_TOPIC]
    assert urdf == _robot().urdf
    assert RobotDescription.from_attachments(attachments) == _robot()
    links = [
        (t.parent, t.child)
        for _, c, _, d in decoded
        if c.topic in (TF_TOPIC, TF_STATIC_TOPIC)
        for t in decode_frame_transforms(d)
    ]
    assert links == [(WORLD_FRAME, "base")] + [("base", "link1")] * len(states)


def test_links_may_not_take_the_names_of_objects(tmp_path: Path) -> None:
    with McapRecorder(tmp_path / "a.mcap", make_scene()) as rec:
        for name in ("red", GRIPPER_FRAME, WORLD_FRAME):
            with pytest.raises(SimError, match=rf"link\(s\) '{name}' .* take the name"):
                rec.write_link_transforms(0, [("base", name, pose_at(0, "red"))])
        with pytest.raises(SimError, match="no link transforms"):
            rec.write_link_transforms(0, [])
        with pytest.raises(SimError, match="expected a JointState"):
            rec.write_joint_state((0, ("j",), (0.0,)))  # type: ignore[arg-type]


def _chain(path: Path) -> dict[int, dict[str, Pose]]:
    """The world pose of every link at every /tf time, composed from /tf_static and /tf."""
    import pybullet as pb  # only for its transform arithmetic

    static: dict[str, tuple[str, Pose]] = {}
    moving: dict[int, dict[str, tuple[str, Pose]]] = defaultdict(dict)
    for _, transforms in read_all(path)["tf_static"]:
        static.update({t.child: (t.parent, t.pose) for t in transforms})
    for message, transforms in read_all(path)["tf"]:
        moving[message.log_time].update({t.child: (t.parent, t.pose) for t in transforms})

    def world(frame: str, tree: dict[str, tuple[str, Pose]], frames: dict[str, Pose]) -> Pose:
        if frame not in frames:
            parent, (xyz, quat) = tree[frame]
            position, orientation = pb.multiplyTransforms(*world(parent, tree, frames), xyz, quat)
            frames[frame] = (tuple(position), tuple(orientation))  # type: ignore[assignment]
        return frames[frame]

    out = {}
    for t, links in moving.items():
        tree = {**static, **links}
        frames: dict[str, Pose] = {WORLD_FRAME: ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0))}
        out[t] = {frame: world(frame, tree, frames) for frame in tree}
    return out


def test_the_arm_is_recorded_as_links_that_chain_to_its_tcp(tmp_path: Path) -> None:
    import pybullet as pb

    client = pb.connect(pb.DIRECT)
    try:
        arm = PandaArm.load(client, (0.2, 0.1, 0.0))
        path = tmp_path / "arm.mcap"
        rng = np.random.default_rng(0)
        tcps = {}
        with McapRecorder(path, make_scene()) as rec:
            rec.write_robot(arm, 0)
            for i in range(3):
                arm.set_configuration(arm.sample_configuration(rng))
                rec.write_arm_state(i * PERIOD_NS, arm)
                tcps[i * PERIOD_NS] = arm.tcp_pose()[0]
    finally:
        pb.disconnect(client)
    chained = _chain(path)
    assert sorted(chained) == sorted(tcps)
    for t, tcp in tcps.items():
        assert chained[t]["panda_grasptarget"][0] == pytest.approx(tuple(tcp), abs=1e-6)
    attachments = {name: a.data for name, a in read_all(path)["attachments"].items()}
    assert RobotDescription.from_attachments(attachments) == panda_description()


# --- Rerun -------------------------------------------------------------------------------------


def _rerun_cli() -> str:
    beside = Path(sys.executable).with_name("rerun")
    found = str(beside) if beside.exists() else shutil.which("rerun")
    if found is None:
        pytest.skip("the rerun CLI is not installed")
    return found


def test_rerun_converts_poses_into_transforms(
    recording: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    rrd = tmp_path / "rollout.rrd"
    home = tmp_path / "rerun-home"
    env = {**os.environ, "XDG_CONFIG_HOME": str(home / "config"), "XDG_DATA_HOME": str(home)}
    for key, value in env.items():
        monkeypatch.setenv(key, value)
    result = subprocess.run(
        [_rerun_cli(), "mcap", "convert", str(recording), "-o", str(rrd)],
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert result.returncode == 0, result.stderr
    chunk_module = pytest.importorskip("rerun.chunk")

    rows: dict[str, list[tuple[str, list[float]]]] = defaultdict(list)
    for chunk in chunk_module.RrdReader(rrd).stream():
        batch = chunk.to_record_batch()
        if chunk.entity_path != TF_TOPIC or "Transform3D:child_frame" not in batch.schema.names:
            continue
        children = batch.column("Transform3D:child_frame").to_pylist()
        parents = batch.column("Transform3D:parent_frame").to_pylist()
        translations = batch.column("Transform3D:translation").to_pylist()
        for [child], [parent], [translation] in zip(children, parents, translations, strict=True):
            rows[child].append((parent, translation))

    assert set(rows) == set(FRAMES)
    for frame in FRAMES:
        assert len(rows[frame]) == N_SAMPLES
        assert {parent for parent, _ in rows[frame]} == {WORLD_FRAME}
        last = rows[frame][-1][1]
        assert last == pytest.approx(pose_at(N_SAMPLES - 1, frame)[0], rel=1e-6, abs=1e-7)


# --- failures ----------------------------------------------------------------------------------


class RolloutError(RuntimeError):
    """The simulator failing half-way through a rollout."""


def _fail_half_way(path: Path) -> None:
    with McapRecorder(path, make_scene()) as rec:
        for i in range(N_SAMPLES):
            rec.write_poses(i * PERIOD_NS, {f: pose_at(i, f) for f in FRAMES})
            if i == N_SAMPLES // 2:
                raise RolloutError("the arm hit the table")


def test_failed_recording_leaves_no_file(tmp_path: Path) -> None:
    path = tmp_path / "rollout.mcap"
    with pytest.raises(RolloutError):
        _fail_half_way(path)
    assert list(tmp_path.iterdir()) == []


def test_failed_recording_keeps_the_older_file(recording: Path) -> None:
    before = recording.read_bytes()
    with pytest.raises(RolloutError):
        _fail_half_way(recording)
    assert recording.read_bytes() == before
    assert sorted(p.name for p in recording.parent.iterdir()) == [recording.name]
    assert len(read_all(recording)["tf"]) == N_SAMPLES


def test_failure_while_opening_keeps_the_older_file(
    recording: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    before = recording.read_bytes()

    def full_disk(*args: object) -> None:
        raise OSError("no space left on device")

    monkeypatch.setattr("mcap.writer.Writer.add_metadata", full_disk)
    with pytest.raises(OSError, match="no space"), McapRecorder(recording, make_scene()):
        pass
    assert recording.read_bytes() == before
    assert sorted(p.name for p in recording.parent.iterdir()) == [recording.name]


def test_recorder_can_record_again(tmp_path: Path) -> None:
    rec = McapRecorder(tmp_path / "a.mcap", make_scene())
    with rec:
        rec.write_poses(1_000, {"red": pose_at(0, "red")})
    with rec:  # a fresh file: time starts over, counts too
        rec.write_poses(0, {"red": pose_at(0, "red")})
    assert rec.counts == {TF_TOPIC: 1}
    assert [m.log_time for m, _ in read_all(tmp_path / "a.mcap")["tf"]] == [0]


def test_backwards_timestamp_raises(tmp_path: Path) -> None:
    path = tmp_path / "rollout.mcap"
    with McapRecorder(path, make_scene()) as rec:
        rec.write_poses(2_000, {"red": pose_at(0, "red")})
        rec.write_properties(make_properties(0))  # t = 0 is fine: another topic
        with pytest.raises(SimError) as info:
            rec.write_poses(1_000, {"red": pose_at(1, "red")})
        assert "/tf" in str(info.value) and "1000 ns" in str(info.value)
        assert "2000 ns" in str(info.value)
        with pytest.raises(SimError, match=r"/properties: timestamp 0 ns .* 33333333 ns"):
            rec.write_properties(make_properties(1))
            rec.write_properties(make_properties(0))
        rec.write_action(ActionLabel("pick", ("red",), 500, 900))
        with pytest.raises(SimError, match=r"/actions: timestamp 100 ns .* 500 ns"):
            rec.write_action(ActionLabel("pick", ("red",), 100, 900))
    # the refused messages were not written; the rest was
    data = read_all(path)
    assert [m.log_time for m, _ in data["tf"]] == [2_000]
    assert [s.t_ns for _, s in data["properties"]] == [0, PERIOD_NS]
    assert len(data["actions"]) == 1


def test_unknown_frames_and_bad_poses_raise(tmp_path: Path) -> None:
    with McapRecorder(tmp_path / "a.mcap", make_scene()) as rec:
        with pytest.raises(SimError, match=r"unknown frame\(s\) 'green'.*known: blue, gripper"):
            rec.write_poses(0, {"green": pose_at(0, "red")})
        with pytest.raises(SimError, match=r"/tf: pose of 'red' at 0 ns.*norm 2"):
            rec.write_poses(0, {"red": ((0, 0, 0), (0, 0, 0, 2))})
        with pytest.raises(SimError, match="integer nanoseconds"):
            rec.write_poses(0.5, {"red": pose_at(0, "red")})  # type: ignore[arg-type]
        with pytest.raises(SimError, match="unknown object"):
            rec.write_properties(PropertySample(0, {"green": {"dirt": 0.0}}))
        with pytest.raises(SimError, match="no poses"):
            rec.write_poses(0, {})


def test_writing_outside_the_with_block_raises(tmp_path: Path) -> None:
    rec = McapRecorder(tmp_path / "a.mcap", make_scene())
    with pytest.raises(SimError, match="not open"):
        rec.write_poses(0, {"red": pose_at(0, "red")})
    with rec:
        pass
    with pytest.raises(SimError, match="not open"):
        rec.write_action(make_labels()[0])
    assert read_all(tmp_path / "a.mcap")["summary"].statistics.message_count == 0


def test_bad_options_raise(tmp_path: Path) -> None:
    with pytest.raises(SimError, match="written by the recorder"):
        McapRecorder(tmp_path / "a.mcap", make_scene(), metadata={SCENE_METADATA: {}})
    with pytest.raises(SimError, match="unknown compression"):
        McapRecorder(tmp_path / "a.mcap", make_scene(), compression="gzip")  # type: ignore[arg-type]
    with pytest.raises(SimError, match="strings to strings"):
        McapRecorder(tmp_path / "a.mcap", make_scene(), metadata={"x": {"k": 1}})  # type: ignore[dict-item]
    with pytest.raises(SimError, match="recording_id"):
        McapRecorder(tmp_path / "a.mcap", make_scene(), recording_id="")
    assert list(tmp_path.iterdir()) == []
