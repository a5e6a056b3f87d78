"""Generated human demonstrations written the ways real ones arrive.

:func:`write_recording` writes what a tracker saw of a
:class:`~dominfer.rollout.human_motion.HumanMotion`
in one of three formats, each with the scene file (:mod:`dominfer.ingest.scene.scene_file`) that a
person would write beside it, listing the objects and placing the fixtures nothing tracks:

- ``mcap``: a dominfer log, as ``dominfer capture poses`` writes one: the ``dominfer.scene``
  record, the camera and the fixtures on ``/tf_static``, the objects on ``/tf`` in the camera's
  frame (a frame holds only the objects the tracker reported), the processes' properties (dirt,
  temperature) on ``/properties``. Scene file ``<name>.scene.yaml``.
- ``ros2``: a ROS 2 bag (MCAP, CDR) of ``tf2_msgs/msg/TFMessage``: the camera in the world on
  ``/tf_static``, the objects in the camera's frame on ``/tf``; no scene record, no fixtures, no
  properties, as a tracker node records. Scene file ``<name>.scene.yaml``, needed to read it.
- ``foundationpose``: a folder of one FoundationPose run per object
  (``<object>/ob_in_cam/<t_ns>.txt``, the 4×4 object-in-camera matrix; no file for a lost frame),
  ``cam_K.txt``, ``cam_in_world.txt`` and ``scene.yaml``, for ``dominfer capture poses``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Literal

import numpy as np

from dominfer.atomic import atomic_folder, atomic_path
from dominfer.errors import SimError
from dominfer.ingest.scene.scene_file import SceneFile, write_scene
from dominfer.log_format import (
    ROS2_TF_DEFINITION,
    ROS2_TF_MESSAGE,
    TF_STATIC_TOPIC,
    TF_TOPIC,
    WORLD_FRAME,
    PropertySample,
)
from dominfer.logic.geometry import Pose, rotation_matrices
from dominfer.rollout.human_motion import HumanMotion
from dominfer.rollout.human_tracker import Observation
from dominfer.sim.recorder import McapRecorder

Format = Literal["mcap", "ros2", "foundationpose"]
FORMATS: tuple[Format, ...] = ("mcap", "ros2", "foundationpose")
CAMERA_FRAME = "camera"
"""The frame the tracker's poses are given in."""
INTRINSICS = np.array([[600.0, 0.0, 320.0], [0.0, 600.0, 240.0], [0.0, 0.0, 1.0]])
"""cam_K.txt of the FoundationPose folder: a 640×480 camera."""


def write_recording(
    motion: HumanMotion, seen: Observation, out: str | Path, format: Format = "mcap"
) -> tuple[Path, Path]:
    """Write the tracker's view ``seen`` of ``motion`` to ``out`` in ``format`` (see the module
    docstring); the recording's path and its scene file's."""
    path = Path(out)
    scene = SceneFile.from_info(motion.scene_info(), motion.fixture_poses(), source=str(path))
    if format == "mcap":
        _write_mcap(motion, seen, path)
        return path, write_scene(scene, path.with_suffix(".scene.yaml"))
    if format == "ros2":
        _write_ros2(motion, seen, path)
        return path, write_scene(scene, path.with_suffix(".scene.yaml"))
    if format == "foundationpose":
        _write_foundationpose(motion, seen, path, scene)
        return path, path / "scene.yaml"
    raise SimError(f"unknown format {format!r} (known: mcap, ros2, foundationpose)")


def _frame_poses(motion: HumanMotion, seen: Observation, index: int) -> dict[str, Pose]:
    """The camera-frame poses the tracker reported at frame ``index``."""
    out: dict[str, Pose] = {}
    for name in sorted(seen.positions):
        if seen.seen[name][index]:
            p, q = seen.positions[name][index], seen.quaternions[name][index]
            out[name] = (
                (float(p[0]), float(p[1]), float(p[2])),
                (float(q[0]), float(q[1]), float(q[2]), float(q[3])),
            )
    return out


def _write_mcap(motion: HumanMotion, seen: Observation, path: Path) -> None:
    start = int(motion.times_ns[0])
    task = motion.problem.task
    settings = {"generator": "dominfer.rollout.human", "task": task, "camera": CAMERA_FRAME}
    with McapRecorder(path, motion.scene_info(), metadata={"dominfer.human": settings}) as rec:
        rec.write_static_transform(start, CAMERA_FRAME, motion.camera)
        for name, pose in motion.fixture_poses().items():
            rec.write_static_transform(start, name, pose)
        for index, t in enumerate(motion.times_ns.tolist()):
            poses = _frame_poses(motion, seen, index)
            if poses:
                rec.write_poses(t, poses, parent=CAMERA_FRAME)
            values = {
                name: {key: float(v[index]) for key, v in props.items() if np.isfinite(v[index])}
                for name, props in motion.properties.items()
            }
            values = {n: v for n, v in values.items() if v}
            if values:
                rec.write_properties(PropertySample(t, values))


def _transform(t_ns: int, parent: str, child: str, pose: Pose) -> dict[str, object]:
    (x, y, z), (qx, qy, qz, qw) = pose
    return {
        "header": {"stamp": {"sec": t_ns // 10**9, "nanosec": t_ns % 10**9}, "frame_id": parent},
        "child_frame_id": child,
        "transform": {
            "translation": {"x": x, "y": y, "z": z},
            "rotation": {"x": qx, "y": qy, "z": qz, "w": qw},
        },
    }


def _write_ros2(motion: HumanMotion, seen: Observation, path: Path) -> None:
    from mcap.writer import CompressionType
    from mcap_ros2.writer import Writer

    start = int(motion.times_ns[0])
    with atomic_path(path) as tmp, tmp.open("wb") as stream:
        writer = Writer(stream, compression=CompressionType.LZ4)
        schema = writer.register_msgdef(ROS2_TF_MESSAGE, ROS2_TF_DEFINITION)
        static = {"transforms": [_transform(start, WORLD_FRAME, CAMERA_FRAME, motion.camera)]}
        writer.write_message(TF_STATIC_TOPIC, schema, static, start, start)
        for sequence, (index, t) in enumerate(enumerate(motion.times_ns.tolist())):
            poses = _frame_poses(motion, seen, index)
            if poses:
                message = {
                    "transforms": [_transform(t, CAMERA_FRAME, n, p) for n, p in poses.items()]
                }
                writer.write_message(TF_TOPIC, schema, message, t, t, sequence)
        writer.finish()  # type: ignore[no-untyped-call]


def _write_foundationpose(
    motion: HumanMotion, seen: Observation, folder: Path, scene: SceneFile
) -> None:
    objects = sorted(seen.positions)
    names = ["scene.yaml", "cam_K.txt", "cam_in_world.txt", *objects]
    camera = np.eye(4)
    camera[:3, :3] = rotation_matrices(np.asarray(motion.camera[1], float))
    camera[:3, 3] = motion.camera[0]
    with atomic_folder(folder, names) as stage:
        write_scene(scene, stage / "scene.yaml")
        np.savetxt(stage / "cam_K.txt", INTRINSICS)
        np.savetxt(stage / "cam_in_world.txt", camera)
        for name in objects:
            run = stage / name / "ob_in_cam"
            run.mkdir(parents=True)
            for index, t in enumerate(motion.times_ns.tolist()):
                if not seen.seen[name][index]:
                    continue
                matrix = np.eye(4)
                matrix[:3, :3] = rotation_matrices(seen.quaternions[name][index])
                matrix[:3, 3] = seen.positions[name][index]
                np.savetxt(run / f"{t}.txt", matrix)
