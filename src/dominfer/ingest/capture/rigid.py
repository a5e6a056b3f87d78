"""Rigid transforms as 4×4 homogeneous matrices, and their conversions to and from poses.

A matrix ``T_a_b`` maps points of frame ``b`` into frame ``a`` (``p_a = T_a_b @ p_b``): it is the
pose of ``b`` in ``a``. Quaternions are ``(x, y, z, w)``, angles in the files are degrees.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from dominfer.logic.geometry import Pose, rotation_matrices

Matrix = NDArray[np.float64]


def quaternion_to_matrix(q: Sequence[float] | NDArray[np.float64]) -> Matrix:
    """The 3×3 rotation of the unit quaternion ``q`` (x, y, z, w); ``q`` is normalised first."""
    x, y, z, w = (float(v) for v in q)
    n = math.sqrt(x * x + y * y + z * z + w * w)
    return rotation_matrices(np.array([x / n, y / n, z / n, w / n]))


def matrix_to_quaternion(r: Matrix) -> tuple[float, float, float, float]:
    """The unit quaternion (x, y, z, w, with w ≥ 0) of the 3×3 rotation ``r``.

    ``r`` is projected onto the nearest rotation first (SVD), so slightly scaled or sheared
    matrices from text files still give a unit quaternion.
    """
    u, _, vt = np.linalg.svd(np.asarray(r, dtype=np.float64)[:3, :3])
    m = u @ vt
    if np.linalg.det(m) < 0:
        m = u @ np.diag([1.0, 1.0, -1.0]) @ vt
    trace = m[0, 0] + m[1, 1] + m[2, 2]
    if trace > 0:
        s = 2.0 * math.sqrt(trace + 1.0)
        q = [(m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s, s / 4]
    elif m[0, 0] > m[1, 1] and m[0, 0] > m[2, 2]:
        s = 2.0 * math.sqrt(1.0 + m[0, 0] - m[1, 1] - m[2, 2])
        q = [s / 4, (m[0, 1] + m[1, 0]) / s, (m[0, 2] + m[2, 0]) / s, (m[2, 1] - m[1, 2]) / s]
    elif m[1, 1] > m[2, 2]:
        s = 2.0 * math.sqrt(1.0 + m[1, 1] - m[0, 0] - m[2, 2])
        q = [(m[0, 1] + m[1, 0]) / s, s / 4, (m[1, 2] + m[2, 1]) / s, (m[0, 2] - m[2, 0]) / s]
    else:
        s = 2.0 * math.sqrt(1.0 + m[2, 2] - m[0, 0] - m[1, 1])
        q = [(m[0, 2] + m[2, 0]) / s, (m[1, 2] + m[2, 1]) / s, s / 4, (m[1, 0] - m[0, 1]) / s]
    arr = np.asarray(q, dtype=np.float64)
    arr /= np.linalg.norm(arr)
    if arr[3] < 0:
        arr = -arr
    return float(arr[0]), float(arr[1]), float(arr[2]), float(arr[3])


def rpy_to_quaternion(roll_deg: float, pitch_deg: float, yaw_deg: float) -> tuple[float, ...]:
    """The quaternion of fixed-axis rotations about x, then y, then z (degrees), as URDF's rpy."""
    r, p, y = (math.radians(a) / 2 for a in (roll_deg, pitch_deg, yaw_deg))
    cr, sr, cp, sp, cy, sy = (
        math.cos(r),
        math.sin(r),
        math.cos(p),
        math.sin(p),
        math.cos(y),
        (math.sin(y)),
    )
    return (
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
        cr * cp * cy + sr * sp * sy,
    )


def pose_to_matrix(pose: Pose | tuple[Sequence[float], Sequence[float]]) -> Matrix:
    """The 4×4 matrix of a pose (position xyz, quaternion xyzw)."""
    position, quaternion = pose
    t = np.eye(4)
    t[:3, :3] = quaternion_to_matrix(quaternion)
    t[:3, 3] = np.asarray(position, dtype=np.float64)
    return t


def matrix_to_pose(t: Matrix) -> Pose:
    """The pose (position xyz, quaternion xyzw) of a 4×4 rigid transform."""
    m = np.asarray(t, dtype=np.float64)
    x, y, z = (float(v) for v in m[:3, 3])
    return (x, y, z), matrix_to_quaternion(m[:3, :3])


def invert(t: Matrix) -> Matrix:
    """The inverse of a rigid 4×4 transform."""
    out = np.eye(4)
    r = t[:3, :3].T
    out[:3, :3] = r
    out[:3, 3] = -r @ t[:3, 3]
    return out


def rotation_angle_deg(a: Matrix, b: Matrix) -> float:
    """The angle of the rotation that takes the rotation part of ``a`` to that of ``b``, degrees."""
    r = a[:3, :3].T @ b[:3, :3]
    cos = (float(np.trace(r)) - 1.0) / 2.0
    return math.degrees(math.acos(max(-1.0, min(1.0, cos))))


def rodrigues_to_matrix(rvec: NDArray[np.float64], tvec: NDArray[np.float64]) -> Matrix:
    """The 4×4 transform of an OpenCV rotation vector and translation (as solvePnP returns)."""
    rv = np.asarray(rvec, dtype=np.float64).reshape(3)
    angle = float(np.linalg.norm(rv))
    t = np.eye(4)
    if angle > 1e-12:
        k = rv / angle
        kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
        t[:3, :3] = np.eye(3) + math.sin(angle) * kx + (1 - math.cos(angle)) * (kx @ kx)
    t[:3, 3] = np.asarray(tvec, dtype=np.float64).reshape(3)
    return t


def matrix_to_rodrigues(t: Matrix) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The OpenCV rotation vector and translation of a 4×4 transform."""
    x, y, z, w = matrix_to_quaternion(t[:3, :3])
    s = math.sqrt(x * x + y * y + z * z)
    angle = 2.0 * math.atan2(s, w)
    rvec = np.zeros(3) if s < 1e-12 else np.array([x, y, z]) / s * angle
    return rvec, np.asarray(t[:3, 3], dtype=np.float64).copy()
