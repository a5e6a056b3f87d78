"""Object models of the tabletop: sizes, shapes, colours and where the fixtures stand.

Plain data shared by the problem files, the sampler and the simulator; nothing here loads PyBullet.

Lengths are metres in the world frame: the robot's base is at the origin facing +x, the table top
is the plane z = 0. The box of every object (its ``size``) is what the vocabulary's classifiers
see; the shape is what PyBullet simulates.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum

from dominfer.errors import LogicError
from dominfer.logic.geometry import Vec3

Color = tuple[float, float, float, float]


class Shape(Enum):
    """How an object is built in PyBullet."""

    BOX = "box"  # a solid box of the object's size
    CYLINDER = "cylinder"  # a solid upright cylinder, diameter = size x, height = size z
    TRAY = "tray"  # a box open at the top: a floor of FLOOR_THICKNESS and four walls
    PEG = "peg"  # a base plate of the object's size with a visual stick of PEG_HEIGHT
    MESH = "mesh"  # a mesh file, in the object's frame and metres (its box is the object's size)


TABLE_SIZE: Vec3 = (0.9, 1.2, 0.05)
TABLE_CENTER: Vec3 = (0.6, 0.0, -0.025)  # top at z = 0, from x = 0.15 to 1.05
FLOOR_THICKNESS = 0.03  # trays (sink, bin) are raised: what rests inside is not on the table
WALL_THICKNESS = 0.01
PEG_HEIGHT = 0.15
PEG_RADIUS = 0.006

# Where objects may be put down: inside the arm's comfortable reach over the table.
WORKSPACE_X = (0.3, 0.72)
WORKSPACE_Y = (-0.42, 0.42)
WORKSPACE_RADIUS = 0.74  # from the robot's base axis
TABLE_MARGIN = 0.02  # m between a drawn spot's centre range and the table's edge


@dataclass(frozen=True)
class Tabletop:
    """The table a problem is laid out on: its box and centre (world frame, metres), and the part
    of its top where objects are drawn and put down: the arm's comfortable reach
    (:data:`WORKSPACE_X`, :data:`WORKSPACE_Y`, :data:`WORKSPACE_RADIUS`) cut to the table's
    footprint less :data:`TABLE_MARGIN`. The default is the simulator's own table, whose top is
    all within reach, so its workspace is exactly the reach.
    """

    size: Vec3 = TABLE_SIZE
    center: Vec3 = TABLE_CENTER

    def __post_init__(self) -> None:
        if len(self.size) != 3 or any(not 0 < v < 100 for v in self.size):
            raise LogicError(f"a table's size must be three lengths in metres, got {self.size}")
        (x0, x1), (y0, y1) = self.workspace_x, self.workspace_y
        if x1 - x0 < 0.05 or y1 - y0 < 0.05:
            raise LogicError(
                f"{self.describe()} at ({self.center[0]:.2f}, {self.center[1]:.2f}) leaves no "
                f"room within the arm's reach (x {WORKSPACE_X[0]}–{WORKSPACE_X[1]} m, "
                f"y {WORKSPACE_Y[0]}–{WORKSPACE_Y[1]} m)"
            )

    @classmethod
    def before_arm(cls, size: Vec3) -> Tabletop:
        """A table of ``size`` standing where the simulator's stands: its near edge as far in
        front of the arm's base, centred on it, its top at z = 0."""
        if tuple(size) == TABLE_SIZE:
            return cls()
        near = TABLE_CENTER[0] - TABLE_SIZE[0] / 2
        return cls(size, (near + size[0] / 2, 0.0, -size[2] / 2))

    @property
    def workspace_x(self) -> tuple[float, float]:
        """The range of x where objects are drawn (their centre ranges shrink by their size)."""
        half = self.size[0] / 2 - TABLE_MARGIN
        low, high = self.center[0] - half, self.center[0] + half
        return (max(WORKSPACE_X[0], low), min(WORKSPACE_X[1], high))

    @property
    def workspace_y(self) -> tuple[float, float]:
        """The range of y where objects are drawn."""
        half = self.size[1] / 2 - TABLE_MARGIN
        low, high = self.center[1] - half, self.center[1] + half
        return (max(WORKSPACE_Y[0], low), min(WORKSPACE_Y[1], high))

    @property
    def workspace_radius(self) -> float:
        """How far from the arm's base axis an object's footprint may reach."""
        return WORKSPACE_RADIUS

    def describe(self) -> str:
        """``a 0.90 × 1.20 m table``."""
        return f"a {self.size[0]:.2f} × {self.size[1]:.2f} m table"


DEFAULT_TABLETOP = Tabletop()
"""The simulator's table (0.9 × 1.2 m, top at z = 0, x from 0.15 to 1.05 m)."""


PALETTE: dict[str, Color] = {
    "red": (0.85, 0.15, 0.15, 1.0),
    "green": (0.15, 0.7, 0.2, 1.0),
    "blue": (0.15, 0.3, 0.85, 1.0),
    "yellow": (0.95, 0.85, 0.1, 1.0),
    "purple": (0.6, 0.2, 0.7, 1.0),
    "orange": (0.95, 0.55, 0.1, 1.0),
    "cyan": (0.1, 0.8, 0.85, 1.0),
    "pink": (0.95, 0.5, 0.7, 1.0),
    "brown": (0.55, 0.35, 0.2, 1.0),
}
COLOR_NAMES = tuple(PALETTE)


@dataclass(frozen=True)
class ObjectModel:
    """The default look and build of one object type."""

    type: str
    size: Vec3
    shape: Shape
    color: Color
    mass: float  # kg; 0 for fixtures, which PyBullet keeps static
    mesh: str | None = None  # the mesh file of a Shape.MESH model, an absolute path


def model(type_name: str) -> ObjectModel:
    """The model of object type ``type_name`` (registered with the type, see
    :meth:`dominfer.logic.registry.Plugin.object_type`)."""
    from dominfer.logic.registry import registry

    return registry().object_type(type_name).model


def disk_size(rank: int, n_disks: int) -> Vec3:
    """The size of Towers of Hanoi disk ``rank`` (0 = smallest) of ``n_disks``.

    Diameters run from 3 cm to 7.2 cm, so every disk fits the gripper and every disk is smaller
    than a peg's base.
    """
    if not 0 <= rank < n_disks:
        raise LogicError(f"disk rank {rank} outside 0..{n_disks - 1}")
    step = 0.042 / max(n_disks - 1, 1)
    diameter = 0.03 + step * rank
    return (round(diameter, 4), round(diameter, 4), 0.02)


def support_height(type_name: str, size: Vec3) -> float:
    """Height above the fixture's box bottom at which something put in or on it rests."""
    shape = model(type_name).shape
    return FLOOR_THICKNESS if shape is Shape.TRAY else size[2]
