"""Tests of ``dominfer.ingest.read.protobuf_frames``: FrameTransforms decoded as protobuf does.

The layout decoder must give exactly what the protobuf library gives, message by message, for
any mix of messages, including those it leaves to the library (unknown or repeated fields,
stamps out of range, empty names), and fail at the same message with the same error.
"""

from __future__ import annotations

import numpy as np
import pytest
from foxglove_schemas_protobuf.FrameTransforms_pb2 import FrameTransforms
from google.protobuf import descriptor_pb2
from hypothesis import given, settings
from hypothesis import strategies as st
from mcap.records import Schema
from mcap_protobuf.schema import build_file_descriptor_set

from dominfer.ingest.read import foxglove
from dominfer.ingest.read.mcap_records import Messages
from dominfer.ingest.read.protobuf_frames import FrameTransformsDecoder, has_foxglove_layout
from dominfer.ingest.read.transforms import (
    BatchDecoder,
    MessageError,
    RawTransforms,
    TransformColumns,
    each,
)

SCHEMA = Schema(
    id=1,
    name="foxglove.FrameTransforms",
    encoding="protobuf",
    data=build_file_descriptor_set(FrameTransforms).SerializeToString(),
)
PARSE = foxglove._protobuf_parser(SCHEMA)


def batch(messages: list[bytes], first_time: int = 1_000) -> Messages:
    sizes = np.array([len(m) for m in messages], dtype=np.int64)
    end = np.cumsum(sizes)
    return Messages(
        b"".join(messages),
        np.ones(len(messages), dtype=np.int64),
        first_time + np.arange(len(messages), dtype=np.int64),
        end - sizes,
        end,
    )


def decode(messages: list[bytes], fast: bool) -> RawTransforms | tuple[int, str]:
    """The transforms of ``messages`` decoded the fast way or the library's way, or the index
    and text of the error of the first that does not decode."""
    columns = TransformColumns()
    topic = columns.topic_code("/tf")
    decoder: BatchDecoder
    if fast:  # as foxglove.decoder makes it, with the library's parser made once for the tests
        decoder = FrameTransformsDecoder(topic, columns, foxglove._pb_rows(PARSE))
    else:
        decoder = each(foxglove._pb_frame_transforms(PARSE, topic, "tf", columns))
    try:
        decoder(batch(messages))
    except MessageError as failed:
        return failed.index, str(failed.error)
    return columns.arrays()


def assert_same(messages: list[bytes]) -> RawTransforms | tuple[int, str]:
    fast, slow = decode(messages, True), decode(messages, False)
    if isinstance(slow, tuple) or isinstance(fast, tuple):
        assert fast == slow
        return fast
    assert fast.frame_names == slow.frame_names
    for name in ("topic", "t_ns", "parent", "child"):
        assert np.array_equal(getattr(fast, name), getattr(slow, name)), name
    assert np.array_equal(fast.values, slow.values, equal_nan=True)
    return fast


def frames(
    count: int, t_ns: int, x: float = 0.5, names: tuple[str, ...] = ("a", "b", "c")
) -> FrameTransforms:
    message = FrameTransforms()
    for i in range(count):
        tf = message.transforms.add()
        tf.timestamp.FromNanoseconds(t_ns)
        tf.parent_frame_id, tf.child_frame_id = "world", names[i % len(names)]
        tf.translation.x, tf.translation.y, tf.translation.z = x, 0.1 * i, 0.0
        tf.rotation.w = 1.0
    return message


def test_the_reader_decodes_foxglove_frame_transforms_with_layouts() -> None:
    columns = TransformColumns()
    decoder = foxglove.decoder("protobuf", SCHEMA, columns.topic_code("/tf"), "tf", columns)
    assert isinstance(decoder, FrameTransformsDecoder)


def test_a_recorder_log_decodes_through_a_few_layouts_to_what_protobuf_gives() -> None:
    messages = [frames(3, k * 33_333_333, x=0.5 + 0.01 * k).SerializeToString() for k in range(90)]
    found = assert_same(messages)
    assert not isinstance(found, tuple) and len(found) == 270
    columns = TransformColumns()
    decoder = FrameTransformsDecoder(columns.topic_code("/tf"), columns, foxglove._pb_rows(PARSE))
    decoder(batch(messages))
    assert 1 <= decoder.count <= 6  # nanos of 0 (whole seconds) or of other varint lengths


@pytest.mark.parametrize(
    ("seconds", "nanos"), [(-1, 0), (2**40, 0), (1, 1_500_000_000), (9_223_372_036, 900_000_000)]
)
def test_a_stamp_out_of_range_fails_at_its_message_with_protobufs_reading(
    seconds: int, nanos: int
) -> None:
    bad = frames(2, 0)
    bad.transforms[1].timestamp.seconds = seconds
    bad.transforms[1].timestamp.nanos = nanos
    good = [frames(2, k * 10**8).SerializeToString() for k in range(20)]
    found = assert_same([*good[:10], bad.SerializeToString(), *good[10:]])
    assert isinstance(found, tuple) and found[0] == 10
    assert "timestamp" in found[1]


def test_messages_no_layout_fits_are_left_to_protobuf_in_order() -> None:
    plain = [frames(2, k * 10**8).SerializeToString() for k in range(6)]
    unknown = plain[0] + b"\x10\x07"  # an unknown varint field 2 on FrameTransforms
    twice = plain[1] + frames(1, 5).SerializeToString()  # repeated field 1: one transform more
    zero = frames(1, 7)
    zero.transforms[0].translation.x = 0.0  # omitted, as protobuf omits zeros: another layout
    found = assert_same(
        [plain[2], unknown, twice, zero.SerializeToString(), plain[3], b"", plain[4]]
    )
    assert not isinstance(found, tuple)
    assert len(found) == 2 + 2 + 3 + 1 + 2 + 0 + 2
    empty_name = frames(1, 9)
    empty_name.transforms[0].child_frame_id = ""
    failed = assert_same([plain[0], empty_name.SerializeToString()])
    assert isinstance(failed, tuple) and failed[0] == 1 and "child_frame_id ''" in failed[1]
    assert assert_same([plain[0], b"\xff\xff\xff"])[0] == 1  # type: ignore[index]


def test_the_fast_path_needs_foxglove_field_numbers() -> None:
    assert has_foxglove_layout(SCHEMA)
    files = descriptor_pb2.FileDescriptorSet.FromString(SCHEMA.data)
    for proto in files.file:
        for message in proto.message_type:
            if message.name == "Vector3":
                message.field[0].number = 7  # x moved: the layout would misread it
    moved = Schema(id=1, name=SCHEMA.name, encoding="protobuf", data=files.SerializeToString())
    assert not has_foxglove_layout(moved)
    columns = TransformColumns()
    decoder = foxglove.decoder("protobuf", moved, columns.topic_code("/tf"), "tf", columns)
    assert decoder is not None and not isinstance(decoder, FrameTransformsDecoder)
    assert not has_foxglove_layout(Schema(id=1, name=SCHEMA.name, encoding="protobuf", data=b"x"))


_number = st.one_of(
    st.just(0.0),
    st.just(-0.0),
    st.floats(allow_nan=True, allow_infinity=True, width=64),
)
_transform = st.fixed_dictionaries(
    {
        "seconds": st.one_of(st.just(0), st.integers(-5, 2**34), st.just(9_223_372_036)),
        "nanos": st.one_of(st.just(0), st.integers(-3, 1_100_000_000)),
        "parent": st.sampled_from(["world", "camera", "", "wörld"]),
        "child": st.sampled_from(["a", "b", "gripper", ""]),
        "xyz": st.tuples(_number, _number, _number),
        "xyzw": st.tuples(_number, _number, _number, _number),
        "stamp": st.booleans(),
    }
)
_message = st.lists(_transform, max_size=4).map(lambda ts: _encode(ts))
_tail = st.sampled_from([b"", b"", b"", b"\x10\x01", b"\x0a\x00", b"\x0a\x03\x12\x01a"])


def _encode(transforms: list[dict[str, object]]) -> bytes:
    message = FrameTransforms()
    for spec in transforms:
        tf = message.transforms.add()
        if spec["stamp"]:
            tf.timestamp.seconds = spec["seconds"]  # type: ignore[assignment]
            tf.timestamp.nanos = spec["nanos"]  # type: ignore[assignment]
        tf.parent_frame_id, tf.child_frame_id = spec["parent"], spec["child"]  # type: ignore[assignment]
        tf.translation.x, tf.translation.y, tf.translation.z = spec["xyz"]  # type: ignore[misc]
        q = spec["xyzw"]
        tf.rotation.x, tf.rotation.y, tf.rotation.z, tf.rotation.w = q  # type: ignore[misc]
    return message.SerializeToString()


@settings(max_examples=60, deadline=None)
@given(
    st.lists(st.tuples(_message, _tail), min_size=1, max_size=8),
    st.integers(0, 10),
)
def test_any_mix_of_messages_decodes_as_protobuf_decodes_it(
    messages: list[tuple[bytes, bytes]], repeat: int
) -> None:
    encoded = [m + tail for m, tail in messages]
    assert_same(encoded + encoded[:1] * repeat)  # repeats: more messages of the first layout
