"""The transform tree of a log: parent→child transforms over time in, world-frame poses out.

Every pose message a reader accepts is a set of transforms, each the pose of a *child* frame in
a *parent* frame at a time. :class:`TransformColumns` collects them as they are decoded; after
they are checked (:mod:`dominfer.ingest.pose_checks`), :func:`resolve_world` chains them up to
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

from dominfer.logic.geometry import FloatArray, quaternion_multiply

ALWAYS = int(np.iinfo(np.int64).min)
"""The time of a static transform's only sample: it holds from the beginning of time."""

Pose7 = tuple[float, float, float, float, float, float, float]
"""A pose as decoded: position x, y, z then quaternion x, y, z, w."""
IntArray = NDArray[np.int64]


# --- collecting --------------------------------------------------------------------------------


class TransformColumns:
    """Transforms as decoded, one row each, kept as columns of plain lists until :meth:`arrays`.

    Decoders append to the lists directly (``topic`` code, ``t_ns``, ``parents``, ``children``
    and 7 ``values`` per row: x, y, z, qx, qy, qz, qw) or through :meth:`add`; rows keep the
    order they were read in. Frame names are coded when the columns become arrays.
    """

    def __init__(self) -> None:
        self.topic_names: list[str] = []
        self._topic_codes: dict[str, int] = {}
        self.topic: list[int] = []
        self.t_ns: list[int] = []
        self.parents: list[str] = []
        self.children: list[str] = []
        self.values: list[float] = []

    def __len__(self) -> int:
        return len(self.t_ns)

    def topic_code(self, topic: str) -> int:
        """The code of ``topic``, assigned on first use."""
        code = self._topic_codes.get(topic)
        if code is None:
            code = self._topic_codes[topic] = len(self.topic_names)
            self.topic_names.append(topic)
        return code

    def add(self, topic: int, t_ns: int, parent: str, child: str, pose: Pose7) -> None:
        """One transform: ``child``'s pose (x, y, z, qx, qy, qz, qw) in ``parent`` at ``t_ns``."""
        self.topic.append(topic)
        self.t_ns.append(t_ns)
        self.parents.append(parent)
        self.children.append(child)
        self.values.extend(pose)

    def arrays(self) -> RawTransforms:
        """The rows as numpy columns, frames coded in the order they first appear."""
        n = len(self.t_ns)
        codes: dict[str, int] = {}
        parent = np.fromiter((codes.setdefault(f, len(codes)) for f in self.parents), np.int64, n)
        child = np.fromiter((codes.setdefault(f, len(codes)) for f in self.children), np.int64, n)
        values = np.asarray(self.values, dtype=np.float64).reshape(n, 7)
        return RawTransforms(
            topic=np.asarray(self.topic, dtype=np.int64),
            t_ns=np.asarray(self.t_ns, dtype=np.int64),
            parent=parent,
            child=child,
            values=values,
            frame_names=tuple(codes),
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
class Trajectory:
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

    trajectories: dict[str, Trajectory]  # every frame that connects, without the world itself
    unconnected: dict[str, str]  # frame → a frame its chain ends at, short of the world
    orphaned: tuple[Orphaned, ...] = field(default=())


_IN_PROGRESS = Trajectory(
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
    memo: dict[str, Trajectory | None] = {}
    orphaned: list[Orphaned] = []

    def resolve(frame: str) -> Trajectory | None:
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

    trajectories: dict[str, Trajectory] = {}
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
    resolve: Callable[[str], Trajectory | None],
    orphaned: list[Orphaned],
) -> Trajectory | None:
    """``frame``'s samples composed with the world poses of their parents."""
    static = len(own.t_ns) == 1 and int(own.t_ns[0]) == ALWAYS
    if static:
        parent = own.parents[int(own.parent[0])]
        if parent == world:
            return Trajectory(own.t_ns, own.position, own.quaternion)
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
        return Trajectory(above.t_ns, position, quaternion)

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
    return Trajectory(own.t_ns[keep], position[keep], quaternion[keep])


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
