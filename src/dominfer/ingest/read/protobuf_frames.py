"""Many ``foxglove.FrameTransforms`` protobuf messages decoded at once, with numpy.

Reading a log is mostly decoding its ``/tf`` messages, and a protobuf library builds a Python
object for every field of every transform. But a recorder writes the same frames in the same
order at every tick, so almost all messages share a *layout*: the same bytes everywhere except
the doubles of the poses and the varints of the timestamps. :class:`FrameTransformsDecoder`
parses one message of each layout field by field (this module's own strict parser of the wire
format), then finds every other message of that layout by comparing, all at once, the bytes the
layout fixes (tags, lengths, frame names and the continuation bits of the varints), and reads
the doubles and the varints of all of them as numpy columns. A message that matches a layout
holds exactly the fields of the one it was built from, so it decodes to what the protobuf
library would give.

Messages that fit no layout (fields the layout parser does not expect: unknown or repeated
ones, a timestamp before 1970, varints in unusual lengths, names that are not UTF-8, …) and
messages whose timestamps are out of range are decoded one by one by the protobuf library with
the file's own descriptors, which also says what is wrong with a bad one. The fast path is used
only when those descriptors give FrameTransforms Foxglove's field numbers and types
(:func:`has_foxglove_layout`).
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from dominfer.errors import IngestError
from dominfer.ingest.read.mcap_records import Messages
from dominfer.ingest.read.transforms import MessageError, Pose7, TransformColumns

Row = tuple[int, str, str, Pose7]
"""One transform as the slow path decodes it: time, parent, child, pose."""

_NS = 1_000_000_000
_MAX_SECONDS = (2**63 - 1 - (_NS - 1)) // _NS  # the largest whole second a stamp may hold
_BLOCK = 2048  # messages compared at once (bounds the index arrays to a few MiB)
_MAX_LAYOUTS = 256  # beyond this many layouts the rest of a topic is decoded one by one

# field → (wire type, message type) of each message, as Foxglove's schemas define them
_FOXGLOVE = {
    "foxglove.FrameTransforms": {1: ("transforms", 11, 3, ".foxglove.FrameTransform")},
    "foxglove.FrameTransform": {
        1: ("timestamp", 11, 1, ".google.protobuf.Timestamp"),
        2: ("parent_frame_id", 9, 1, ""),
        3: ("child_frame_id", 9, 1, ""),
        4: ("translation", 11, 1, ".foxglove.Vector3"),
        5: ("rotation", 11, 1, ".foxglove.Quaternion"),
    },
    "google.protobuf.Timestamp": {1: ("seconds", 3, 1, ""), 2: ("nanos", 5, 1, "")},
    "foxglove.Vector3": {1: ("x", 1, 1, ""), 2: ("y", 1, 1, ""), 3: ("z", 1, 1, "")},
    "foxglove.Quaternion": {
        1: ("x", 1, 1, ""),
        2: ("y", 1, 1, ""),
        3: ("z", 1, 1, ""),
        4: ("w", 1, 1, ""),
    },
}  # (name, descriptor type: 11 message, 9 string, 3 int64, 5 int32, 1 double; label: 1, 3)


def has_foxglove_layout(schema: Any) -> bool:
    """Whether the protobuf descriptors of ``schema`` (an MCAP Schema record of
    ``foxglove.FrameTransforms``) define its messages with Foxglove's fields: the same numbers,
    names, types and labels, no defaults."""
    descriptor_pb2 = importlib.import_module("google.protobuf.descriptor_pb2")
    try:
        files = descriptor_pb2.FileDescriptorSet.FromString(bytes(schema.data)).file
    except Exception:  # the descriptors are the file's, and may be anything
        return False
    found: dict[str, dict[int, tuple[str, int, int, str]]] = {}
    for proto in files:
        for message in proto.message_type:
            name = f"{proto.package}.{message.name}" if proto.package else message.name
            fields = {}
            for f in message.field:
                if f.HasField("default_value") or f.HasField("oneof_index"):
                    fields[f.number] = ("", 0, 0, "")
                else:
                    fields[f.number] = (f.name, f.type, f.label, f.type_name)
            found[name] = fields
    return all(found.get(name) == fields for name, fields in _FOXGLOVE.items())


# --- one message, field by field ---------------------------------------------------------------


@dataclass(frozen=True)
class _Layout:
    """Where the values of a message lie, and the bits every message of its layout shares.

    The shared bits are compared 8 bytes at a time: ``words`` are offsets into the message,
    ``mask`` the bits of each 8-byte word (read little-endian) that are fixed, ``fixed`` their
    values. The stamps are varints of at most 5 bytes at ``seconds`` and ``nanos`` (offsets,
    with their lengths in bytes; length 0: absent, value 0).
    """

    size: int  # the message's length in bytes
    words: NDArray[np.intp]
    mask: NDArray[np.uint64]
    fixed: NDArray[np.uint64]
    parents: NDArray[np.int64]  # frame codes, one per transform
    children: NDArray[np.int64]
    doubles: NDArray[np.intp]  # offset of each present double
    slots: NDArray[np.intp]  # where it goes in the (transforms × 7) values
    seconds: NDArray[np.intp]
    seconds_length: NDArray[np.int64]
    nanos: NDArray[np.intp]
    nanos_length: NDArray[np.int64]

    @property
    def transforms(self) -> int:
        return len(self.parents)


def _varint(data: bytes, pos: int, end: int) -> tuple[int, int] | None:
    """The varint at ``pos`` and the offset after it, or None (cut by ``end``, over 10 bytes)."""
    value = shift = 0
    for i in range(pos, min(end, pos + 10)):
        byte = data[i]
        value |= (byte & 0x7F) << shift
        if byte < 0x80:
            return value, i + 1
        shift += 7
    return None


class _NoLayoutError(Exception):
    """The message holds something the layout parser does not read."""


def _layout(data: bytes, code: Callable[[str], int]) -> _Layout:
    """The layout of the FrameTransforms message ``data``; _NoLayoutError if it has other fields
    than Foxglove's, one twice, or values the fast path does not read."""
    size = len(data)
    mask = np.full(size, 0xFF, dtype=np.uint8)
    parents: list[int] = []
    children: list[int] = []
    doubles: list[int] = []
    slots: list[int] = []
    seconds: list[tuple[int, int]] = []
    nanos: list[tuple[int, int]] = []
    for _, start, end in _fields(data, 0, size, {1: 2}, repeated=True):
        found = {f: (s, e) for f, s, e in _fields(data, start, end, dict.fromkeys(range(1, 6), 2))}
        names = []
        for f in (2, 3):
            s, e = found.get(f, (0, 0))
            try:
                name = data[s:e].decode("utf-8")
            except UnicodeDecodeError:
                raise _NoLayoutError from None
            if not name:
                raise _NoLayoutError  # the slow path says what is wrong
            names.append(code(name))
        parents.append(names[0])
        children.append(names[1])
        stamp = {1: (0, 0), 2: (0, 0)}
        if 1 in found:
            for f, s, e in _fields(data, *found[1], {1: 0, 2: 0}):
                if e - s > 5:  # a negative time, or one after 2262 (slow path), or overlong
                    raise _NoLayoutError
                mask[s:e] = 0x80  # only the continuation bits are fixed
                stamp[f] = (s, e - s)
        seconds.append(stamp[1])
        nanos.append(stamp[2])
        base = 7 * (len(parents) - 1)
        for f, first, count in ((4, 0, 3), (5, 3, 4)):
            if f not in found:
                continue
            for axis, s, e in _fields(data, *found[f], dict.fromkeys(range(1, count + 1), 1)):
                mask[s:e] = 0
                doubles.append(s)
                slots.append(base + first + axis - 1)
    words = np.arange(0, size, 8)
    padded = np.zeros(len(words) * 8, dtype=np.uint8)
    padded[:size] = mask
    word_mask = padded.view("<u8").copy()
    padded[:size] = np.frombuffer(data, dtype=np.uint8)
    word_fixed = padded.view("<u8") & word_mask
    kept = word_mask != 0
    return _Layout(
        size,
        words[kept],
        word_mask[kept],
        word_fixed[kept],
        np.array(parents, dtype=np.int64),
        np.array(children, dtype=np.int64),
        np.array(doubles, dtype=np.intp),
        np.array(slots, dtype=np.intp),
        np.array([at for at, _ in seconds], dtype=np.intp),
        np.array([n for _, n in seconds], dtype=np.int64),
        np.array([at for at, _ in nanos], dtype=np.intp),
        np.array([n for _, n in nanos], dtype=np.int64),
    )


def _fields(
    data: bytes, pos: int, end: int, wire: dict[int, int], repeated: bool = False
) -> Iterable[tuple[int, int, int]]:
    """``(field, value start, value end)`` of each field in ``data[pos:end]``; ``wire`` gives
    the wire type of each field allowed (0 varint, 1 fixed 64 bits, 2 length-delimited).
    _NoLayoutError for another field, a wrong wire type, a value cut short, or (unless
    ``repeated``) a field twice: protobuf would merge or replace it."""
    seen = set()
    while pos < end:
        tag = _varint(data, pos, end)
        if tag is None:
            raise _NoLayoutError
        key, pos = tag
        field, kind = key >> 3, key & 7
        if wire.get(field) != kind or (field in seen and not repeated):
            raise _NoLayoutError
        seen.add(field)
        if kind == 0:
            value = _varint(data, pos, end)
            if value is None:
                raise _NoLayoutError
            start, pos = pos, value[1]
        elif kind == 1:
            start, pos = pos, pos + 8
        else:
            length = _varint(data, pos, end)
            if length is None:
                raise _NoLayoutError
            start, pos = length[1], length[1] + length[0]
        if pos > end:
            raise _NoLayoutError
        yield field, start, pos


# --- many messages at once ---------------------------------------------------------------------


class FrameTransformsDecoder:
    """Decodes batches of ``foxglove.FrameTransforms`` messages of one topic (code ``topic``)
    into ``columns``; ``one`` decodes a single message with the protobuf library (its transforms
    as rows), for the messages no layout fits. Layouts are kept from batch to batch."""

    def __init__(
        self,
        topic: int,
        columns: TransformColumns,
        one: Callable[[bytes, int], list[Row]],
    ) -> None:
        self.topic = topic
        self.columns = columns
        self.one = one
        self.layouts: dict[int, list[_Layout]] = {}  # by message size
        self.count = 0

    def __call__(self, batch: Messages) -> None:
        n = len(batch)
        if not n:
            return
        buffer = _Words(batch.data)
        starts = batch.start
        sizes = batch.end - starts
        slow = np.zeros(n, dtype=bool)
        groups: list[tuple[_Layout, NDArray[np.intp]]] = []
        for size in np.unique(sizes).tolist():
            todo = np.flatnonzero(sizes == size)
            for layout in self.layouts.get(size, []):
                if not len(todo):
                    break
                fits = self._fits(buffer, starts[todo], layout)
                if fits.any():
                    groups.append((layout, todo[fits]))
                    todo = todo[~fits]
            while len(todo):
                first = int(todo[0])
                new = self._new_layout(batch, first)
                if new is None:
                    slow[first] = True
                    todo = todo[1:]
                    continue
                fits = self._fits(buffer, starts[todo], new)
                fits[0] = True
                groups.append((new, todo[fits]))
                todo = todo[~fits]
        blocks = []
        for layout, rows in groups:
            decoded = self._values(buffer, starts[rows], batch.log_time[rows], layout)
            ok = decoded[0]
            slow[rows[~ok]] = True
            blocks.append((layout, rows[ok], *(column[ok] for column in decoded[1:])))
        self._emit(batch, slow, blocks)

    def _new_layout(self, batch: Messages, i: int) -> _Layout | None:
        if self.count >= _MAX_LAYOUTS:
            return None
        data = batch.data[int(batch.start[i]) : int(batch.end[i])]
        try:
            layout = _layout(data, self.columns.frame_code)
        except _NoLayoutError:
            return None
        self.count += 1
        self.layouts.setdefault(layout.size, []).append(layout)
        return layout

    @staticmethod
    def _fits(buffer: _Words, starts: NDArray[np.int64], layout: _Layout) -> Any:
        """Which of the messages at ``starts`` (all of the layout's size) fit ``layout``."""
        out = np.empty(len(starts), dtype=bool)
        for i in range(0, len(starts), _BLOCK):
            part = starts[i : i + _BLOCK]
            got = buffer.u64[part[:, None] + layout.words[None, :]]
            out[i : i + _BLOCK] = ((got & layout.mask) == layout.fixed).all(axis=1)
        return out

    @staticmethod
    def _values(
        buffer: _Words,
        starts: NDArray[np.int64],
        log_times: NDArray[np.int64],
        layout: _Layout,
    ) -> tuple[Any, Any, Any]:
        """``(ok, t_ns, values)`` of the messages at ``starts``: per message whether its stamps
        are in range, the (k, transforms) times and the (k, transforms, 7) poses."""
        k, count = len(starts), layout.transforms
        values = np.zeros((k, count * 7))
        if len(layout.doubles):
            values[:, layout.slots] = buffer.f64[starts[:, None] + layout.doubles[None, :]]
        at = starts[:, None]
        seconds = _varints(buffer.u64[at + layout.seconds[None, :]], layout.seconds_length)
        nanos = _varints(buffer.u64[at + layout.nanos[None, :]], layout.nanos_length)
        nanos &= 0xFFFFFFFF
        nanos = np.where(nanos >= 2**31, nanos - 2**32, nanos)  # int32, as protobuf reads it
        good = (nanos >= 0) & (nanos < _NS) & (seconds <= _MAX_SECONDS)
        t_ns = np.where(good, seconds, 0) * _NS + np.where(good, nanos, 0)
        t_ns = np.where(t_ns == 0, log_times[:, None], t_ns)
        return good.all(axis=1), t_ns, values.reshape(k, count, 7)

    def _emit(self, batch: Messages, slow: Any, blocks: list[tuple[Any, ...]]) -> None:
        """Append every message's rows in message order: those of the layouts' blocks and,
        decoded one by one, the slow ones."""
        columns = self.columns
        counts = np.zeros(len(batch), dtype=np.int64)
        for layout, rows, _, _ in blocks:
            counts[rows] = layout.transforms
        slow_rows: dict[int, list[Row]] = {}
        data = batch.data
        for i in np.flatnonzero(slow).tolist():
            start, end = int(batch.start[i]), int(batch.end[i])
            try:
                slow_rows[i] = self.one(data[start:end], int(batch.log_time[i]))
            except (IngestError, AttributeError, TypeError) as exc:
                raise MessageError(i, exc) from None
            counts[i] = len(slow_rows[i])
        total = int(counts.sum())
        first = np.cumsum(counts) - counts
        t_ns = np.empty(total, dtype=np.int64)
        parent = np.empty(total, dtype=np.int64)
        child = np.empty(total, dtype=np.int64)
        values = np.empty((total, 7))
        for layout, rows, times, poses in blocks:
            at = (first[rows][:, None] + np.arange(layout.transforms)).ravel()
            t_ns[at] = times.ravel()
            parent[at] = np.tile(layout.parents, len(rows))
            child[at] = np.tile(layout.children, len(rows))
            values[at] = poses.reshape(-1, 7)
        code = columns.frame_code
        for i, found in slow_rows.items():
            for j, (t, p, c, pose) in enumerate(found):
                row = int(first[i]) + j
                t_ns[row], parent[row], child[row] = t, code(p), code(c)
                values[row] = pose
        columns.add_block(self.topic, t_ns, parent, child, values)


class _Words:
    """A message buffer read at any byte offset as 8-byte words: little-endian unsigned
    integers (``u64``) and doubles (``f64``); padded, so that a word may start in the last
    7 bytes."""

    def __init__(self, data: bytes) -> None:
        padded = data + bytes(8)
        count = len(data) + 1
        self.u64: NDArray[np.uint64] = np.ndarray((count,), "<u8", padded, 0, (1,))
        self.f64: NDArray[np.float64] = np.ndarray((count,), "<f8", padded, 0, (1,))


def _varints(words: NDArray[np.uint64], lengths: NDArray[np.int64]) -> NDArray[np.int64]:
    """The varints at the start of each word, of ``lengths`` bytes (at most 5; 0: value 0)
    per column."""
    value = np.zeros(words.shape, dtype=np.int64)
    for b in range(int(lengths.max(initial=0))):
        part = ((words >> np.uint64(8 * b)) & np.uint64(0x7F)).astype(np.int64) << (7 * b)
        value |= np.where(lengths > b, part, 0)
    return value
