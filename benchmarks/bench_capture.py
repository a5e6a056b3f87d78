"""Frames per second of ArUco marker capture at 640×480, next to decoding and detection alone.

    .venv/bin/python benchmarks/bench_capture.py [--objects 3] [--seed 4] [--rate 10]

Records a kinematic stacking demo (``--objects`` blocks, ``--seed``) at ``--rate`` Hz, renders it
with :func:`dominfer.rollout.render.render_demo` (ArUco markers on five faces of every
block, four on the table, PNG frames), then prints the best of three times over all frames of:
decoding the PNGs (baseline 1), decoding and ``ArucoDetector.detectMarkers`` (baseline 2), and
the whole ``capture_aruco`` (decode, detect, sub-pixel edges, IPPE + LM fusion, filter, MCAP
write), each as frames per second and as a ratio to the baselines measured in this run.
Rendering is not timed.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import cv2

from dominfer.ingest.capture import capture_aruco, load_camera, load_markers
from dominfer.rollout.demonstrator import DemoConfig, record_demo
from dominfer.rollout.render import render_demo
from timing import best


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--objects", type=int, default=3)
    parser.add_argument("--seed", type=int, default=4)
    parser.add_argument("--rate", type=float, default=10.0)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        started = time.perf_counter()
        demo = record_demo(
            "stacking", args.objects, args.seed, folder / "sim.mcap", DemoConfig(rate_hz=args.rate)
        )
        rendered = render_demo(demo.path, folder / "render")
        frames = list(rendered.frames)
        print(
            f"{len(frames)} frames of {rendered.camera.width}×{rendered.camera.height}, "
            f"{len(rendered.markers)} markers (rendered in {time.perf_counter() - started:.1f} s)"
        )
        camera, layout = load_camera(rendered.camera_file), load_markers(rendered.markers_file)
        detector = cv2.aruco.ArucoDetector(
            cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, layout.dictionary)),
            cv2.aruco.DetectorParameters(),
        )

        def decode() -> None:
            for f in frames:
                cv2.imread(str(f), cv2.IMREAD_COLOR)

        def detect() -> None:
            for f in frames:
                image = cv2.imread(str(f), cv2.IMREAD_COLOR)
                detector.detectMarkers(cv2.cvtColor(image, cv2.COLOR_BGR2GRAY))

        out = folder / "capture.mcap"
        rows = [
            ("decode PNG (baseline 1)", best(decode)),
            ("decode + detectMarkers (baseline 2)", best(detect)),
            (
                "capture_aruco: the whole capture",
                best(lambda: capture_aruco(rendered.folder / "frames", camera, layout, out)),
            ),
        ]
    decode_s, detect_s = rows[0][1], rows[1][1]
    print(f"{'step':40s} {'best of 3 s':>11s} {'frames/s':>9s} {'× decode':>9s} {'× detect':>9s}")
    for name, seconds in rows:
        print(
            f"{name:40s} {seconds:11.3f} {len(frames) / seconds:9.1f} "
            f"{seconds / decode_s:9.2f} {seconds / detect_s:9.2f}"
        )


if __name__ == "__main__":
    main()
