"""A simulated stacking demonstration and its rendered ArUco video, shared by the capture tests.

Stacking with 3 blocks, seed 4, recorded kinematically at 10 Hz (the blocks stand within 10 cm
of one another, so a 640×480 camera sees their 3.2 cm markers at about 30 pixels), rendered at
every second sample (5 Hz) by :func:`dominfer.rollout.render.render_demo`.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import polars as pl
import pytest

from dominfer.ingest.capture.rigid import pose_to_matrix, rotation_angle_deg
from dominfer.ingest.tables import IngestedLog
from dominfer.rollout.demonstrator import DemoConfig, DemoResult, record_demo
from dominfer.rollout.render import RenderedDemo, render_demo

TASK, OBJECTS, SEED, RATE_HZ, EVERY = "stacking", 3, 4, 10.0, 2


@dataclass(frozen=True)
class Rendered:
    """The demo, its rendering and the folder both live in."""

    demo: DemoResult
    render: RenderedDemo


def render_stacking(folder: Path, every: int = EVERY, depth: bool = False) -> Rendered:
    """Record the stacking demo into ``folder`` and render it (with depth images if asked)."""
    demo = record_demo(TASK, OBJECTS, SEED, folder / "sim.mcap", DemoConfig(rate_hz=RATE_HZ))
    return Rendered(demo, render_demo(demo.path, folder / "render", every=every, depth=depth))


@pytest.fixture(scope="session")
def rendered(tmp_path_factory: pytest.TempPathFactory) -> Rendered:
    return render_stacking(tmp_path_factory.mktemp("stacking"), depth=True)


@dataclass(frozen=True)
class Accuracy:
    """How captured poses compare with the ground truth on (object, frame) pairs whose markers
    are visible: ``errors`` are (mm, degrees) of each one posed; ``missing`` are not posed."""

    visible: int
    missing: int
    errors: np.ndarray

    def within(self, mm: float, deg: float) -> float:
        """The share of visible pairs posed within ``mm`` and ``deg``."""
        good = (self.errors[:, 0] <= mm) & (self.errors[:, 1] <= deg)
        return float(good.sum()) / self.visible


def accuracy(log: IngestedLog, render: RenderedDemo) -> Accuracy:
    """Compare a captured log read into the world frame with the renderer's ground truth."""
    errors = []
    missing = visible = 0
    table = log.poses
    for frame, t_ns in enumerate(render.times_ns):
        for name, truth in render.poses[frame].items():
            if not render.object_visible(frame, name):
                continue
            visible += 1
            rows = table.filter((pl.col("frame") == name) & (pl.col("t_ns") == t_ns))
            if rows.height == 0:
                missing += 1
                continue
            r = rows.row(0, named=True)
            got = pose_to_matrix(((r["x"], r["y"], r["z"]), (r["qx"], r["qy"], r["qz"], r["qw"])))
            want = pose_to_matrix(truth)
            errors.append(
                (
                    1000 * float(np.linalg.norm(got[:3, 3] - want[:3, 3])),
                    rotation_angle_deg(got, want),
                )
            )
    return Accuracy(visible, missing, np.asarray(errors).reshape(-1, 2))
