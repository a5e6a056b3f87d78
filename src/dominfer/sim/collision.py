"""Collision checking of Panda configurations against obstacles, itself and a held object.

A :class:`CollisionChecker` answers "is configuration ``q`` in collision?" by teleporting the arm
to ``q`` and asking PyBullet for closest points between the bodies involved; physics is never
stepped. Link and body bounding boxes are compared first, so only the pairs that might touch cost
a distance query.
"""

from __future__ import annotations

import itertools
import math
from collections import deque
from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass

import numpy as np
import pybullet as p
from numpy.typing import ArrayLike

from dominfer.errors import SimError
from dominfer.logic.geometry import FloatArray
from dominfer.sim.ik import PandaArm

DEFAULT_RESOLUTION = 0.05  # radians: the largest joint change between two checked configurations
_SELF_DISTANCE = 0.0  # robot links (and the held object) collide with each other only on contact


@dataclass(frozen=True)
class Attachment:
    """A body held rigidly by the gripper: its pose in the TCP frame, kept while the arm moves."""

    # The held body's id, and the pose of its base (as getBasePositionAndOrientation reports it)
    # in the TCP frame: metres, and an xyzw quaternion.
    body: int
    position: tuple[float, float, float]
    quaternion: tuple[float, float, float, float]

    def __post_init__(self) -> None:
        norm = math.sqrt(sum(c * c for c in self.quaternion))
        if len(self.position) != 3 or len(self.quaternion) != 4 or abs(norm - 1.0) > 1e-3:
            raise SimError(
                f"attachment of body {self.body}: position must be 3 numbers and quaternion a "
                f"unit xyzw quaternion, got {self.position} and {self.quaternion}"
            )

    @classmethod
    def grasped(cls, arm: PandaArm, body: int) -> Attachment:
        """The attachment that keeps ``body`` where it is now relative to the arm's TCP."""
        tcp_pos, tcp_quat = arm.tcp_pose()
        body_pos, body_quat = p.getBasePositionAndOrientation(body, physicsClientId=arm.client)
        inv_pos, inv_quat = p.invertTransform(tcp_pos.tolist(), tcp_quat.tolist())
        pos, quat = p.multiplyTransforms(inv_pos, inv_quat, body_pos, body_quat)
        return cls(
            body,
            (float(pos[0]), float(pos[1]), float(pos[2])),
            (float(quat[0]), float(quat[1]), float(quat[2]), float(quat[3])),
        )

    def body_pose(
        self, tcp_position: ArrayLike, tcp_quaternion: ArrayLike
    ) -> tuple[tuple[float, ...], tuple[float, ...]]:
        """The held body's world pose when the TCP is at the given pose."""
        pos, quat = p.multiplyTransforms(
            np.asarray(tcp_position).tolist(),
            np.asarray(tcp_quaternion).tolist(),
            self.position,
            self.quaternion,
        )
        return tuple(pos), tuple(quat)


class CollisionChecker:
    """Collision checks of Panda configurations: obstacles, self-collision and a held body.

    ``obstacles`` are the ids of bodies the arm must stay ``margin`` metres away from; they are
    assumed not to move while a query runs, and the held body, if listed, is left out. The arm's
    fixed base link is not checked against obstacles (whatever it touches, such as the table it
    stands on, it touches in every configuration). Self-collision ignores adjacent links, the two
    fingers, and link pairs that already touch in the home configuration. The held body is checked
    against the obstacles (with ``margin``) and against the arm's links other than the hand, the
    fingers and the links rigidly fixed to them.

    Checking a configuration leaves the arm (and the held body) there; wrap a series of checks in
    :meth:`preserving_state` to put them back afterwards.
    """

    def __init__(
        self,
        arm: PandaArm,
        obstacles: Iterable[int] = (),
        *,
        attached: Attachment | None = None,
        margin: float = 0.0,
    ) -> None:
        """Check ``arm`` against ``obstacles``, holding ``attached``, at distance ``margin``."""
        if not (margin >= 0.0 and math.isfinite(margin)):
            raise SimError(f"margin must be a finite distance >= 0 m, got {margin}")
        bodies = tuple(dict.fromkeys(int(b) for b in obstacles))
        if arm.body in bodies:
            raise SimError(f"the arm's own body {arm.body} cannot be one of its obstacles")
        if attached is not None and attached.body == arm.body:
            raise SimError("the arm cannot hold itself")
        known = {
            p.getBodyUniqueId(i, physicsClientId=arm.client)
            for i in range(p.getNumBodies(physicsClientId=arm.client))
        }
        unknown = [b for b in (*bodies, *([attached.body] if attached else [])) if b not in known]
        if unknown:
            raise SimError(f"bodies {unknown} are not in PyBullet client {arm.client}")
        self.arm = arm
        self.attached = attached
        self.obstacles: tuple[int, ...] = tuple(
            b for b in bodies if attached is None or b != attached.body
        )
        self.margin = float(margin)
        self.num_checks = 0  # configurations checked so far, for the planners' statistics
        client = arm.client

        self._links = tuple(
            link
            for link in range(-1, p.getNumJoints(arm.body, physicsClientId=client))
            if p.getCollisionShapeData(arm.body, link, physicsClientId=client)
        )
        parents = {
            j: p.getJointInfo(arm.body, j, physicsClientId=client)[16]
            for j in range(p.getNumJoints(arm.body, physicsClientId=client))
        }
        robot = [(arm.body, link) for link in self._links]
        obstacle_parts = [part for b in self.obstacles for part in _collision_parts(b, client)]
        held_parts = [] if attached is None else _collision_parts(attached.body, client)
        # The fixed base is left out against obstacles: what it touches, it touches everywhere.
        moving = [part for part in robot if part[1] != -1]
        # Links rigidly fixed to the TCP, plus the fingers, hold the attached body: never checked.
        holding = _rigid_group(arm, arm.tcp_link, parents) | set(arm.finger_joints)
        near_held = [part for part in robot if part[1] not in holding]
        self._self_pairs = self._self_collision_pairs(parents)
        # Every distance query a check may make, in the order they are made, with the distance
        # under which it is a collision: obstacles first, since they are hit most often.
        queries = [(a, b, margin) for a in moving for b in obstacle_parts]
        queries += [(a, b, margin) for a in held_parts for b in obstacle_parts]
        queries += [(a, b, _SELF_DISTANCE) for a in held_parts for b in near_held]
        queries += [((arm.body, a), (arm.body, b), _SELF_DISTANCE) for a, b in self._self_pairs]
        self._parts = list(dict.fromkeys([*robot, *obstacle_parts, *held_parts]))
        where = {part: i for i, part in enumerate(self._parts)}
        self._first = np.array([where[a] for a, _, _ in queries], dtype=np.intp)
        self._second = np.array([where[b] for _, b, _ in queries], dtype=np.intp)
        self._queries = [(*a, *b, d) for a, b, d in queries]
        # Boxes are compared with the largest query distance, so no candidate is missed.
        self._box_margin = max(margin, _SELF_DISTANCE)

    @property
    def self_pairs(self) -> tuple[tuple[int, int], ...]:
        """The pairs of robot links checked for self-collision."""
        return tuple(self._self_pairs)

    def in_collision(self, q: ArrayLike) -> bool:
        """Whether the arm at ``q`` (and the held body with it) collides with anything checked."""
        arm, client = self.arm, self.arm.client
        arm.set_configuration(q)
        self.num_checks += 1
        if self.attached is not None:
            pos, quat = self.attached.body_pose(*arm.tcp_pose())
            p.resetBasePositionAndOrientation(self.attached.body, pos, quat, physicsClientId=client)
        boxes = np.array(
            [p.getAABB(body, link, physicsClientId=client) for body, link in self._parts],
            dtype=np.float64,
        )
        lo, hi = boxes[:, 0] - self._box_margin, boxes[:, 1]
        a, b = self._first, self._second
        near = ((lo[a] <= hi[b]) & (lo[b] <= hi[a])).all(axis=1)
        for k in np.flatnonzero(near).tolist():
            body_a, link_a, body_b, link_b, distance = self._queries[k]
            if p.getClosestPoints(
                body_a,
                body_b,
                distance,
                linkIndexA=link_a,
                linkIndexB=link_b,
                physicsClientId=client,
            ):
                return True
        return False

    def segment_free(
        self,
        q1: ArrayLike,
        q2: ArrayLike,
        resolution: float = DEFAULT_RESOLUTION,
        *,
        check_start: bool = True,
    ) -> bool:
        """Whether every configuration of :func:`interpolate` (q1, q2, resolution) is free.

        ``check_start=False`` skips ``q1``, for callers that already know it is free. The end
        ``q2`` is checked first, then the points between by bisection, to fail early.
        """
        points = interpolate(q1, q2, resolution)
        n = len(points) - 1
        order = [n, *_bisection_order(n)]
        if check_start and n > 0:
            order.append(0)
        return not any(self.in_collision(points[k]) for k in order)

    @contextmanager
    def preserving_state(self) -> Iterator[None]:
        """Restore the arm, its fingers and the held body's pose on leaving the block."""
        client = self.arm.client
        held = None
        if self.attached is not None:
            held = p.getBasePositionAndOrientation(self.attached.body, physicsClientId=client)
        with self.arm.preserving_state():
            try:
                yield
            finally:
                if self.attached is not None and held is not None:
                    p.resetBasePositionAndOrientation(
                        self.attached.body, held[0], held[1], physicsClientId=client
                    )

    def _self_collision_pairs(self, parents: dict[int, int]) -> list[tuple[int, int]]:
        """The pairs of robot links to check for self-collision."""
        arm, client = self.arm, self.arm.client
        links = set(self._links)

        def collision_parent(link: int) -> int:
            # The nearest ancestor with collision geometry (link8 of the Panda has none).
            parent = parents.get(link, -1)
            while parent not in links and parent != -1:
                parent = parents.get(parent, -1)
            return parent

        fingers = set(arm.finger_joints)
        pairs: list[tuple[int, int]] = []
        with arm.preserving_state():
            arm.set_configuration(arm.home)
            for a, b in itertools.combinations(self._links, 2):
                if collision_parent(a) == b or collision_parent(b) == a or {a, b} == fingers:
                    continue
                if p.getClosestPoints(
                    arm.body,
                    arm.body,
                    _SELF_DISTANCE,
                    linkIndexA=a,
                    linkIndexB=b,
                    physicsClientId=client,
                ):
                    continue  # touching at home: part of the design, not a collision
                pairs.append((a, b))
        return pairs


def interpolate(q1: ArrayLike, q2: ArrayLike, resolution: float = DEFAULT_RESOLUTION) -> FloatArray:
    """Evenly spaced configurations from ``q1`` to ``q2``, both included, as an (n+1, 7) array.

    ``n`` is the fewest steps that keep every joint's change per step within ``resolution``.
    ``interpolate(q2, q1)`` is the same points in reverse, bit for bit, so a segment checked in
    one direction (planners check motions either way) is checked at the points it is run through.
    """
    if not (resolution > 0.0 and math.isfinite(resolution)):
        raise SimError(f"resolution must be a positive number of radians, got {resolution}")
    a = np.asarray(q1, dtype=np.float64)
    b = np.asarray(q2, dtype=np.float64)
    if a.shape != b.shape or a.ndim != 1:
        raise SimError(f"cannot interpolate between shapes {a.shape} and {b.shape}")
    n = max(1, math.ceil(float(np.max(np.abs(b - a), initial=0.0)) / resolution - 1e-9))
    k = np.arange(n + 1)
    # The first half is measured from q1, the second from q2, the middle is their mean: each
    # point is computed alike whichever end the segment starts from.
    from_b = 2 * k > n
    points: FloatArray = a + (k / n)[:, None] * (b - a)
    points[from_b] = b + ((n - k[from_b]) / n)[:, None] * (a - b)
    if n % 2 == 0:
        points[n // 2] = 0.5 * (a + b)
    return points


def _collision_parts(body: int, client: int) -> list[tuple[int, int]]:
    """The (body, link) pairs of a body that have collision geometry, base first."""
    links = range(-1, p.getNumJoints(body, physicsClientId=client))
    return [
        (body, link)
        for link in links
        if p.getCollisionShapeData(body, link, physicsClientId=client)
    ]


def _rigid_group(arm: PandaArm, link: int, parents: dict[int, int]) -> set[int]:
    """``link`` and every link joined to it through fixed joints only."""
    fixed = {
        j
        for j in parents
        if p.getJointInfo(arm.body, j, physicsClientId=arm.client)[2] == p.JOINT_FIXED
    }
    group = {link}
    changed = True
    while changed:
        changed = False
        for child, parent in parents.items():
            if child in fixed and (child in group) != (parent in group):
                group |= {child, parent}
                changed = True
    return group


def _bisection_order(n: int) -> list[int]:
    """The indices 1 … n-1, midpoints of ever smaller halves first."""
    order: list[int] = []
    queue = deque([(0, n)])
    while queue:
        lo, hi = queue.popleft()
        if hi - lo < 2:
            continue
        mid = (lo + hi) // 2
        order.append(mid)
        queue.extend(((lo, mid), (mid, hi)))
    return order
