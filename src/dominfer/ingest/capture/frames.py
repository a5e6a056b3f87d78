"""The images of a capture: a video file, or a folder of frames, each with its time.

A video's frames are timed by their index and the video's frame rate (or ``fps`` when given).
A folder's images (.png, .jpg, .jpeg, .bmp, .tif, .tiff) are taken in name order; their times
come from ``timestamps.txt`` in the folder (one integer nanosecond per line, one line per image,
as a recorder writes it) or, without it, from their index and ``fps`` (default 30).
"""

from __future__ import annotations

import itertools
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from dominfer.errors import IngestError

IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff")
TIMESTAMPS_FILE = "timestamps.txt"
DEFAULT_FPS = 30.0


@dataclass(frozen=True)
class Frame:
    """One image: its index, time (integer nanoseconds), name (file or ``video#index``) and
    pixels (BGR, ``(height, width, 3)`` uint8)."""

    index: int
    t_ns: int
    name: str
    image: NDArray[np.uint8]


class FrameSource:
    """The frames of a video or a folder, read one at a time (``len`` is the frame count)."""

    def __init__(self, path: str | Path, fps: float | None = None) -> None:
        import cv2

        self.path = Path(path)
        if fps is not None and not (fps > 0 and np.isfinite(fps)):
            raise IngestError(f"fps must be a positive number, got {fps}")
        self._files: list[Path] = []
        self._times: list[int] = []
        if self.path.is_dir():
            self._files = sorted(
                f for f in self.path.iterdir() if f.suffix.lower() in IMAGE_SUFFIXES
            )
            if not self._files:
                raise IngestError(
                    f"{self.path}: no images in the folder (looked for {', '.join(IMAGE_SUFFIXES)})"
                )
            stamps = self.path / TIMESTAMPS_FILE
            if stamps.is_file() and fps is None:
                self._times = _read_timestamps(stamps, len(self._files))
            else:
                rate = fps or DEFAULT_FPS
                self._times = [round(i * 1e9 / rate) for i in range(len(self._files))]
            self.fps = fps or DEFAULT_FPS
            self._count = len(self._files)
        elif self.path.is_file():
            capture = cv2.VideoCapture(str(self.path))
            try:
                if not capture.isOpened():
                    raise IngestError(
                        f"{self.path}: not a video OpenCV can read (is it a video file? "
                        "convert it with `ffmpeg -i IN -c:v ffv1 OUT.avi`, or pass a folder "
                        "of frames)"
                    )
                count = int(capture.get(cv2.CAP_PROP_FRAME_COUNT))
                rate = float(capture.get(cv2.CAP_PROP_FPS))
            finally:
                capture.release()
            self.fps = fps or (rate if rate > 0 else DEFAULT_FPS)
            self._count = max(count, 0)
        else:
            raise IngestError(f"{self.path}: no such video or folder of frames")

    def __len__(self) -> int:
        return self._count

    def __iter__(self) -> Iterator[Frame]:
        import cv2

        if self._files:
            for i, file in enumerate(self._files):
                image = cv2.imread(str(file), cv2.IMREAD_COLOR)
                if image is None:
                    raise IngestError(f"{file}: not an image OpenCV can read")
                yield Frame(i, self._times[i], file.name, np.asarray(image, dtype=np.uint8))
            return
        capture: Any = cv2.VideoCapture(str(self.path))
        try:
            index = 0
            while True:
                ok, image = capture.read()
                if not ok:
                    break
                yield Frame(
                    index,
                    round(index * 1e9 / self.fps),
                    f"{self.path.name}#{index}",
                    np.asarray(image, dtype=np.uint8),
                )
                index += 1
        finally:
            capture.release()
        if index == 0:
            raise IngestError(f"{self.path}: the video has no frame OpenCV can decode")


def _read_timestamps(path: Path, count: int) -> list[int]:
    lines = [line.strip() for line in path.read_text(encoding="utf-8").splitlines()]
    lines = [line for line in lines if line and not line.startswith("#")]
    if len(lines) != count:
        raise IngestError(
            f"{path}: {len(lines)} timestamps for {count} images; give one integer nanosecond "
            "per image, in name order"
        )
    times = []
    for number, line in enumerate(lines, 1):
        try:
            times.append(int(line))
        except ValueError:
            raise IngestError(
                f"{path}:{number}: {line!r} is not an integer number of nanoseconds"
            ) from None
    if any(b <= a for a, b in itertools.pairwise(times)):
        raise IngestError(f"{path}: the timestamps must increase from line to line")
    if times[0] < 0:
        raise IngestError(f"{path}: timestamps must not be negative")
    return times
