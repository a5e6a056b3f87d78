"""The capture package runs on a machine without the simulator or a model loaded.

Its renderer of test data (:mod:`dominfer.rollout.render`) uses PyBullet; nothing else in
:mod:`dominfer.ingest` imports it.
"""

from __future__ import annotations

import subprocess
import sys


def test_capture_imports_neither_the_simulator_nor_torch() -> None:
    code = (
        "import sys\n"
        "import dominfer.ingest.capture as c\n"
        "from dominfer.ingest.capture import aruco, geometry, tracker, writer\n"
        "import dominfer.cli.capture\n"
        "import dominfer.ingest\n"
        "c.ArucoConfig()\n"
        "bad = [m for m in ('pybullet', 'torch', 'dominfer.sim', 'cv2', 'open3d', "
        "'dominfer.rollout.render') "
        "if m in sys.modules]\n"
        "assert not bad, bad\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, timeout=120)
