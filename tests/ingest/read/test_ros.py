"""Tests of ``dominfer.ingest.read.ros``: each decoder reads what ``rosbags`` serializes (ROS 1,
and CDR in both byte orders) to the values ``rosbags``' own deserializer gives; bad bytes are
an IngestError; the ROS 1 MD5 sums are the standard definitions'."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest
from mcap.records import Schema

from dominfer.errors import IngestError
from dominfer.ingest.read import ros
from dominfer.ingest.read.mcap_records import Messages
from dominfer.ingest.read.transforms import MessageError, TransformColumns
from tests.ingest.read.bags import ros1_typestore

SECOND = 1_000_000_000
STAMP = 1_700_000_000 * SECOND + 250_000_000
ENCODINGS = ("ros1", "cdr-le", "cdr-be")


def _stores() -> dict[str, Any]:
    from rosbags.typesys import Stores, get_typestore

    return {"ros1": ros1_typestore(), "cdr": get_typestore(Stores.ROS2_HUMBLE)}


STORES = _stores()


def _header(store: Any, ros1: bool, frame: str, t_ns: int = STAMP, seq: int = 7) -> Any:
    types = store.types
    stamp = types["builtin_interfaces/msg/Time"](t_ns // SECOND, t_ns % SECOND)
    header = types["std_msgs/msg/Header"]
    return header(seq, stamp, frame) if ros1 else header(stamp, frame)


def _pose(store: Any, i: int) -> Any:
    types = store.types
    c, s = math.cos(0.3 * i), math.sin(0.3 * i)
    return types["geometry_msgs/msg/Pose"](
        types["geometry_msgs/msg/Point"](0.1 * i, -0.2, 0.3 + i),
        types["geometry_msgs/msg/Quaternion"](0.0, 0.0, s, c),
    )


def message(kind: str, encoding: str, frame: str = "camera") -> tuple[bytes, Any]:
    """A message of ``kind`` (ROS 2 name), serialized by rosbags in ``encoding``, and the
    message object."""
    ros1 = encoding == "ros1"
    store = STORES["ros1" if ros1 else "cdr"]
    types = store.types
    header = _header(store, ros1, frame)
    if kind == ros.TF_MESSAGE or kind == ros.TRANSFORM_STAMPED:
        items = []
        for i, child in enumerate(("block0", "block1", "gripper")):
            pose = _pose(store, i)
            transform = types["geometry_msgs/msg/Transform"](
                types["geometry_msgs/msg/Vector3"](
                    pose.position.x, pose.position.y, pose.position.z
                ),
                pose.orientation,
            )
            items.append(types[ros.TRANSFORM_STAMPED](header, child, transform))
        msg = types[kind](items) if kind == ros.TF_MESSAGE else items[1]
    elif kind == ros.POSE_STAMPED:
        msg = types[kind](header, _pose(store, 2))
    elif kind == ros.POSE_WITH_COVARIANCE:
        covariance = np.arange(36, dtype=np.float64)
        inner = types["geometry_msgs/msg/PoseWithCovariance"](_pose(store, 3), covariance)
        msg = types[kind](header, inner)
    elif kind == ros.POSE_ARRAY:
        msg = types[kind](header, [_pose(store, i) for i in range(3)])
    elif kind == ros.JOINT_STATE:
        msg = types[kind](
            header,
            ["panda_joint1", "panda_finger_joint1"],
            np.array([0.5, 0.04]),
            np.array([0.1, 0.0]),
            np.zeros(0),
        )
    else:
        msg = types[kind]('{"t_ns":1,"values":{}}')
    if ros1:
        return bytes(store.serialize_ros1(msg, kind)), msg
    return bytes(store.serialize_cdr(msg, kind, little_endian=encoding == "cdr-le")), msg


def batch(*payloads: bytes, log_time: int = SECOND) -> Messages:
    lengths = np.array([len(p) for p in payloads], dtype=np.int64)
    end = np.cumsum(lengths)
    n = len(payloads)
    return Messages(
        b"".join(payloads),
        np.zeros(n, np.int64),
        np.full(n, log_time, np.int64),
        end - lengths,
        end,
    )


def schema(kind: str, encoding: str, ros1_name: bool = False) -> Schema:
    name = kind.replace("/msg/", "/") if ros1_name else kind
    return Schema(
        id=1, name=name, encoding="ros1msg" if encoding == "ros1" else "ros2msg", data=b""
    )


def _encoding(encoding: str) -> str:
    return "ros1" if encoding == "ros1" else "cdr"


def decode_poses(
    kind: str, encoding: str, payloads: list[bytes], names: str | tuple[str, ...] = "cube"
) -> list[tuple[int, str, str, tuple[float, ...]]]:
    columns = TransformColumns()
    decode = ros.pose_decoder(
        _encoding(encoding), schema(kind, encoding, encoding == "ros1"), 0, names, columns
    )
    assert decode is not None
    decode(batch(*payloads))
    raw = columns.arrays()
    return [
        (
            int(raw.t_ns[i]),
            raw.frame_names[raw.parent[i]],
            raw.frame_names[raw.child[i]],
            tuple(raw.values[i].tolist()),
        )
        for i in range(len(raw))
    ]


def _xyzw(q: Any) -> tuple[float, ...]:
    return (q.x, q.y, q.z, q.w)


def _seven(pose: Any) -> tuple[float, ...]:
    p = pose.position
    return (p.x, p.y, p.z, *_xyzw(pose.orientation))


@pytest.mark.parametrize("encoding", ENCODINGS)
@pytest.mark.parametrize("kind", [ros.TF_MESSAGE, ros.TRANSFORM_STAMPED])
def test_transforms_decode_to_rosbags_values(kind: str, encoding: str) -> None:
    data, msg = message(kind, encoding)
    items = msg.transforms if kind == ros.TF_MESSAGE else [msg]
    expected = [
        (
            STAMP,
            tf.header.frame_id,
            tf.child_frame_id,
            (
                tf.transform.translation.x,
                tf.transform.translation.y,
                tf.transform.translation.z,
                *_xyzw(tf.transform.rotation),
            ),
        )
        for tf in items
    ]
    assert decode_poses(kind, encoding, [data, data]) == expected * 2


@pytest.mark.parametrize("encoding", ENCODINGS)
@pytest.mark.parametrize("kind", [ros.POSE_STAMPED, ros.POSE_WITH_COVARIANCE])
def test_a_stamped_pose_is_the_named_object_in_its_header_frame(kind: str, encoding: str) -> None:
    data, msg = message(kind, encoding)
    pose = msg.pose.pose if kind == ros.POSE_WITH_COVARIANCE else msg.pose
    assert decode_poses(kind, encoding, [data]) == [(STAMP, "camera", "cube", _seven(pose))]


@pytest.mark.parametrize("encoding", ENCODINGS)
def test_a_pose_array_names_its_poses_in_order(encoding: str) -> None:
    data, msg = message(ros.POSE_ARRAY, encoding)
    named = decode_poses(ros.POSE_ARRAY, encoding, [data], ("a", "b", "c"))
    assert named == [(STAMP, "camera", n, _seven(p)) for n, p in zip("abc", msg.poses, strict=True)]
    numbered = decode_poses(ros.POSE_ARRAY, encoding, [data], "cube")
    assert [child for _, _, child, _ in numbered] == ["cube_0", "cube_1", "cube_2"]
    with pytest.raises(MessageError, match="more than the 2 poses named"):
        decode_poses(ros.POSE_ARRAY, encoding, [data], ("a", "b"))


@pytest.mark.parametrize("encoding", ENCODINGS)
def test_joint_states_decode_to_names_and_positions(encoding: str) -> None:
    data, msg = message(ros.JOINT_STATE, encoding)
    joints = ros.JointColumns()
    decode = ros.joint_decoder(_encoding(encoding), schema(ros.JOINT_STATE, encoding), joints)
    assert decode is not None
    decode(batch(data))
    assert joints.t_ns == [STAMP, STAMP]
    assert joints.joint == list(msg.name)
    assert joints.position == msg.position.tolist()


def test_json_joint_states_decode_too() -> None:
    joints = ros.JointColumns()
    json_schema = Schema(id=1, name="sensor_msgs/msg/JointState", encoding="jsonschema", data=b"")
    decode = ros.joint_decoder("json", json_schema, joints)
    assert decode is not None
    decode(
        batch(
            b'{"header":{"stamp":{"sec":2,"nanosec":5}},"name":["j1","j2"],"position":[1,2.5]}',
            b'{"name":["j1"],"position":[],"velocity":[0.1]}',
        )
    )
    assert (joints.t_ns, joints.joint, joints.position) == (
        [2 * SECOND + 5] * 2,
        ["j1", "j2"],
        [1.0, 2.5],
    )
    with pytest.raises(MessageError, match=r"names 2 joint.*gives 1 position"):
        decode(batch(b'{"name":["a","b"],"position":[1.0]}'))


@pytest.mark.parametrize("encoding", ENCODINGS)
def test_strings_give_their_text(encoding: str) -> None:
    data, msg = message(ros.STRING, encoding)
    found = ros.string_payloads(batch(data), _encoding(encoding))
    start, end = int(found.start[0]), int(found.end[0])
    assert found.data[start:end] == msg.data.encode()
    with pytest.raises(MessageError, match="not a std_msgs/String"):
        ros.string_payloads(batch(data[:-3]), "ros1" if encoding == "ros1" else "cdr")


@pytest.mark.parametrize("encoding", ENCODINGS)
@pytest.mark.parametrize(
    "kind",
    [
        ros.TF_MESSAGE,
        ros.TRANSFORM_STAMPED,
        ros.POSE_STAMPED,
        ros.POSE_WITH_COVARIANCE,
        ros.POSE_ARRAY,
    ],
)
def test_a_message_cut_short_is_an_ingest_error(kind: str, encoding: str) -> None:
    data, _ = message(kind, encoding)
    for cut in (len(data) - 1, len(data) // 2, 6):
        with pytest.raises(MessageError) as failed:
            decode_poses(kind, encoding, [data[:cut]], ("a", "b", "c"))
        assert isinstance(failed.value.error, IngestError)


def test_a_ros1_message_with_bytes_left_over_is_not_the_standard_definition() -> None:
    data, _ = message(ros.POSE_STAMPED, "ros1")
    with pytest.raises(MessageError, match="not the standard definition"):
        decode_poses(ros.POSE_STAMPED, "ros1", [data + b"\x00" * 8])


def test_empty_frame_ids_are_errors() -> None:
    data, _ = message(ros.POSE_STAMPED, "ros1", frame="")
    with pytest.raises(MessageError, match=r"header\.frame_id is empty"):
        decode_poses(ros.POSE_STAMPED, "ros1", [data])
    data, _ = message(ros.TF_MESSAGE, "cdr-le", frame="")
    with pytest.raises(MessageError, match="both must be non-empty"):
        decode_poses(ros.TF_MESSAGE, "cdr-le", [data])


def test_a_zero_stamp_is_the_log_time() -> None:
    store = STORES["ros1"]
    msg = store.types[ros.POSE_STAMPED](_header(store, True, "world", 0), _pose(store, 1))
    columns = TransformColumns()
    decode = ros.pose_decoder("ros1", schema(ros.POSE_STAMPED, "ros1"), 0, "cube", columns)
    assert decode is not None
    decode(batch(bytes(store.serialize_ros1(msg, ros.POSE_STAMPED)), log_time=42 * SECOND))
    assert columns.t_ns == [42 * SECOND]


def test_the_ros1_md5_sums_are_the_standard_definitions() -> None:
    store = STORES["ros1"]
    for kind, md5 in ros.ROS1_MD5.items():
        assert store.generate_msgdef(kind)[1] == md5, kind
    assert ros.definition_problem(ros.TF_MESSAGE, "ros1", ros.ROS1_MD5[ros.TF_MESSAGE]) is None
    assert ros.definition_problem(ros.TF_MESSAGE, "cdr", "0" * 32) is None  # ROS 2: no MD5
    problem = ros.definition_problem(ros.POSE_STAMPED, "ros1", "0" * 32)
    assert problem is not None and "not the standard geometry_msgs/PoseStamped" in problem


def test_type_names_and_encodings_are_matched() -> None:
    assert ros.canonical("tf/tfMessage") == ros.canonical("tf2_msgs/TFMessage") == ros.TF_MESSAGE
    assert ros.canonical("geometry_msgs/msg/PoseArray") == ros.POSE_ARRAY
    assert ros.canonical("geometry_msgs/Twist") is None
    assert ros.names_object("geometry_msgs/PoseArray") and not ros.names_object(ros.TF_MESSAGE)
    assert ros.encoding_of("ros1", "ros1msg") == "ros1"
    assert ros.encoding_of("cdr", "ros2idl") == "cdr"
    assert ros.encoding_of("cdr", "ros1msg") is None
    assert ros.encoding_of("protobuf", "protobuf") is None
    columns = TransformColumns()
    assert ros.pose_decoder("json", schema(ros.TF_MESSAGE, "cdr"), 0, "x", columns) is None
