"""Quaternion algebra shared by every stage: unit quaternions in ``(x, y, z, w)`` order, as numpy
arrays whose last axis has length 4 (one quaternion, or a batch of them)."""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]
"""A float64 numpy array of any shape: the one alias every stage uses."""
Vec3 = tuple[float, float, float]
Quat = tuple[float, float, float, float]
Pose = tuple[Vec3, Quat]
"""A position ``(x, y, z)`` and a unit quaternion ``(x, y, z, w)``, as plain numbers."""
ArrayPose = tuple[FloatArray, FloatArray]
"""A position (3,) and a unit quaternion (4,) ``(x, y, z, w)``, as numpy arrays."""


def quaternion_multiply(a: Any, b: Any) -> FloatArray:
    """Hamilton products ``a ⊗ b`` (the rotation ``b``, then ``a``) of arrays (..., 4)."""
    ax, ay, az, aw = np.moveaxis(np.asarray(a, dtype=np.float64), -1, 0)
    bx, by, bz, bw = np.moveaxis(np.asarray(b, dtype=np.float64), -1, 0)
    return np.stack(
        [
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
            aw * bw - ax * bx - ay * by - az * bz,
        ],
        axis=-1,
    )


def rotation_matrices(quaternions: FloatArray) -> FloatArray:
    """Rotation matrices (..., 3, 3) of unit quaternions (..., 4) in ``(x, y, z, w)`` order."""
    x, y, z, w = np.moveaxis(quaternions, -1, 0)
    rot = np.empty((*quaternions.shape[:-1], 3, 3))
    rot[..., 0, 0] = 1.0 - 2.0 * (y * y + z * z)
    rot[..., 0, 1] = 2.0 * (x * y - z * w)
    rot[..., 0, 2] = 2.0 * (x * z + y * w)
    rot[..., 1, 0] = 2.0 * (x * y + z * w)
    rot[..., 1, 1] = 1.0 - 2.0 * (x * x + z * z)
    rot[..., 1, 2] = 2.0 * (y * z - x * w)
    rot[..., 2, 0] = 2.0 * (x * z - y * w)
    rot[..., 2, 1] = 2.0 * (y * z + x * w)
    rot[..., 2, 2] = 1.0 - 2.0 * (x * x + y * y)
    return rot
