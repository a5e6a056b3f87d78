"""Read ingest's YAML and JSON files (scene files, camera.yaml) into plain Python values.

The files are read with OpenCV's ``FileStorage``, which already ships with the capture's
dependencies and reads the calibration files OpenCV's own tools write (``!!opencv-matrix``
nodes) as well as ROS ``camera_info`` YAML and JSON. It reads the block and flow YAML that
hand-written files use (maps, lists, numbers, strings, comments); it does not know YAML's
anchors, tags other than ``!!opencv-matrix``, or multi-line strings.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from dominfer.errors import IngestError
from dominfer.log_format import as_pose
from dominfer.logic.geometry import Pose

_SUFFIXES = (".yaml", ".yml", ".json")
_COMMENT = re.compile(r"\s+#.*$")


def read_config(path: str | Path, what: str) -> dict[str, Any]:
    """The top-level map of the YAML or JSON file at ``path``; IngestError naming the file.

    ``what`` says what the file is for (``"camera file"``), for the messages.
    """
    import cv2

    source = Path(path)
    if not source.is_file():
        found = "is not a file" if source.exists() else "not found"
        raise IngestError(f"{source}: {what} {found}")
    if source.suffix.lower() not in _SUFFIXES:
        raise IngestError(
            f"{source}: {what} must be YAML or JSON (a name ending in .yaml, .yml or .json)"
        )
    text = source.read_bytes()
    if not text.strip():
        raise IngestError(f"{source}: {what} is empty")
    try:
        storage = cv2.FileStorage(str(source), cv2.FILE_STORAGE_READ)
    except (cv2.error, SystemError) as exc:  # OpenCV's parser raises either
        cause = exc.__cause__ if isinstance(exc, SystemError) and exc.__cause__ else exc
        lines = str(cause).strip().splitlines()
        message = lines[-1].strip() if lines else "unreadable"
        raise IngestError(f"{source}: {what} does not parse as YAML or JSON: {message}") from None
    try:
        if not storage.isOpened():
            raise IngestError(f"{source}: {what} does not parse as YAML or JSON")
        root = storage.root()
        if not root.isMap():
            raise IngestError(f"{source}: {what} must hold a map of keys at its top level")
        value = _value(root, source, what, "")
    finally:
        storage.release()
    if not isinstance(value, dict):  # pragma: no cover - root.isMap() above
        raise IngestError(f"{source}: {what} must hold a map of keys at its top level")
    return value


def _value(node: Any, source: Path, what: str, key: str) -> Any:
    """The Python value of one FileNode: dict, list, int, float or str."""
    import cv2

    if node.isMap():
        keys = node.keys()
        if {"rows", "cols", "dt", "data"} <= set(keys):  # an !!opencv-matrix
            matrix = node.mat()
            if matrix is None:
                raise IngestError(f"{source}: {what}: {key or 'matrix'} is not a readable matrix")
            return matrix.tolist()
        return {k: _value(node.getNode(k), source, what, f"{key}.{k}".lstrip(".")) for k in keys}
    if node.isSeq():
        return [_value(node.at(i), source, what, f"{key}[{i}]") for i in range(node.size())]
    if node.isInt():
        return int(node.real())
    if node.isReal():
        return float(node.real())
    if node.isString():
        text = str(node.string())
        # OpenCV keeps a comment after a plain YAML scalar (``mesh: a.obj  # note``) in the
        # value; a plain scalar cannot hold " #", so it is cut there (JSON has no comments)
        return _COMMENT.sub("", text) if source.suffix.lower() != ".json" else text
    if node.type() == cv2.FILE_NODE_NONE or node.empty():
        return None
    raise IngestError(f"{source}: {what}: {key} holds a value of an unknown kind")


def expect_map(value: object, where: str) -> Mapping[str, Any]:
    """``value`` if it is a map of string keys, else IngestError at ``where``."""
    if not isinstance(value, dict) or not all(isinstance(k, str) for k in value):
        raise IngestError(f"{where} must be a map of keys, got {value!r}")
    return value


def expect_numbers(value: object, n: int | None, where: str) -> list[float]:
    """``value`` as a list of ``n`` finite numbers (any length if ``n`` is None); nested lists
    (matrix rows) are flattened."""
    import math

    if isinstance(value, int | float) and not isinstance(value, bool) and n in (None, 1):
        value = [value]
    count = f"{n} numbers" if n is not None else "a list of numbers"
    if not isinstance(value, list):
        raise IngestError(f"{where} must be {count}, got {value!r}")
    flat: list[object] = []
    for item in value:
        flat.extend(item if isinstance(item, list) else [item])
    out: list[float] = []
    for item in flat:
        if isinstance(item, bool) or not isinstance(item, int | float) or not math.isfinite(item):
            raise IngestError(f"{where} must hold finite numbers, got {item!r}")
        out.append(float(item))
    if n is not None and len(out) != n:
        raise IngestError(f"{where} must be {count}, got {len(out)}: {value!r}")
    return out


def check_keys(data: Mapping[str, Any], known: set[str], where: str) -> None:
    """IngestError if ``data`` has a key outside ``known`` (a typo would be silently ignored)."""
    unknown = sorted(set(data) - known)
    if unknown:
        raise IngestError(
            f"{where}: unknown key(s) {', '.join(map(repr, unknown))} "
            f"(known: {', '.join(sorted(known))})"
        )


def read_pose(value: object, where: str) -> Pose:
    """A pose given as ``{position: [x, y, z], quaternion: [x, y, z, w]}`` or with
    ``rpy_deg: [roll, pitch, yaw]`` (degrees) instead of the quaternion, or as a 4×4 matrix."""
    import numpy as np

    from dominfer.ingest.capture.rigid import matrix_to_pose, rpy_to_quaternion

    if isinstance(value, list):
        numbers = expect_numbers(value, 16, f"{where} (a 4×4 matrix)")
        return matrix_to_pose(np.array(numbers).reshape(4, 4))
    data = expect_map(value, where)
    check_keys(data, {"position", "quaternion", "rpy_deg"}, where)
    position = expect_numbers(data.get("position", [0.0, 0.0, 0.0]), 3, f"{where}: position")
    if "quaternion" in data and "rpy_deg" in data:
        raise IngestError(f"{where}: give either quaternion or rpy_deg, not both")
    if "quaternion" in data:
        q = expect_numbers(data["quaternion"], 4, f"{where}: quaternion")
        norm = float(np.linalg.norm(q))
        if not 0.9 < norm < 1.1:
            raise IngestError(f"{where}: quaternion {q} is not a unit quaternion (x, y, z, w)")
        quaternion = tuple(v / norm for v in q)
    elif "rpy_deg" in data:
        quaternion = rpy_to_quaternion(*expect_numbers(data["rpy_deg"], 3, f"{where}: rpy_deg"))
    else:
        quaternion = (0.0, 0.0, 0.0, 1.0)
    return as_pose((position, quaternion), where)


def pose_text(pose: Pose) -> str:
    """The flow-YAML keys of ``pose`` that :func:`read_pose` reads back exactly."""
    (x, y, z), q = pose
    return f"position: [{x!r}, {y!r}, {z!r}], quaternion: [{', '.join(map(repr, q))}]"
