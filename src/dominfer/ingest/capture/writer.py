"""Write a captured demonstration as a dominfer MCAP log (the format of :mod:`dominfer.log_format`).

Object poses go on ``/tf`` as Foxglove ``FrameTransforms`` in protobuf (parent ``world``),
fixed transforms (the camera found from the world markers, fixtures) on ``/tf_static``, the
scene in the ``dominfer.scene`` metadata record, and, if asked, the camera's images on
``/camera/image`` as ``foxglove.CompressedImage`` with its calibration on
``/camera/calibration`` (``foxglove.CameraCalibration``), so a viewer shows what the camera saw.
There is no ``/actions`` topic: a human demonstration is segmented by ingest.

It is a :class:`~dominfer.log_writer.LogWriter`, like the simulator's recorder: the file is
written under a temporary name and moved into place only when the ``with`` block ends without an
exception.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

from dominfer.errors import IngestError
from dominfer.ingest.capture.camera import Camera
from dominfer.log_format import WORLD_FRAME, PoseLike, SceneInfo
from dominfer.log_writer import LogWriter

IMAGE_TOPIC = "/camera/image"
CALIBRATION_TOPIC = "/camera/calibration"
CAMERA_FRAME = "camera"
CAPTURE_METADATA = "dominfer.capture"
"""Metadata record with how the log was captured (method, source)."""


class CaptureWriter(LogWriter):
    """Writes one captured recording to ``path``, atomically, as a context manager; bad values
    given to it are :class:`IngestError`. ``metadata`` becomes the ``dominfer.capture`` record."""

    error = IngestError

    def __init__(
        self,
        path: str | Path,
        scene: SceneInfo,
        *,
        recording_id: str | None = None,
        metadata: Mapping[str, str] | None = None,
    ) -> None:
        records = {CAPTURE_METADATA: dict(metadata)} if metadata else None
        super().__init__(path, scene, recording_id=recording_id, metadata=records)

    def write_poses(
        self, t_ns: int, poses: Mapping[str, PoseLike], parent: str = WORLD_FRAME
    ) -> None:
        """One ``/tf`` message of the objects seen at ``t_ns``; a frame where none was seen
        writes nothing (poses are left out, never invented)."""
        if poses:
            super().write_poses(t_ns, poses, parent)

    def write_image(self, t_ns: int, data: bytes, image_format: str = "jpeg") -> None:
        """One ``foxglove.CompressedImage`` on ``/camera/image`` (frame ``camera``)."""
        from foxglove_schemas_protobuf.CompressedImage_pb2 import CompressedImage

        message = CompressedImage(frame_id=CAMERA_FRAME, data=data, format=image_format)
        message.timestamp.FromNanoseconds(t_ns)
        self.write_protobuf(IMAGE_TOPIC, t_ns, message)

    def write_calibration(self, t_ns: int, camera: Camera) -> None:
        """One ``foxglove.CameraCalibration`` on ``/camera/calibration`` (frame ``camera``)."""
        from foxglove_schemas_protobuf.CameraCalibration_pb2 import CameraCalibration

        k = camera.matrix
        projection = [k[0, 0], k[0, 1], k[0, 2], 0.0, 0.0, k[1, 1], k[1, 2], 0.0, 0, 0, 1, 0]
        message = CameraCalibration(
            frame_id=CAMERA_FRAME,
            width=camera.width,
            height=camera.height,
            distortion_model="plumb_bob",
            D=camera.distortion.tolist(),
            K=k.reshape(-1).tolist(),
            R=[1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
            P=[float(v) for v in projection],
        )
        message.timestamp.FromNanoseconds(t_ns)
        self.write_protobuf(CALIBRATION_TOPIC, t_ns, message)


__all__ = ["CALIBRATION_TOPIC", "CAMERA_FRAME", "CAPTURE_METADATA", "IMAGE_TOPIC", "CaptureWriter"]
