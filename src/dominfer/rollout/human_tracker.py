"""What a pose tracker makes of a generated human demonstration's true motion.

Poses in the camera frame, with Gaussian noise in position (millimetres, per axis) and
orientation (degrees, about a random axis), and frames lost in runs (occlusion by the hand),
more often while the object is handled. Fixtures are not tracked.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from dominfer.errors import SimError
from dominfer.logic.geometry import FloatArray, quaternion_multiply, rotation_matrices
from dominfer.rollout.human_motion import HumanMotion, problem_key


@dataclass(frozen=True)
class TrackerConfig:
    """What the pose tracker does to the true poses."""

    # Standard deviation of the position noise per axis, millimetres.
    noise_mm: float = 2.0
    # Standard deviation of the orientation noise (angle about a random axis), degrees.
    noise_deg: float = 2.0
    # Share of an object's frames the tracker loses (occluded by the hand), in [0, 1).
    drop_rate: float = 0.05
    # Mean length of a run of lost frames, seconds.
    drop_run_s: float = 0.2
    # How much likelier a lost run starts while the object is in the hand than while it rests.
    handled_occlusion: float = 3.0

    def __post_init__(self) -> None:
        for name in ("noise_mm", "noise_deg", "drop_run_s", "handled_occlusion"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise SimError(f"TrackerConfig.{name} must be a number >= 0, got {value!r}")
        if not 0.0 <= self.drop_rate < 1.0:
            raise SimError(f"TrackerConfig.drop_rate must lie in [0, 1), got {self.drop_rate}")


@dataclass(frozen=True)
class Observation:
    """The tracker's view of a motion: per object, the camera-frame poses (F, 3) and (F, 4) and
    which frames it reported (F,)."""

    positions: dict[str, FloatArray]
    quaternions: dict[str, FloatArray]
    seen: dict[str, np.ndarray]


def track(motion: HumanMotion, config: TrackerConfig | None = None) -> Observation:
    """What a tracker with ``config`` reports of ``motion``: noisy poses in the camera frame and
    runs of lost frames (see the module docstring); deterministic for a motion and config."""
    cfg = config or TrackerConfig()
    problem = motion.problem
    key = [*problem_key(problem), 29]
    key += [round(1000 * v) for v in (cfg.noise_mm, cfg.noise_deg, cfg.drop_rate, cfg.drop_run_s)]
    rng = np.random.default_rng(key)
    cam_p = np.asarray(motion.camera[0], float)
    cam_r = rotation_matrices(np.asarray(motion.camera[1], float))
    positions, quaternions, seen = {}, {}, {}
    for name in sorted(motion.positions):
        world_p, world_q = motion.positions[name], motion.quaternions[name]
        count = len(world_p)
        local = (world_p - cam_p) @ cam_r  # camera-frame positions
        local = local + rng.normal(0.0, cfg.noise_mm * 1e-3, local.shape)
        inverse = np.array([*(-np.asarray(motion.camera[1][:3])), motion.camera[1][3]])
        q = quaternion_multiply(inverse, world_q)
        if cfg.noise_deg > 0:
            axes = rng.normal(size=(count, 3))
            axes /= np.linalg.norm(axes, axis=1, keepdims=True)
            angles = np.radians(rng.normal(0.0, cfg.noise_deg, count))
            noise = np.concatenate(
                [axes * np.sin(angles / 2)[:, None], np.cos(angles / 2)[:, None]], axis=1
            )
            q = quaternion_multiply(noise, q)
        positions[name] = local
        quaternions[name] = q / np.linalg.norm(q, axis=1, keepdims=True)
        seen[name] = _visible(count, motion.handled[name], cfg, motion_rate(motion), rng)
    return Observation(positions, quaternions, seen)


def motion_rate(motion: HumanMotion) -> float:
    """Frames per second of a motion."""
    if len(motion.times_ns) < 2:
        return 30.0
    return 1e9 / float(motion.times_ns[1] - motion.times_ns[0])


def _visible(
    count: int, handled: np.ndarray, cfg: TrackerConfig, rate: float, rng: np.random.Generator
) -> np.ndarray:
    """(F,) frames the tracker reports: lost runs of geometric length (mean ``drop_run_s``)
    start where the hand is likelier, until ``drop_rate`` of the frames are lost."""
    seen = np.ones(count, dtype=bool)
    target = round(cfg.drop_rate * count)
    if target == 0:
        return seen
    mean = max(1.0, cfg.drop_run_s * rate)
    weights = np.where(handled, cfg.handled_occlusion, 1.0)
    weights = weights / weights.sum()
    lost = 0
    for _ in range(100 * count):
        if lost >= target:
            break
        start = int(rng.choice(count, p=weights))
        length = min(int(rng.geometric(1.0 / mean)), target - lost)
        stop = min(count, start + length)
        lost += int(seen[start:stop].sum())
        seen[start:stop] = False
    return seen
