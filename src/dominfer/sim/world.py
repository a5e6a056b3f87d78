"""A PyBullet world built from a sampled problem: a Franka Panda at a table with the task's objects.

The world runs in DIRECT mode (no display). It keeps what PyBullet does not: the objects'
continuous properties (temperature, dirt, ink, label), which object the gripper holds, and the
simulation clock in integer nanoseconds.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator, Mapping
from contextlib import contextmanager
from dataclasses import dataclass

import numpy as np
import pybullet as p

from dominfer.errors import SimError, UnknownNameError
from dominfer.logic.action import State
from dominfer.logic.geometry import ArrayPose
from dominfer.logic.object_models import (
    FLOOR_THICKNESS,
    PEG_HEIGHT,
    PEG_RADIUS,
    WALL_THICKNESS,
    Shape,
    model,
)
from dominfer.logic.scene import ObjectState, SceneArrays
from dominfer.logic.task_problem import GRIPPER_OPEN, ObjectSpec, TaskProblem
from dominfer.logic.vocabulary import Vocabulary, true_atoms
from dominfer.sim.collision import Attachment, CollisionChecker
from dominfer.sim.fidelity import Fidelity as Fidelity  # where the skills' users import it from
from dominfer.sim.ik import PandaArm

PHYSICS_HZ = 240


@dataclass(frozen=True)
class WorldState:
    """A snapshot of what skills change in a world (see :meth:`World.snapshot`)."""

    arm: np.ndarray
    gripper_width: float
    poses: Mapping[str, ArrayPose]
    held: str | None
    attachment: Attachment | None
    properties: Mapping[str, Mapping[str, float]]
    clock_ns: int

    def key(self, decimals: int = 5) -> tuple[object, ...]:
        """A hashable digest, equal for snapshots that agree to ``decimals`` places."""
        poses = tuple(
            (name, tuple(np.round(pos, decimals)), tuple(np.round(quat, decimals)))
            for name, (pos, quat) in sorted(self.poses.items())
        )
        props = tuple(
            (name, tuple(sorted((k, round(v, decimals)) for k, v in p.items())))
            for name, p in sorted(self.properties.items())
        )
        return (tuple(np.round(self.arm, 3)), round(self.gripper_width, 4), poses, self.held, props)


@dataclass
class SimObject:
    """An object of the world: its spec (name, type, size, colour) and PyBullet body."""

    spec: ObjectSpec
    body: int

    @property
    def name(self) -> str:
        return self.spec.name

    @property
    def fixture(self) -> bool:
        return self.spec.fixture


class World:
    """The simulated scene of one problem. Use as a context manager, or call :meth:`close`."""

    def __init__(self, problem: TaskProblem, fidelity: Fidelity = Fidelity.KINEMATIC) -> None:
        self.problem = problem
        self.fidelity = fidelity
        self.client = p.connect(p.DIRECT)
        if self.client < 0:
            raise SimError("could not start a PyBullet DIRECT client")
        try:
            p.setGravity(0, 0, -9.81, physicsClientId=self.client)
            p.setTimeStep(1.0 / PHYSICS_HZ, physicsClientId=self.client)
            self.arm = PandaArm.load(self.client)
            self.objects: dict[str, SimObject] = {}
            for spec in problem.objects:
                self.objects[spec.name] = SimObject(spec, _build_body(self.client, spec))
            self.properties: dict[str, dict[str, float]] = {
                o.name: dict(o.properties) for o in problem.objects if o.properties
            }
            self.held: str | None = None
            self.attachment: Attachment | None = None
            self.clock_ns = 0
        except BaseException:
            p.disconnect(self.client)
            raise

    # --- lifetime ----------------------------------------------------------------------------

    def close(self) -> None:
        """Disconnect the PyBullet client."""
        if p.isConnected(self.client):
            p.disconnect(self.client)

    def __enter__(self) -> World:
        return self

    def __exit__(self, *_: object) -> None:
        self.close()

    # --- objects -----------------------------------------------------------------------------

    def obj(self, name: str) -> SimObject:
        """The object called ``name``."""
        try:
            return self.objects[name]
        except KeyError:
            raise UnknownNameError("object", name, self.objects) from None

    def pose(self, name: str) -> ArrayPose:
        """The object's box centre and orientation (xyzw) in the world frame."""
        pos, quat = p.getBasePositionAndOrientation(
            self.obj(name).body, physicsClientId=self.client
        )
        return np.array(pos), np.array(quat)

    def set_pose(self, name: str, position: Iterable[float], quaternion: Iterable[float]) -> None:
        """Teleport an object, at rest."""
        body = self.obj(name).body
        p.resetBasePositionAndOrientation(
            body, list(position), list(quaternion), physicsClientId=self.client
        )
        p.resetBaseVelocity(body, [0, 0, 0], [0, 0, 0], physicsClientId=self.client)

    def bottom(self, name: str) -> float:
        """Height of the object's box bottom."""
        return float(self.pose(name)[0][2] - self.obj(name).spec.size[2] / 2)

    def top(self, name: str) -> float:
        """Height of the object's box top."""
        return float(self.pose(name)[0][2] + self.obj(name).spec.size[2] / 2)

    def movables(self) -> list[SimObject]:
        """Objects the robot can move."""
        return [o for o in self.objects.values() if not o.fixture]

    def of_type(self, type_name: str) -> list[SimObject]:
        """Objects of exactly ``type_name``."""
        return [o for o in self.objects.values() if o.spec.type == type_name]

    def set_property(self, name: str, key: str, value: float) -> None:
        """Set a continuous property of an object."""
        self.obj(name)
        self.properties.setdefault(name, {})[key] = float(value)

    def property(self, name: str, key: str) -> float | None:
        """A continuous property of an object, or None where it has none."""
        return self.properties.get(name, {}).get(key)

    # --- the arm -----------------------------------------------------------------------------

    def set_arm(self, q: np.ndarray) -> None:
        """Teleport the arm to ``q``, carrying the held object with the TCP."""
        self.arm.set_configuration(q)
        if self.attachment is not None and self.held is not None:
            pos, quat = self.attachment.body_pose(*self.arm.tcp_pose())
            self.set_pose(self.held, pos, quat)

    def grasp(self, name: str, width: float) -> None:
        """Close the fingers to ``width`` and attach ``name`` rigidly to the TCP."""
        self.arm.set_gripper(width)
        self.held = name
        self.attachment = Attachment.grasped(self.arm, self.obj(name).body)

    def release(self) -> None:
        """Open the gripper and let go of the held object."""
        self.arm.set_gripper(GRIPPER_OPEN)
        self.held = None
        self.attachment = None

    def checker(self, ignore: Iterable[str] = (), margin: float = 0.0) -> CollisionChecker:
        """A collision checker against every object but the held one and ``ignore``."""
        skip = set(ignore)
        if self.held is not None:
            skip.add(self.held)
        obstacles = [o.body for o in self.objects.values() if o.name not in skip]
        return CollisionChecker(self.arm, obstacles, attached=self.attachment, margin=margin)

    def settle(self, seconds: float = 0.1) -> None:
        """Step physics with the arm's motors holding it still (full fidelity only)."""
        if self.fidelity is not Fidelity.FULL:
            return
        q = self.arm.configuration()
        width = self.arm.gripper_width()
        p.setJointMotorControlArray(
            self.arm.body,
            list(self.arm.arm_joints),
            p.POSITION_CONTROL,
            targetPositions=q.tolist(),
            forces=[200.0] * len(q),
            physicsClientId=self.client,
        )
        for _ in range(max(1, round(seconds * PHYSICS_HZ))):
            p.stepSimulation(physicsClientId=self.client)
        self.arm.set_configuration(q)
        self.arm.set_gripper(min(max(width, 0.0), GRIPPER_OPEN))

    # --- what the classifiers see ------------------------------------------------------------

    def scene(self) -> SceneArrays:
        """The world now, as classifier input (one time step)."""
        objects: dict[str, ObjectState] = {}
        for o in self.objects.values():
            pos, quat = self.pose(o.name)
            objects[o.name] = {
                "type": o.spec.type,
                "size": o.spec.size,
                "position": pos.tolist(),
                "quaternion": quat.tolist(),
                "properties": dict(self.properties.get(o.name, {})),
            }
        tcp_pos, tcp_quat = self.arm.tcp_pose()
        return SceneArrays.from_objects(
            objects,
            gripper_position=tcp_pos.tolist(),
            gripper_quaternion=tcp_quat.tolist(),
            gripper_width=self.arm.gripper_width(),
        )

    def state(self, vocabulary: Vocabulary) -> State:
        """Every atom of the vocabulary true in the world now."""
        return true_atoms(vocabulary.evaluate(self.scene()), 0)

    def poses(self) -> Mapping[str, ArrayPose]:
        """The pose of every object and of the gripper (key ``gripper``)."""
        out: dict[str, ArrayPose] = {name: self.pose(name) for name in self.objects}
        out["gripper"] = self.arm.tcp_pose()
        return out

    def snapshot(self) -> WorldState:
        """Everything that skills change: arm, gripper, movables' poses, held object, properties."""
        return WorldState(
            self.arm.configuration(),
            self.arm.gripper_width(),
            {o.name: self.pose(o.name) for o in self.movables()},
            self.held,
            self.attachment,
            {name: dict(props) for name, props in self.properties.items()},
            self.clock_ns,
        )

    def restore(self, state: WorldState) -> None:
        """Put the world back into a snapshot's state."""
        self.arm.set_configuration(state.arm)
        self.arm.set_gripper(min(max(state.gripper_width, 0.0), GRIPPER_OPEN))
        for name, (pos, quat) in state.poses.items():
            self.set_pose(name, pos, quat)
        self.held, self.attachment = state.held, state.attachment
        self.properties = {name: dict(props) for name, props in state.properties.items()}
        self.clock_ns = state.clock_ns

    @contextmanager
    def preserved(self) -> Iterator[None]:
        """Put the world back as it was (see :meth:`snapshot`) after the block."""
        saved = self.snapshot()
        try:
            yield
        finally:
            self.restore(saved)


# --- bodies ------------------------------------------------------------------------------------


def _build_body(client: int, spec: ObjectSpec) -> int:
    m = model(spec.type)
    hx, hy, hz = (s / 2 for s in spec.size)
    color = list(spec.color)
    mass = 0.0 if spec.fixture else m.mass
    if m.shape is Shape.BOX or m.shape is Shape.PEG:
        col = p.createCollisionShape(p.GEOM_BOX, halfExtents=[hx, hy, hz], physicsClientId=client)
        if m.shape is Shape.BOX:
            vis = p.createVisualShape(
                p.GEOM_BOX, halfExtents=[hx, hy, hz], rgbaColor=color, physicsClientId=client
            )
        else:  # base plate plus a visual stick: a disk threads over it without touching
            vis = p.createVisualShapeArray(
                shapeTypes=[p.GEOM_BOX, p.GEOM_CYLINDER],
                halfExtents=[[hx, hy, hz], [0, 0, 0]],
                radii=[0, PEG_RADIUS],
                lengths=[0, PEG_HEIGHT],
                visualFramePositions=[[0, 0, 0], [0, 0, hz + PEG_HEIGHT / 2]],
                rgbaColors=[color, color],
                physicsClientId=client,
            )
    elif m.shape is Shape.CYLINDER:
        col = p.createCollisionShape(
            p.GEOM_CYLINDER, radius=hx, height=2 * hz, physicsClientId=client
        )
        vis = p.createVisualShape(
            p.GEOM_CYLINDER, radius=hx, length=2 * hz, rgbaColor=color, physicsClientId=client
        )
    elif m.shape is Shape.MESH:  # the mesh, whose box the classifiers see, collides as its hull
        col = p.createCollisionShape(p.GEOM_MESH, fileName=m.mesh, physicsClientId=client)
        vis = p.createVisualShape(
            p.GEOM_MESH, fileName=m.mesh, rgbaColor=color, physicsClientId=client
        )
    else:  # a tray: a raised floor and four walls
        t, f = WALL_THICKNESS / 2, FLOOR_THICKNESS / 2
        wall_h = hz - f
        boxes = [
            ([hx, hy, f], [0, 0, -hz + f]),
            ([t, hy, wall_h], [hx - t, 0, f]),
            ([t, hy, wall_h], [-hx + t, 0, f]),
            ([hx, t, wall_h], [0, hy - t, f]),
            ([hx, t, wall_h], [0, -hy + t, f]),
        ]
        halves = [b[0] for b in boxes]
        offsets = [b[1] for b in boxes]
        col = p.createCollisionShapeArray(
            shapeTypes=[p.GEOM_BOX] * 5,
            halfExtents=halves,
            collisionFramePositions=offsets,
            physicsClientId=client,
        )
        vis = p.createVisualShapeArray(
            shapeTypes=[p.GEOM_BOX] * 5,
            halfExtents=halves,
            visualFramePositions=offsets,
            rgbaColors=[color] * 5,
            physicsClientId=client,
        )
    return int(
        p.createMultiBody(
            baseMass=mass,
            baseCollisionShapeIndex=col,
            baseVisualShapeIndex=vis,
            basePosition=list(spec.position),
            baseOrientation=list(spec.quaternion),
            physicsClientId=client,
        )
    )
