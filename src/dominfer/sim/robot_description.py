"""The Franka Panda as a log carries it: a URDF for drawing the arm, and its links' transforms.

:func:`panda_description` makes the URDF from pybullet_data's ``franka_panda/panda.urdf`` (the
arm :class:`~dominfer.sim.ik.PandaArm` loads), with the same links and joints. To keep logs
small, each link is drawn with its collision mesh (3.4k triangles for the whole arm, 170 kB as
binary STL) instead of its visual mesh (10 MB of OBJ); the URDF has no collision elements, being
for drawing only, and names its meshes ``package://franka_panda/meshes/<mesh>.stl``.

:func:`panda_joints` reads the same URDF's joints, and :meth:`UrdfJoint.transform` gives a
child link's pose in its parent's at a joint position, as ROS's robot_state_publisher computes
it: from the URDF's numbers, so that a component the joint's geometry makes zero is exactly 0.0
at every sample (PyBullet's link frames carry float noise of 1e-9, which would change which
fields a protobuf ``FrameTransform`` holds from sample to sample).
"""

from __future__ import annotations

import copy
import math
import struct
import xml.etree.ElementTree as ET
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from functools import cache
from pathlib import Path, PurePosixPath

import numpy as np
import pybullet_data

from dominfer.errors import SimError
from dominfer.log_format import RobotDescription
from dominfer.logic.geometry import Pose
from dominfer.sim.ik import PANDA_URDF

PACKAGE = "franka_panda"
URDF_NAME = "panda.urdf"
LINK_MATERIAL = ("panda_white", "0.95 0.95 0.95 1")
HAND_MATERIAL = ("panda_dark", "0.3 0.3 0.32 1")  # the hand and fingers, dark as on the robot
_HAND_LINKS = frozenset({"panda_hand", "panda_leftfinger", "panda_rightfinger"})
_SOURCE_PACKAGE = "package://"  # pybullet's URDF names its meshes package://meshes/...


def _panda_urdf() -> tuple[Path, ET.Element]:
    source = Path(pybullet_data.getDataPath()) / PANDA_URDF
    try:
        return source, ET.parse(source).getroot()
    except (OSError, ET.ParseError) as exc:
        raise SimError(f"cannot read the Panda's URDF {source}: {exc}") from None


@cache
def panda_description() -> RobotDescription:
    """The Panda's URDF for drawing and its STL meshes (made once per process)."""
    source, root = _panda_urdf()
    meshes: dict[str, bytes] = {}
    for link in root.findall("link"):
        collisions = link.findall("collision")
        for element in (*link.findall("visual"), *collisions):
            link.remove(element)
        material = HAND_MATERIAL if link.get("name") in _HAND_LINKS else LINK_MATERIAL
        for collision in collisions:
            link.append(_visual_of(collision, source.parent, material, meshes))
    ET.indent(root, space="  ")
    text = (
        '<?xml version="1.0"?>\n'
        f"<!-- made by dominfer from pybullet_data's {PANDA_URDF}: each link drawn with its "
        "collision mesh -->\n" + ET.tostring(root, encoding="unicode") + "\n"
    )
    return RobotDescription(PACKAGE, text, meshes, URDF_NAME)


def _visual_of(
    collision: ET.Element, folder: Path, material: tuple[str, str], meshes: dict[str, bytes]
) -> ET.Element:
    """A visual element drawing ``collision``'s mesh, converted to STL into ``meshes``."""
    visual = copy.deepcopy(collision)
    visual.tag = "visual"
    for given_material in visual.findall("material"):
        visual.remove(given_material)
    for mesh in visual.iter("mesh"):
        given = mesh.get("filename", "")
        if not given.startswith(_SOURCE_PACKAGE):
            raise SimError(f"the Panda's URDF names a mesh {given!r} outside its package")
        source = folder / given.removeprefix(_SOURCE_PACKAGE)
        path = f"meshes/{PurePosixPath(source.name).stem}.stl"
        if path not in meshes:
            meshes[path] = obj_to_stl(source.read_text(encoding="utf-8"), source.stem)
        mesh.set("filename", f"package://{PACKAGE}/{path}")
    name, rgba = material
    ET.SubElement(ET.SubElement(visual, "material", name=name), "color", rgba=rgba)
    return visual


def obj_to_stl(text: str, name: str = "") -> bytes:
    """A Wavefront OBJ mesh (``v`` and ``f`` lines; polygons are fanned into triangles) as
    binary STL, facet normals from the vertex order."""
    vertices: list[tuple[float, float, float]] = []
    faces: list[tuple[int, int, int]] = []
    for line in text.splitlines():
        fields = line.split()
        if not fields:
            continue
        if fields[0] == "v":
            x, y, z = (float(v) for v in fields[1:4])
            vertices.append((x, y, z))
        elif fields[0] == "f":
            corners = [int(f.split("/")[0]) for f in fields[1:]]
            corners = [c - 1 if c > 0 else len(vertices) + c for c in corners]
            faces += [(corners[0], corners[i], corners[i + 1]) for i in range(1, len(corners) - 1)]
    if not faces:
        raise SimError(f"the mesh {name!r} has no faces")
    triangles = np.asarray(vertices, dtype=np.float64)[np.asarray(faces)]  # (F, 3, 3)
    normals = np.cross(triangles[:, 1] - triangles[:, 0], triangles[:, 2] - triangles[:, 0])
    lengths = np.linalg.norm(normals, axis=1, keepdims=True)
    normals = np.divide(normals, lengths, out=np.zeros_like(normals), where=lengths > 0)
    records = np.zeros(len(faces), dtype=[("n", "<f4", 3), ("v", "<f4", (3, 3)), ("a", "<u2")])
    records["n"] = normals
    records["v"] = triangles
    header = f"dominfer: {name}".encode()[:80].ljust(80, b" ")
    return header + struct.pack("<I", len(faces)) + records.tobytes()


# --- the joints ----------------------------------------------------------------------------------


@dataclass(frozen=True)
class UrdfJoint:
    """One joint of a URDF: the child link's frame is the parent's moved by ``origin`` (a
    translation, then a rotation, xyzw), then by the joint's motion along or about ``axis``."""

    name: str
    kind: str  # revolute, continuous, prismatic or fixed
    parent: str
    child: str
    origin: Pose
    axis: tuple[float, float, float]

    @property
    def moving(self) -> bool:
        """Whether the joint moves: not fixed."""
        return self.kind != "fixed"

    def transform(self, position: float = 0.0) -> Pose:
        """The child link's pose in the parent link's frame at ``position`` (radians or metres;
        ignored for a fixed joint), every zero a signless 0.0."""
        (x, y, z), quaternion = self.origin
        ax, ay, az = self.axis
        if self.kind in ("revolute", "continuous"):
            s, c = math.sin(position / 2), math.cos(position / 2)
            quaternion = _multiply(quaternion, (ax * s, ay * s, az * s, c))
        elif self.kind == "prismatic":
            dx, dy, dz = _rotate(quaternion, (ax * position, ay * position, az * position))
            x, y, z = x + dx, y + dy, z + dz
        qx, qy, qz, qw = quaternion
        return (x + 0.0, y + 0.0, z + 0.0), (qx + 0.0, qy + 0.0, qz + 0.0, qw + 0.0)


@cache
def panda_joints() -> tuple[UrdfJoint, ...]:
    """The joints of the Panda's URDF, in the file's order."""
    _, root = _panda_urdf()
    joints = []
    for joint in root.findall("joint"):
        origin = joint.find("origin")
        axis = joint.find("axis")
        parent, child = joint.find("parent"), joint.find("child")
        if parent is None or child is None:
            raise SimError(f"the Panda's joint {joint.get('name')!r} has no parent or child")
        xyz = _numbers(origin.get("xyz") if origin is not None else None, 3)
        rpy = _numbers(origin.get("rpy") if origin is not None else None, 3)
        joints.append(
            UrdfJoint(
                joint.get("name", ""),
                joint.get("type", "fixed"),
                parent.get("link", ""),
                child.get("link", ""),
                ((xyz[0], xyz[1], xyz[2]), _rpy_quaternion(*rpy)),
                _axis(axis.get("xyz") if axis is not None else None),
            )
        )
    return tuple(joints)


def link_transforms(
    joints: Iterable[UrdfJoint], positions: Mapping[str, float]
) -> list[tuple[str, str, Pose]]:
    """``(parent link, child link, pose)`` of each joint at its position in ``positions``
    (fixed joints need none)."""
    return [(j.parent, j.child, j.transform(positions.get(j.name, 0.0))) for j in joints]


def _numbers(text: str | None, n: int) -> tuple[float, ...]:
    values = tuple(float(v) for v in (text or "").split()) or (0.0,) * n
    if len(values) != n:
        raise SimError(f"the Panda's URDF has {text!r} where {n} numbers belong")
    return values


def _axis(text: str | None) -> tuple[float, float, float]:
    x, y, z = _numbers(text or "1 0 0", 3)
    return x, y, z


def _rpy_quaternion(roll: float, pitch: float, yaw: float) -> tuple[float, float, float, float]:
    """The xyzw quaternion of URDF's fixed-axis roll, pitch, yaw: Rz(yaw) Ry(pitch) Rx(roll)."""
    sr, cr = math.sin(roll / 2), math.cos(roll / 2)
    sp, cp = math.sin(pitch / 2), math.cos(pitch / 2)
    sy, cy = math.sin(yaw / 2), math.cos(yaw / 2)
    return (
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
        cr * cp * cy + sr * sp * sy,
    )


def _multiply(
    a: tuple[float, float, float, float], b: tuple[float, float, float, float]
) -> tuple[float, float, float, float]:
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return (
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
        aw * bw - ax * bx - ay * by - az * bz,
    )


def _rotate(
    q: tuple[float, float, float, float], v: tuple[float, float, float]
) -> tuple[float, float, float]:
    qx, qy, qz, qw = q
    x, y, z = v
    # v + 2 w (u × v) + 2 u × (u × v), u = (qx, qy, qz)
    tx, ty, tz = 2 * (qy * z - qz * y), 2 * (qz * x - qx * z), 2 * (qx * y - qy * x)
    return (
        x + qw * tx + qy * tz - qz * ty,
        y + qw * ty + qz * tx - qx * tz,
        z + qw * tz + qx * ty - qy * tx,
    )
