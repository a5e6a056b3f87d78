"""The log format's values: round trips through their JSON / metadata forms, and their checks."""

from __future__ import annotations

import json
import math
import pickle
import subprocess
import sys
from typing import Any

import numpy as np
import pytest

from dominfer.errors import IngestError
from dominfer.log_format import (
    ACTIONS_SCHEMA,
    FORMAT_VERSION,
    GRIPPER_FRAME,
    GRIPPER_WIDTH,
    PROPERTIES_SCHEMA,
    ROS2_JOINT_STATE,
    ROS2_JOINT_STATE_DEFINITION,
    ROS2_STRING,
    ROS2_STRING_DEFINITION,
    WORLD_FRAME,
    ActionLabel,
    JointState,
    PoseLike,
    PropertySample,
    RobotDescription,
    SceneInfo,
    SceneObject,
    Transform,
    as_pose,
    decode_frame_transforms,
    decode_joint_state,
    decode_ros2_string,
    encode_frame_transforms,
    encode_ros2_string,
    encode_transforms,
    frame_transforms_bytes,
    json_schema_bytes,
)
from dominfer.logic import GroundAction


def make_scene(**changes: Any) -> SceneInfo:
    """Two blocks and a table, with every optional field set."""
    fields: dict[str, Any] = {
        "objects": (
            SceneObject("red", "block", (0.04, 0.04, 0.04), (1.0, 0.0, 0.0, 1.0)),
            SceneObject("blue", "block", (0.05, 0.04, 0.03), (0.0, 0.0, 1.0, 0.5)),
            SceneObject("table", "table", (1.2, 1.6, 0.1), None, fixture=True),
        ),
        "task": "stacking",
        "seed": 7,
        "extra": {"sim": "pybullet 3.2.6", "noise": "0.001"},
    }
    fields.update(changes)
    return SceneInfo(**fields)


# --- scene -------------------------------------------------------------------------------------


def test_scene_round_trips_through_metadata() -> None:
    scene = make_scene()
    meta = scene.to_metadata()
    assert all(isinstance(k, str) and isinstance(v, str) for k, v in meta.items())
    assert meta["format_version"] == str(FORMAT_VERSION)
    assert meta["task"] == "stacking" and meta["seed"] == "7"
    back = SceneInfo.from_metadata(meta)
    assert back == scene
    assert back.objects[2].fixture is True
    assert back.objects[1].color == (0.0, 0.0, 1.0, 0.5)
    assert dict(back.extra) == {"sim": "pybullet 3.2.6", "noise": "0.001"}


def test_scene_without_optional_fields_round_trips() -> None:
    scene = SceneInfo((SceneObject("a", "block", (0.1, 0.1, 0.1)),))
    meta = scene.to_metadata()
    assert "task" not in meta and "seed" not in meta
    back = SceneInfo.from_metadata(meta)
    assert back == scene
    assert back.task is None and back.seed is None and back.objects[0].color is None


def test_scene_object_round_trips_through_dict() -> None:
    size, color = [0.2, 0.2, 0.02], [0.5, 0.5, 0.5, 1]  # lists are taken, stored as tuples
    obj = SceneObject("plate1", "plate", size, color, fixture=False)  # type: ignore[arg-type]
    assert obj.size == (0.2, 0.2, 0.02) and isinstance(obj.size, tuple)
    assert SceneObject.from_dict(json.loads(json.dumps(obj.to_dict()))) == obj


def test_scene_is_hashable_picklable_and_read_only() -> None:
    scene = make_scene()
    assert hash(scene) == hash(make_scene())
    assert len({scene, make_scene(), make_scene(seed=8)}) == 2
    assert pickle.loads(pickle.dumps(scene)) == scene
    with pytest.raises(TypeError):
        scene.extra["sim"] = "other"  # type: ignore[index]
    assert scene.names == ("red", "blue", "table")
    assert scene.object_named("blue").size == (0.05, 0.04, 0.03)
    with pytest.raises(IngestError, match="red, blue, table"):
        scene.object_named("green")


@pytest.mark.parametrize(
    ("args", "kwargs", "match"),
    [
        (("Red", "block", (1, 1, 1)), {}, "not a valid name"),
        (("two words", "block", (1, 1, 1)), {}, "not a valid name"),
        ((WORLD_FRAME, "block", (1, 1, 1)), {}, "reserved"),
        ((GRIPPER_FRAME, "block", (1, 1, 1)), {}, "reserved"),
        (("a", "", (1, 1, 1)), {}, "type name"),
        (("a", "block", (1, 1)), {}, "size must be 3 numbers"),
        (("a", "block", (1, -1, 1)), {}, "negative"),
        (("a", "block", (1, math.nan, 1)), {}, "finite"),
        (("a", "block", (1, True, 1)), {}, "must be a number"),
        (("a", "block", (1, 1, 1), (1, 0, 0)), {}, "color must be 4 numbers"),
        (("a", "block", (1, 1, 1), (1, 0, 0, 2)), {}, r"\[0, 1\]"),
        (("a", "block", (1, 1, 1)), {"fixture": "yes"}, "fixture"),
    ],
)
def test_scene_object_rejects_bad_values(
    args: tuple[Any, ...], kwargs: dict[str, Any], match: str
) -> None:
    with pytest.raises(IngestError, match=match):
        SceneObject(*args, **kwargs)


@pytest.mark.parametrize(
    ("changes", "match"),
    [
        ({"objects": (SceneObject("a", "block", (1, 1, 1)),) * 2}, "listed twice"),
        ({"objects": ("a",)}, "SceneObject"),
        ({"task": ""}, "task"),
        ({"seed": 1.5}, "seed must be an integer"),
        ({"seed": True}, "seed must be an integer"),
        ({"extra": {"k": 1}}, r"extra\['k'\] must be a string"),
        ({"extra": {"": "v"}}, "extra key"),
    ],
)
def test_scene_rejects_bad_values(changes: dict[str, Any], match: str) -> None:
    with pytest.raises(IngestError, match=match):
        make_scene(**changes)


def _meta(**changes: str | None) -> dict[str, str]:
    meta = make_scene().to_metadata()
    for key, value in changes.items():
        if value is None:
            del meta[key]
        else:
            meta[key] = value
    return meta


@pytest.mark.parametrize(
    ("meta", "match"),
    [
        (_meta(objects=None), "missing key.*objects"),
        (_meta(colour="red"), "unknown key.*colour"),
        (_meta(format_version=str(FORMAT_VERSION + 1)), "upgrade dominfer"),
        (_meta(format_version="one"), "not a number"),
        (_meta(objects="[{"), "not valid JSON"),
        (_meta(objects="{}"), "must be a JSON list"),
        (_meta(objects='[{"name": "a"}]'), r"objects\[0\].*missing key"),
        (_meta(objects='[{"name":"a","type":"block","size":[1,1],"color":null,"fixture":false}]'),
         "size must be 3 numbers"),
        (_meta(extra="[]"), "must be a JSON object"),
        (_meta(seed="seven"), "not an integer"),
    ],
)  # fmt: skip
def test_scene_metadata_rejects_malformed_records(meta: dict[str, str], match: str) -> None:
    with pytest.raises(IngestError, match=match) as info:
        SceneInfo.from_metadata(meta)
    assert str(info.value).startswith("dominfer.scene")


# --- /properties -------------------------------------------------------------------------------


def test_property_sample_round_trips_through_json() -> None:
    sample = PropertySample(
        1_500_000_000,
        {GRIPPER_FRAME: {GRIPPER_WIDTH: 0.08}, "red": {"temperature": 21.5, "dirt": 1}},
    )
    assert sample.values["red"]["dirt"] == 1.0 and isinstance(sample.values["red"]["dirt"], float)
    data = sample.to_json()
    assert json.loads(data) == {
        "t_ns": 1_500_000_000,
        "values": {"gripper": {"width": 0.08}, "red": {"dirt": 1.0, "temperature": 21.5}},
    }
    back = PropertySample.from_json(data)
    assert back == sample
    assert PropertySample.from_json(data.decode()) == sample
    assert hash(back) == hash(sample)
    assert pickle.loads(pickle.dumps(sample)) == sample


def test_property_sample_accepts_numpy_scalars() -> None:
    sample = PropertySample(np.int64(10), {"red": {"ink": np.float32(0.25)}})  # type: ignore[arg-type,dict-item]
    assert sample.t_ns == 10 and type(sample.t_ns) is int
    assert PropertySample.from_json(sample.to_json()) == sample


@pytest.mark.parametrize(
    ("t_ns", "values", "match"),
    [
        (-1, {}, "at least 0"),
        (1.0, {}, "t_ns must be an integer"),
        (0, {"red": {"dirt": math.inf}}, "finite"),
        (0, {"red": {"dirt": True}}, "must be a number"),
        (0, {"red": {"dirt": "0.5"}}, "must be a number"),
        (0, {"red": 0.5}, "must be a mapping"),
        (0, {"": {"dirt": 0.5}}, "object name"),
        (0, {"red": {" dirt": 0.5}}, "property name"),
        (0, [("red", {})], "must be a mapping"),
    ],
)
def test_property_sample_rejects_bad_values(t_ns: Any, values: Any, match: str) -> None:
    with pytest.raises(IngestError, match=match):
        PropertySample(t_ns, values)


@pytest.mark.parametrize(
    ("data", "match"),
    [
        (b"\xff", "not UTF-8"),
        (b"", "not valid JSON"),
        (b'{"t_ns": 1, "values": {}', "not valid JSON"),
        (b"[1, 2]", "expected a JSON object"),
        (b'{"t_ns": 1}', "missing key.*values"),
        (b'{"t_ns": 1, "values": {}, "time": 2}', "unknown key.*time"),
        (b'{"t_ns": 1, "t_ns": 2, "values": {}}', "duplicate key 't_ns'"),
        (b'{"t_ns": 1, "values": {"red": {"dirt": NaN}}}', "NaN is not JSON"),
        (b'{"t_ns": "1", "values": {}}', "t_ns must be an integer"),
        (b'{"t_ns": 1.5, "values": {}}', "t_ns must be an integer"),
        (b'{"t_ns": 1, "values": {"red": {"dirt": null}}}', "must be a number"),
    ],
)
def test_property_sample_from_json_rejects_malformed_messages(data: bytes, match: str) -> None:
    with pytest.raises(IngestError, match=match) as info:
        PropertySample.from_json(data, where="run.mcap /properties at 5 ns")
    assert str(info.value).startswith("run.mcap /properties at 5 ns: ")


# --- /actions ----------------------------------------------------------------------------------


def test_action_label_round_trips_through_json() -> None:
    label = ActionLabel("place", ["red", "table"], 100, 250)  # type: ignore[arg-type]
    assert label.arguments == ("red", "table")
    assert json.loads(label.to_json()) == {
        "name": "place",
        "arguments": ["red", "table"],
        "start_ns": 100,
        "end_ns": 250,
    }
    assert ActionLabel.from_json(label.to_json()) == label
    nullary = ActionLabel("open_gripper", (), 0, 1)
    assert ActionLabel.from_json(nullary.to_json()) == nullary


def test_action_label_window_is_half_open_and_maps_to_a_plan_step() -> None:
    label = ActionLabel.from_action(GroundAction("stack", ("red", "blue")), 10, 20)
    assert label.action == GroundAction("stack", ("red", "blue"))
    assert label.duration_ns == 10
    assert [label.contains(t) for t in (9, 10, 19, 20)] == [False, True, True, False]
    assert sorted([label, ActionLabel("pick", ("red",), 0, 10)])[0].name == "pick"


@pytest.mark.parametrize(
    ("args", "match"),
    [
        (("pick", ("red",), 10, 10), "start_ns 10 is not before end_ns 10"),
        (("pick", ("red",), 10, 5), "start_ns 10 is not before end_ns 5"),
        (("pick", ("red",), -1, 5), "at least 0"),
        (("pick", ("red",), 0.0, 5), "must be an integer"),
        (("Pick", ("red",), 0, 5), "not a valid name"),
        (("pick", "red", 0, 5), "sequence of names"),
        (("pick", ("red block",), 0, 5), "not a valid name"),
        (("pick", (3,), 0, 5), "must be a string"),
    ],
)
def test_action_label_rejects_bad_values(args: tuple[Any, ...], match: str) -> None:
    with pytest.raises(IngestError, match=match):
        ActionLabel(*args)


@pytest.mark.parametrize(
    ("data", "match"),
    [
        (b"pick(red)", "not valid JSON"),
        (b'"pick"', "expected a JSON object"),
        (b'{"name": "pick", "arguments": ["red"], "start_ns": 0}', "missing key.*end_ns"),
        (b'{"name": "pick", "arguments": "red", "start_ns": 0, "end_ns": 1}', "JSON list"),
        (b'{"name": "pick", "arguments": [], "start_ns": 5, "end_ns": 1}', "not before"),
        (b'{"name": "pick", "arguments": [], "start_ns": 0, "end_ns": 1, "x": 0}', "unknown"),
        (b'{"name": null, "arguments": [], "start_ns": 0, "end_ns": 1}', "must be a string"),
    ],
)
def test_action_label_from_json_rejects_malformed_messages(data: bytes, match: str) -> None:
    with pytest.raises(IngestError, match=match) as info:
        ActionLabel.from_json(data)
    assert str(info.value).startswith("/actions: ")


# --- JSON schemas ------------------------------------------------------------------------------


def test_json_schemas_are_valid_and_describe_the_messages() -> None:
    jsonschema = pytest.importorskip("jsonschema")
    cases = [
        (PROPERTIES_SCHEMA, PropertySample(3, {"gripper": {"width": 0.01}}).to_json(),
         b'{"t_ns": 3, "values": {"red": {"dirt": "high"}}}'),
        (ACTIONS_SCHEMA, ActionLabel("pick", ("red",), 0, 9).to_json(),
         b'{"name": "pick", "arguments": [1], "start_ns": 0, "end_ns": 9}'),
    ]  # fmt: skip
    for schema, good, bad in cases:
        as_written = json.loads(json_schema_bytes(schema))
        jsonschema.Draft202012Validator.check_schema(as_written)
        validator = jsonschema.Draft202012Validator(as_written)
        validator.validate(json.loads(good))
        assert not validator.is_valid(json.loads(bad))


# --- /tf ---------------------------------------------------------------------------------------


def test_frame_transforms_round_trip() -> None:
    half = math.sqrt(0.5)
    poses: dict[str, PoseLike] = {
        "red": ((0.1, -0.2, 0.3), (0.0, 0.0, half, half)),
        GRIPPER_FRAME: (np.array([0.5, 0.0, 0.9]), np.array([1.0, 0.0, 0.0, 0.0])),
    }
    message = encode_frame_transforms(2_000_000_001, poses)
    assert type(message).DESCRIPTOR.full_name == "foxglove.FrameTransforms"
    assert message.transforms[0].timestamp.seconds == 2
    assert message.transforms[0].timestamp.nanos == 1
    back = decode_frame_transforms(type(message).FromString(message.SerializeToString()))
    assert back == (
        Transform(2_000_000_001, WORLD_FRAME, "red", poses["red"]),  # type: ignore[arg-type]
        Transform(2_000_000_001, WORLD_FRAME, GRIPPER_FRAME, ((0.5, 0.0, 0.9), (1, 0, 0, 0))),
    )


@pytest.mark.parametrize(
    ("pose", "match"),
    [
        (((0, 0, 0), (0, 0, 0, 2)), "norm 2"),
        (((0, 0, 0), (0, 0, 0, 0)), "norm 0"),
        (((0, 0), (0, 0, 0, 1)), "position must be 3 numbers"),
        (((0, 0, math.nan), (0, 0, 0, 1)), "finite"),
        (((0, 0, 0),), "expected"),
    ],
)
def test_poses_are_checked(pose: Any, match: str) -> None:
    with pytest.raises(IngestError, match=match):
        as_pose(pose)
    with pytest.raises(IngestError, match=r"pose of 'red' at 5 ns"):
        encode_frame_transforms(5, {"red": pose})


def test_log_format_imports_no_heavy_module() -> None:
    heavy = ["google.protobuf", "foxglove_schemas_protobuf", "mcap", "rerun", "torch", "pybullet"]
    code = (
        "import sys, dominfer.log_format; "
        f"print([m for m in {heavy!r} + ['dominfer.sim'] if m in sys.modules])"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


def test_transforms_may_each_have_their_own_parent() -> None:
    links = [
        (WORLD_FRAME, "link0", ((0.0, 0.0, 0.5), (0.0, 0.0, 0.0, 1.0))),
        ("link0", "link1", ((0.0, 0.0, 0.333), (0.0, 0.0, 0.6, 0.8))),
    ]
    message = encode_transforms(7, links)
    back = decode_frame_transforms(type(message).FromString(message.SerializeToString()))
    assert [(tf.parent, tf.child, tf.pose) for tf in back] == links
    with pytest.raises(IngestError, match="parent frame"):
        encode_transforms(7, [("", "link1", links[1][2])])


# --- the robot ---------------------------------------------------------------------------------


def test_joint_state_round_trips_through_cdr() -> None:
    state = JointState(1_500_000_001, ("j1", "finger"), (np.float64(0.25), -1))
    assert state.positions == (0.25, -1.0)
    assert JointState.from_cdr(state.to_cdr()) == state
    assert decode_joint_state(state.to_cdr()) == (1_500_000_001, ("j1", "finger"), (0.25, -1.0))
    assert JointState.from_cdr(JointState(0, (), ()).to_cdr()) == JointState(0, (), ())


def test_joint_state_cdr_is_what_ros2_writes() -> None:
    dynamic = pytest.importorskip("mcap_ros2._dynamic")
    write = dynamic.serialize_dynamic(ROS2_JOINT_STATE, ROS2_JOINT_STATE_DEFINITION)
    message = {
        "header": {"stamp": {"sec": 2, "nanosec": 7}, "frame_id": ""},
        "name": ["panda_joint1", "a"],
        "position": [0.5, -0.125],
        "velocity": [],
        "effort": [],
    }
    ros = write[ROS2_JOINT_STATE](message)
    assert JointState(2_000_000_007, ("panda_joint1", "a"), (0.5, -0.125)).to_cdr() == ros
    # a real driver fills velocity, effort and the frame: read past them
    full = write[ROS2_JOINT_STATE](
        {**message, "header": {"stamp": {"sec": 2, "nanosec": 7}, "frame_id": "base"},
         "velocity": [1.0, 2.0], "effort": [3.0, 4.0]}
    )  # fmt: skip
    assert decode_joint_state(full) == (2_000_000_007, ("panda_joint1", "a"), (0.5, -0.125))
    strings = dynamic.serialize_dynamic(ROS2_STRING, ROS2_STRING_DEFINITION)
    assert encode_ros2_string("<robot/>") == strings[ROS2_STRING]({"data": "<robot/>"})
    assert decode_ros2_string(encode_ros2_string("<robot name='ü'/>")) == "<robot name='ü'/>"


def test_big_endian_joint_states_are_read() -> None:
    body = (
        b"\x00\x00\x00\x00"  # CDR_BE
        + (3).to_bytes(4, "big") + (5).to_bytes(4, "big")  # stamp
        + (1).to_bytes(4, "big") + b"\x00\x00\x00\x00"  # frame_id "", padded
        + (1).to_bytes(4, "big") + (2).to_bytes(4, "big") + b"j\x00\x00\x00"  # name ["j"]
        + (1).to_bytes(4, "big") + np.array([0.5], ">f8").tobytes()  # 8-aligned already
    )  # fmt: skip
    assert decode_joint_state(body) == (3_000_000_005, ("j",), (0.5,))


@pytest.mark.parametrize(
    ("data", "match"),
    [
        (b"", "not a CDR"),
        (b"\x00\x07\x00\x00", "not plain CDR"),
        (JointState(1, ("a",), (1.0,)).to_cdr()[:-20], "not a CDR"),
        (b"\x00\x01\x00\x00" + b"\xff" * 12, "not a CDR"),  # a sequence longer than the data
    ],
)
def test_malformed_joint_states_are_refused(data: bytes, match: str) -> None:
    with pytest.raises(IngestError, match=match):
        decode_joint_state(data)


@pytest.mark.parametrize(
    ("args", "match"),
    [
        ((0, ("a", "a"), (1.0, 2.0)), "named twice"),
        ((0, ("a",), (1.0, 2.0)), "positions must be 1 numbers"),
        ((0, ("a",), (math.nan,)), "finite"),
        ((-1, ("a",), (1.0,)), "at least 0"),
        ((0, "a", (1.0,)), "sequence of joint names"),
        ((0, ("",), (1.0,)), "joint name"),
    ],
)
def test_joint_state_rejects_bad_values(args: tuple[Any, ...], match: str) -> None:
    with pytest.raises(IngestError, match=match):
        JointState(*args)


def make_description() -> RobotDescription:
    visual = '<visual><geometry><mesh filename="package://pkg/m/a.stl"/></geometry></visual>'
    urdf = f'<robot name="r"><link name="l">{visual}</link></robot>'
    return RobotDescription("pkg", urdf, {"m/a.stl": b"solid", "m/b.obj": b"v"}, "r.urdf")


def test_robot_description_round_trips_through_attachments() -> None:
    description = make_description()
    attachments = description.attachments()
    assert [(name, media) for name, media, _ in attachments] == [
        ("pkg/r.urdf", "application/xml"),
        ("pkg/m/a.stl", "model/stl"),
        ("pkg/m/b.obj", "model/obj"),
    ]
    back = RobotDescription.from_attachments({n: d for n, _, d in attachments})
    assert back == description and hash(back) == hash(description)
    assert pickle.loads(pickle.dumps(description)) == description
    assert 'filename="m/a.stl"' in description.relative_urdf()
    assert RobotDescription.from_attachments({"notes.txt": b"x"}) is None
    with pytest.raises(IngestError, match="more than one URDF"):
        RobotDescription.from_attachments({"a/a.urdf": b"<robot/>", "b/b.urdf": b"<robot/>"})


@pytest.mark.parametrize(
    ("changes", "match"),
    [
        ({"package": "a/b"}, "package"),
        ({"urdf": " "}, "URDF is empty"),
        ({"urdf_name": "r.xml"}, "ending in .urdf"),
        ({"meshes": {"../a.stl": b""}}, "relative path"),
        ({"meshes": {"/a.stl": b""}}, "relative path"),
        ({"meshes": {"a.stl": "text"}}, "must be bytes"),
    ],
)
def test_robot_description_rejects_bad_values(changes: dict[str, Any], match: str) -> None:
    fields = {"package": "pkg", "urdf": "<robot/>", "meshes": {}, "urdf_name": "r.urdf"}
    with pytest.raises(IngestError, match=match):
        RobotDescription(**{**fields, **changes})


def test_the_formats_own_encoder_writes_the_protobuf_librarys_bytes() -> None:
    rng = np.random.default_rng(3)
    for _ in range(500):
        t_ns = int(rng.choice([0, 1, 999_999_999, 10**9, int(rng.integers(0, 2**62))]))
        transforms = []
        for k in range(int(rng.integers(0, 4))):
            # zeros, as a joint's geometry makes them, are left out; a -0.0 is written
            values = rng.choice([0.0, -0.0, 0.3, -1.7, float(rng.normal())], size=7)
            quaternion = (
                values[3:] / np.linalg.norm(values[3:]) if values[3:].any() else [0, 0, 0, 1]
            )
            parent = str(rng.choice(["world", "pånda_link0", "a" * 200]))
            transforms.append((parent, f"child{k}", (tuple(values[:3]), tuple(quaternion))))
        expected = encode_transforms(t_ns, transforms).SerializeToString()
        assert frame_transforms_bytes(t_ns, transforms) == expected
    with pytest.raises(IngestError, match="child frame"):
        frame_transforms_bytes(0, [(WORLD_FRAME, " a", ((0, 0, 0), (0, 0, 0, 1)))])
