"""Wavefront OBJ meshes with faces of any number of corners, as triangles.

open3d's OBJ reader skips every face that is not a triangle, so a mesh exported with quads
(Blender's default) or n-gons reads as no triangles at all. :func:`read_obj` reads the vertices
and faces itself and cuts each polygon into triangles by ear clipping in the polygon's plane,
which handles convex and concave polygons alike. Only geometry is read (``v`` and ``f``);
texture coordinates, normals, groups and materials are ignored.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from dominfer.errors import IngestError

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]


def read_obj(path: str | Path) -> tuple[FloatArray, IntArray]:
    """The vertices ``(n, 3)`` and triangles ``(m, 3)`` (vertex indices from 0) of the OBJ file
    at ``path``; IngestError with the line of a malformed vertex or face."""
    source = Path(path)
    try:
        lines = source.read_text(encoding="utf-8", errors="replace").splitlines()
    except OSError as exc:
        raise IngestError(f"{source}: cannot read the mesh ({exc})") from None
    vertices: list[tuple[float, float, float]] = []
    faces: list[tuple[int, list[int]]] = []
    for number, line in enumerate(lines, 1):
        parts = line.split("#", 1)[0].split()
        if not parts:
            continue
        if parts[0] == "v":
            try:
                x, y, z = (float(v) for v in parts[1:4])
            except ValueError:
                raise IngestError(f"{source}:{number}: a vertex needs 3 numbers") from None
            vertices.append((x, y, z))
        elif parts[0] == "f":
            try:
                corners = [int(p.split("/", 1)[0]) for p in parts[1:]]
            except ValueError:
                raise IngestError(f"{source}:{number}: a face lists vertex numbers") from None
            if len(corners) < 3:
                raise IngestError(f"{source}:{number}: a face needs at least 3 corners")
            # OBJ numbers from 1; a negative number counts back from the last vertex so far
            faces.append((number, [c - 1 if c > 0 else len(vertices) + c for c in corners]))
    points = np.asarray(vertices, dtype=np.float64).reshape(-1, 3)
    triangles: list[tuple[int, int, int]] = []
    for number, corners in faces:
        if any(not 0 <= c < len(points) for c in corners):
            raise IngestError(f"{source}:{number}: a face names a vertex the file does not have")
        triangles.extend(triangulate(points[corners], corners))
    return points, np.asarray(triangles, dtype=np.int64).reshape(-1, 3)


def triangulate(polygon: FloatArray, indices: list[int]) -> list[tuple[int, int, int]]:
    """The triangles (as ``indices``) that cover the planar polygon whose corners, in order,
    are ``polygon (k, 3)``: ear clipping in the plane of its Newell normal, keeping the
    polygon's winding. A degenerate polygon (no area) is cut as a fan."""
    k = len(indices)
    if k == 3:
        return [(indices[0], indices[1], indices[2])]
    nxt = np.roll(polygon, -1, axis=0)
    normal = np.array(
        [
            np.sum((polygon[:, 1] - nxt[:, 1]) * (polygon[:, 2] + nxt[:, 2])),
            np.sum((polygon[:, 2] - nxt[:, 2]) * (polygon[:, 0] + nxt[:, 0])),
            np.sum((polygon[:, 0] - nxt[:, 0]) * (polygon[:, 1] + nxt[:, 1])),
        ]
    )
    length = float(np.linalg.norm(normal))
    if length < 1e-15:
        return _fan(indices)
    normal /= length
    u = np.cross(normal, [1.0, 0.0, 0.0] if abs(normal[0]) < 0.9 else [0.0, 1.0, 0.0])
    u /= np.linalg.norm(u)
    v = np.cross(normal, u)
    flat = np.stack([polygon @ u, polygon @ v], axis=1)  # counter-clockwise seen along normal
    remaining = list(range(k))
    out: list[tuple[int, int, int]] = []
    while len(remaining) > 3:
        for j in range(len(remaining)):
            a, b, c = (remaining[(j + d) % len(remaining)] for d in (-1, 0, 1))
            if _cross(flat[a], flat[b], flat[c]) <= 1e-18:
                continue  # a reflex (or flat) corner is no ear
            others = [i for i in remaining if i not in (a, b, c)]
            if any(_inside(flat[i], flat[a], flat[b], flat[c]) for i in others):
                continue
            out.append((indices[a], indices[b], indices[c]))
            remaining.remove(b)
            break
        else:  # no ear: self-intersecting or numerically flat; finish as a fan
            return out + _fan([indices[i] for i in remaining])
    a, b, c = remaining
    out.append((indices[a], indices[b], indices[c]))
    return out


def _fan(indices: list[int]) -> list[tuple[int, int, int]]:
    return [(indices[0], indices[i], indices[i + 1]) for i in range(1, len(indices) - 1)]


def _cross(a: FloatArray, b: FloatArray, c: FloatArray) -> float:
    return float((b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]))


def _inside(p: FloatArray, a: FloatArray, b: FloatArray, c: FloatArray) -> bool:
    """Whether ``p`` lies in the counter-clockwise triangle ``a, b, c`` (edges included)."""
    return _cross(a, b, p) >= 0 and _cross(b, c, p) >= 0 and _cross(c, a, p) >= 0
