"""Write a captured demonstration as a dominfer MCAP log (the format of :mod:`dominfer.log_format`).

Object poses go on ``/tf`` as Foxglove ``FrameTransforms`` in protobuf (parent ``world``),
fixed transforms (the camera found from the world markers, fixtures) on ``/tf_static``, the
scene in the ``dominfer.scene`` metadata record, and, if asked, the camera's images on
``/camera/image`` as ``foxglove.CompressedImage`` with its calibration on
``/camera/calibration`` (``foxglove.CameraCalibration``), so a viewer shows what the camera saw.
There is no ``/actions`` topic: a human demonstration is segmented by ingest.

Like the simulator's recorder, the file is written under a temporary name and moved into place
only when the ``with`` block ends without an exception.
"""

from __future__ import annotations

import importlib.util
from collections.abc import Mapping
from contextlib import ExitStack
from pathlib import Path
from types import TracebackType
from typing import IO, Any

from dominfer import __version__
from dominfer.atomic import atomic_path
from dominfer.errors import IngestError
from dominfer.ingest.capture.camera import Camera
from dominfer.log_format import (
    PROTOBUF_ENCODING,
    RECORDING_METADATA,
    SCENE_METADATA,
    TF_STATIC_TOPIC,
    TF_TOPIC,
    WORLD_FRAME,
    PoseLike,
    SceneInfo,
    encode_frame_transforms,
)

IMAGE_TOPIC = "/camera/image"
CALIBRATION_TOPIC = "/camera/calibration"
CAMERA_FRAME = "camera"
CAPTURE_METADATA = "dominfer.capture"
"""Metadata record with how the log was captured (method, source, counts)."""


class CaptureWriter:
    """Writes one captured recording to ``path``, atomically, as a context manager."""

    def __init__(
        self,
        path: str | Path,
        scene: SceneInfo,
        *,
        recording_id: str | None = None,
        metadata: Mapping[str, str] | None = None,
    ) -> None:
        self.path = Path(path)
        self.scene = scene
        self.recording_id = recording_id
        self.metadata = dict(metadata or {})
        self._frames = frozenset(scene.names)
        self._stack: ExitStack | None = None
        self._writer: Any = None
        self._channels: dict[str, int] = {}
        self._schemas: dict[str, int] = {}
        self._last: dict[str, int] = {}
        self.counts: dict[str, int] = {}

    def __enter__(self) -> CaptureWriter:
        from mcap.writer import CompressionType, Writer

        compression = (
            CompressionType.ZSTD
            if importlib.util.find_spec("zstandard") is not None
            else CompressionType.LZ4
            if importlib.util.find_spec("lz4") is not None
            else CompressionType.NONE
        )
        stack = ExitStack()
        try:
            tmp = stack.enter_context(atomic_path(self.path))
            stream: IO[bytes] = stack.enter_context(tmp.open("wb"))
            writer = Writer(stream, compression=compression)
            writer.start(profile="", library=f"dominfer/{__version__}")
            writer.add_metadata(SCENE_METADATA, self.scene.to_metadata())
            recording = {"application_id": "dominfer"}
            if self.recording_id is not None:
                recording["recording_id"] = self.recording_id
            writer.add_metadata(RECORDING_METADATA, recording)
        except BaseException as failure:
            stack.__exit__(type(failure), failure, failure.__traceback__)
            raise
        self._stack, self._writer = stack, writer
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        stack, writer = self._stack, self._writer
        self._stack = self._writer = None
        if stack is None:
            return
        if exc is None:
            try:
                if self.metadata:
                    writer.add_metadata(CAPTURE_METADATA, self.metadata)
                writer.finish()
            except BaseException as failure:
                stack.__exit__(type(failure), failure, failure.__traceback__)
                raise
        stack.__exit__(exc_type, exc, tb)

    # --- messages ----------------------------------------------------------------------------

    def write_poses(
        self, t_ns: int, poses: Mapping[str, PoseLike], parent: str = WORLD_FRAME
    ) -> None:
        """One ``/tf`` message: scene objects' poses in frame ``parent`` (the world, or the
        camera whose own pose is on ``/tf_static``) at ``t_ns``."""
        unknown = sorted(set(poses) - self._frames)
        if unknown:
            raise IngestError(
                f"{self.path}: pose of {', '.join(unknown)}, which the scene does not list "
                f"(objects: {', '.join(sorted(self._frames))})"
            )
        if poses:
            self._transforms(TF_TOPIC, t_ns, poses, parent)

    def write_static(
        self, t_ns: int, child: str, pose: PoseLike, parent: str = WORLD_FRAME
    ) -> None:
        """One ``/tf_static`` message: ``child``'s fixed pose in ``parent``."""
        self._transforms(TF_STATIC_TOPIC, t_ns, {child: pose}, parent)

    def write_image(self, t_ns: int, data: bytes, image_format: str = "jpeg") -> None:
        """One ``foxglove.CompressedImage`` on ``/camera/image`` (frame ``camera``)."""
        from foxglove_schemas_protobuf.CompressedImage_pb2 import CompressedImage

        message = CompressedImage(frame_id=CAMERA_FRAME, data=data, format=image_format)
        message.timestamp.FromNanoseconds(t_ns)
        self._add(IMAGE_TOPIC, t_ns, message)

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
        self._add(CALIBRATION_TOPIC, t_ns, message)

    # --- internals ---------------------------------------------------------------------------

    def _transforms(
        self, topic: str, t_ns: int, poses: Mapping[str, PoseLike], parent: str
    ) -> None:
        self._add(topic, t_ns, encode_frame_transforms(t_ns, poses, parent))

    def _add(self, topic: str, t_ns: int, message: Any) -> None:
        writer = self._writer
        if writer is None:
            raise IngestError(f"{self.path}: the capture writer is not open (use it in a `with`)")
        if t_ns < self._last.get(topic, 0):
            raise IngestError(
                f"{self.path}: {topic} goes back in time, to {t_ns} ns after {self._last[topic]} ns"
            )
        name = message.DESCRIPTOR.full_name
        schema = self._schemas.get(name)
        if schema is None:
            from mcap_protobuf.schema import register_schema

            schema = self._schemas[name] = register_schema(writer, type(message))
        channel = self._channels.get(topic)
        if channel is None:
            channel = self._channels[topic] = writer.register_channel(
                topic=topic, message_encoding=PROTOBUF_ENCODING, schema_id=schema
            )
        count = self.counts.get(topic, 0)
        writer.add_message(
            channel_id=channel,
            log_time=t_ns,
            publish_time=t_ns,
            data=message.SerializeToString(),
            sequence=count,
        )
        self.counts[topic] = count + 1
        self._last[topic] = t_ns
