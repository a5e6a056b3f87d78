"""The transform tree of a log: parent→child transforms over time in, world-frame poses out.

Every pose message a reader accepts is a set of transforms, each the pose of a *child* frame in
a *parent* frame at a time. :class:`TransformColumns` collects them as they are decoded; after
they are checked (:mod:`dominfer.ingest.read.pose_checks`), :func:`resolve_world` chains them up to
the world frame: a frame seen relative to a camera, whose own pose is known in the world, ends up
in the world frame, composed with the latest camera pose at or before each of its samples.
Static transforms (``/tf_static``) hold for all time.

Quaternions are ``(x, y, z, w)``; arrays of poses are ``position (n, 3)`` and ``quaternion (n, 4)``.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from dominfer.errors import IngestError
from dominfer.ingest.read.mcap_records import MAX_TIME_NS, Messages
from dominfer.logic.geometry import FloatArray, quaternion_multiply

ALWAYS = int(np.iinfo(np.int64).min)
"""The time of a static transform's only sample: it holds from the beginning of time."""

Pose7 = tuple[float, float, float, float, float, float, float]
"""A pose as decoded: position x, y, z then quaternion x, y, z, w."""
IntArray = NDArray[np.int64]


# --- collecting --------------------------------------------------------------------------------


_NS = 1_000_000_000


def stamp_ns(seconds: int, nanos: int, log_time: int) -> int:
    """A message's own time, ``seconds`` and ``nanos``, in ns; its ``log_time`` when that is zero.

    IngestError when ``nanos`` is outside ``[0, 1e9)`` or the time outside ``[0, 2^63)`` ns
    (from 1970 to 2262: the times an int64 column holds).
    """
    if not 0 <= nanos < _NS:
        raise IngestError(f"the timestamp's nanoseconds must lie in [0, 1e9), got {nanos}")
    t = seconds * _NS + nanos
    if t == 0:
        return log_time
    if not 0 < t <= MAX_TIME_NS:
        raise IngestError(
            f"timestamp {seconds} s {nanos} ns is outside the times dominfer holds, from 1970 "
            "to 2262 (0 to 2^63 ns); the recorder's clock, or the message, is wrong"
        )
    return t


def nth_name(names: str | tuple[str, ...], i: int) -> str:
    """The object name of the i-th pose of a message holding several (a Foxglove PosesInFrame,
    a ROS PoseArray): ``names[i]``, or ``name_i`` when one name is given."""
    if isinstance(names, str):
        return f"{names}_{i}"
    if i >= len(names):
        raise IngestError(
            f"the message holds more than the {len(names)} poses named for this topic "
            f"({', '.join(names)}); name them all with --frame-name TOPIC=A,B,… (in Python: "
            "ReaderConfig.frame_names)"
        )
    return names[i]


class MessageError(Exception):
    """Message ``index`` of a batch did not decode: ``error`` says why (an IngestError, or the
    AttributeError or TypeError of a protobuf schema without the fields a decoder reads)."""

    def __init__(self, index: int, error: Exception) -> None:
        super().__init__(str(error))
        self.index = index
        self.error = error


Decoder = Callable[[bytes, int], None]
"""Decodes one message (its bytes and log time) and appends its transforms."""
BatchDecoder = Callable[[Messages], None]
"""Decodes messages read together and appends their transforms, in order; MessageError names
the first that does not decode."""


def each(decode: Decoder) -> BatchDecoder:
    """A batch decoder that decodes the messages one by one with ``decode``."""

    def decode_all(batch: Messages) -> None:
        data = batch.data
        rows = zip(batch.start.tolist(), batch.end.tolist(), batch.log_time.tolist(), strict=True)
        for i, (start, end, log_time) in enumerate(rows):
            try:
                decode(data[start:end], log_time)
            except (IngestError, AttributeError, TypeError) as exc:
                raise MessageError(i, exc) from None

    return decode_all


class TransformColumns:
    """Transforms as decoded, one row each, in the order they were read, until :meth:`arrays`.

    A decoder of single messages appends rows to the plain lists (``topic`` code, ``t_ns``,
    ``parents`` and ``children`` frame codes, 7 ``values`` per row: x, y, z, qx, qy, qz, qw)
    directly or through :meth:`add`; a decoder of many messages adds numpy blocks with
    :meth:`add_block`. Topics and frames are coded by :meth:`topic_code` and
    :meth:`frame_code` in the order they are first seen.
    """

    def __init__(self) -> None:
        self.topic_names: list[str] = []
        self._topic_codes: dict[str, int] = {}
        self.frame_names: list[str] = []
        self._frame_codes: dict[str, int] = {}
        self.topic: list[int] = []
        self.t_ns: list[int] = []
        self.parents: list[int] = []
        self.children: list[int] = []
        self.values: list[float] = []
        self._blocks: list[tuple[IntArray, IntArray, IntArray, IntArray, FloatArray]] = []
        self._in_blocks = 0

    def __len__(self) -> int:
        return self._in_blocks + len(self.t_ns)

    def topic_code(self, topic: str) -> int:
        """The code of ``topic``, assigned on first use."""
        code = self._topic_codes.get(topic)
        if code is None:
            code = self._topic_codes[topic] = len(self.topic_names)
            self.topic_names.append(topic)
        return code

    def frame_code(self, frame: str) -> int:
        """The code of frame ``frame``, assigned on first use."""
        code = self._frame_codes.get(frame)
        if code is None:
            code = self._frame_codes[frame] = len(self.frame_names)
            self.frame_names.append(frame)
        return code

    def add(self, topic: int, t_ns: int, parent: str, child: str, pose: Pose7) -> None:
        """One transform: ``child``'s pose (x, y, z, qx, qy, qz, qw) in ``parent`` at ``t_ns``."""
        self.topic.append(topic)
        self.t_ns.append(t_ns)
        self.parents.append(self.frame_code(parent))
        self.children.append(self.frame_code(child))
        self.values.extend(pose)

    def add_block(
        self, topic: int, t_ns: IntArray, parent: IntArray, child: IntArray, values: FloatArray
    ) -> None:
        """Rows after those added so far: ``child[i]`` in ``parent[i]`` (frame codes) at
        ``t_ns[i]`` with pose ``values[i]`` (7 numbers), all on ``topic``."""
        self._flush()
        n = len(t_ns)
        self._blocks.append((np.full(n, topic, dtype=np.int64), t_ns, parent, child, values))
        self._in_blocks += n

    def _flush(self) -> None:
        """The rows in the lists as a block (the lists are emptied in place: decoders hold their
        bound methods)."""
        n = len(self.t_ns)
        if not n:
            return
        self._blocks.append(
            (
                np.asarray(self.topic, dtype=np.int64),
                np.asarray(self.t_ns, dtype=np.int64),
                np.asarray(self.parents, dtype=np.int64),
                np.asarray(self.children, dtype=np.int64),
                np.asarray(self.values, dtype=np.float64).reshape(n, 7),
            )
        )
        self._in_blocks += n
        for column in (self.topic, self.t_ns, self.parents, self.children, self.values):
            column.clear()

    def arrays(self) -> RawTransforms:
        """The rows as numpy columns, frames coded in the order they first appear among the
        parents, then among the children."""
        self._flush()
        blocks = self._blocks
        if not blocks:
            empty = np.zeros(0, np.int64)
            blocks = [(empty, empty, empty, empty, np.zeros((0, 7)))]
        topic, t_ns, parent, child, values = (
            np.concatenate([b[k] for b in blocks]) for k in range(5)
        )
        self._blocks = [(topic, t_ns, parent, child, values)]
        codes, first = np.unique(np.concatenate([parent, child]), return_index=True)
        order = codes[np.argsort(first, kind="stable")]
        recode = np.zeros(len(self.frame_names), dtype=np.int64)
        recode[order] = np.arange(len(order))
        return RawTransforms(
            topic=topic,
            t_ns=t_ns,
            parent=recode[parent],
            child=recode[child],
            values=values.reshape(-1, 7),
            frame_names=tuple(self.frame_names[c] for c in order.tolist()),
            topic_names=tuple(self.topic_names),
        )


@dataclass(frozen=True)
class RawTransforms:
    """Transforms as numpy columns: row ``i`` is ``child[i]`` in ``parent[i]`` at ``t_ns[i]``.

    ``topic``, ``parent`` and ``child`` are codes into ``topic_names`` and ``frame_names``;
    ``values`` is ``(n, 7)``: position xyz, quaternion xyzw.
    """

    topic: IntArray
    t_ns: IntArray
    parent: IntArray
    child: IntArray
    values: FloatArray
    frame_names: tuple[str, ...]
    topic_names: tuple[str, ...]

    def __len__(self) -> int:
        return len(self.t_ns)

    def take(self, rows: NDArray[np.intp] | NDArray[np.bool_]) -> RawTransforms:
        """The rows selected by an index or mask array, names unchanged."""
        return RawTransforms(
            self.topic[rows],
            self.t_ns[rows],
            self.parent[rows],
            self.child[rows],
            self.values[rows],
            self.frame_names,
            self.topic_names,
        )


# --- quaternion algebra (products: dominfer.logic.geometry) -------------------------------------


def rotate(q: FloatArray, v: FloatArray) -> FloatArray:
    """The vectors ``v (n, 3)`` rotated by the unit quaternions ``q (n, 4)``."""
    u = q[:, :3]
    t = 2.0 * np.cross(u, v)
    return v + q[:, 3:4] * t + np.cross(u, t)


def compose(
    p1: FloatArray, q1: FloatArray, p2: FloatArray, q2: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """Pose 2 (given in frame 1) expressed in the frame pose 1 is given in: ``T1 · T2``."""
    q = quaternion_multiply(q1, q2)
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    return p1 + rotate(q1, p2), q


# --- the tree ----------------------------------------------------------------------------------


@dataclass(frozen=True)
class PoseTrack:
    """Poses of one frame: at ``t_ns[i]`` (sorted) it is at ``position[i]``, ``quaternion[i]``.

    A frame whose chain to its parent is static throughout has one sample at :data:`ALWAYS`.
    """

    t_ns: IntArray
    position: FloatArray
    quaternion: FloatArray

    def __len__(self) -> int:
        return len(self.t_ns)

    @property
    def static(self) -> bool:
        """True for a pose that holds for all time."""
        return len(self.t_ns) == 1 and int(self.t_ns[0]) == ALWAYS


@dataclass(frozen=True)
class FrameSamples:
    """The transforms of one child frame, sorted by time, without two at the same time.

    At ``t_ns[i]`` the frame is at ``position[i]``, ``quaternion[i]`` in ``parents[parent[i]]``.
    A static frame has one sample at :data:`ALWAYS`.
    """

    t_ns: IntArray
    parent: IntArray
    parents: tuple[str, ...]
    position: FloatArray
    quaternion: FloatArray


@dataclass(frozen=True)
class Orphaned:
    """Samples of a frame that were dropped because their parent has no pose at that time."""

    frame: str
    parent: str
    count: int
    first_t_ns: int
    reason: str  # what is wrong with the parent: "has no pose yet", "does not connect …"
    connected: bool  # whether the parent connects to the world (just not at these times)


@dataclass(frozen=True)
class ResolvedTree:
    """World-frame trajectories, and what could not be placed in the world frame."""

    trajectories: dict[str, PoseTrack]  # every frame that connects, without the world itself
    unconnected: dict[str, str]  # frame → a frame its chain ends at, short of the world
    orphaned: tuple[Orphaned, ...] = field(default=())


_IN_PROGRESS = PoseTrack(
    np.zeros(0, np.int64), np.zeros((0, 3)), np.zeros((0, 4))
)  # marks a frame being resolved, to find cycles


def resolve_world(samples: Mapping[str, FrameSamples], world: str) -> ResolvedTree:
    """Every frame of ``samples`` in frame ``world``, as far as its chain of parents reaches it.

    A sample is composed with the latest pose of its parent at or before its time; samples
    before the parent's first pose are dropped and reported in ``orphaned``. A static frame is
    posed at every sample time of its parent (once, at :data:`ALWAYS`, if the parent is static
    or the world). Frames whose chain never reaches ``world`` (or goes round a cycle) are listed
    in ``unconnected`` with the frame their chain ends at.
    """
    memo: dict[str, PoseTrack | None] = {}
    orphaned: list[Orphaned] = []

    def resolve(frame: str) -> PoseTrack | None:
        if frame in memo:
            found = memo[frame]
            return None if found is _IN_PROGRESS else found
        own = samples.get(frame)
        if own is None:  # a root that is not the world
            memo[frame] = None
            return None
        memo[frame] = _IN_PROGRESS
        memo[frame] = result = _resolve_samples(frame, own, world, resolve, orphaned)
        return result

    trajectories: dict[str, PoseTrack] = {}
    for frame in samples:
        if frame == world:
            continue
        found = resolve(frame)
        if found is not None and len(found):
            trajectories[frame] = found
    # a frame lost whole through parents that never connect is reported as unconnected instead
    kept = tuple(o for o in orphaned if o.frame in trajectories or o.connected)
    unconnected = {}
    for frame in samples:
        if frame != world and frame not in trajectories:
            root = _root(frame, samples, world)
            if root != world:  # else its samples were all orphaned, and are reported so
                unconnected[frame] = root
    return ResolvedTree(trajectories, unconnected, kept)


def _resolve_samples(
    frame: str,
    own: FrameSamples,
    world: str,
    resolve: Callable[[str], PoseTrack | None],
    orphaned: list[Orphaned],
) -> PoseTrack | None:
    """``frame``'s samples composed with the world poses of their parents."""
    static = len(own.t_ns) == 1 and int(own.t_ns[0]) == ALWAYS
    if static:
        parent = own.parents[int(own.parent[0])]
        if parent == world:
            return PoseTrack(own.t_ns, own.position, own.quaternion)
        above = resolve(parent)
        if above is None:
            return None
        n = len(above)
        position, quaternion = compose(
            above.position,
            above.quaternion,
            np.repeat(own.position, n, axis=0),
            np.repeat(own.quaternion, n, axis=0),
        )
        return PoseTrack(above.t_ns, position, quaternion)

    if own.parents == (world,):  # given in the world frame: nothing to compose
        return PoseTrack(own.t_ns, own.position, own.quaternion)
    n = len(own.t_ns)
    keep = np.zeros(n, dtype=bool)
    position = np.empty((n, 3))
    quaternion = np.empty((n, 4))
    for code, parent in enumerate(own.parents):
        rows = np.flatnonzero(own.parent == code)
        if parent == world:
            keep[rows] = True
            position[rows] = own.position[rows]
            quaternion[rows] = own.quaternion[rows]
            continue
        above = resolve(parent)
        if above is None:
            reason = f"does not connect to the world frame {world!r}"
            first = int(own.t_ns[rows[0]])
            orphaned.append(Orphaned(frame, parent, len(rows), first, reason, connected=False))
            continue
        index = np.searchsorted(above.t_ns, own.t_ns[rows], side="right") - 1
        early = index < 0
        if early.any():
            first = int(own.t_ns[rows[early][0]])
            reason = "has no pose yet"
            orphaned.append(
                Orphaned(frame, parent, int(early.sum()), first, reason, connected=True)
            )
        rows, index = rows[~early], index[~early]
        keep[rows] = True
        position[rows], quaternion[rows] = compose(
            above.position[index],
            above.quaternion[index],
            own.position[rows],
            own.quaternion[rows],
        )
    if not keep.any():
        return None
    return PoseTrack(own.t_ns[keep], position[keep], quaternion[keep])


def _root(frame: str, samples: Mapping[str, FrameSamples], world: str) -> str:
    """``world`` if some chain of parents leads from ``frame`` to it, else a frame it ends at."""
    seen = {frame}
    todo = [frame]
    end = frame
    while todo:
        current = todo.pop()
        own = samples.get(current)
        if own is None:
            end = current
            continue
        for code in np.unique(own.parent):
            parent = own.parents[int(code)]
            if parent == world:
                return world
            if parent not in seen:
                seen.add(parent)
                todo.append(parent)
    return end
