"""What a pose tracker makes of a generated human demonstration's true motion.

Poses in the camera frame, with Gaussian noise in position (millimetres, per axis) and
orientation (degrees, about a random axis), and frames lost in runs (occlusion by the hand),
more often while the object is handled. Longer occlusions on demand: the hand covering the object
it carries for the middle of each carry (``hide_carried``; all of it: the object is seen only
where it rests before and after), and resting objects hidden behind another for seconds
(``hide_resting_s``, ``hidden_resting``: from the moment another object's carry starts, as it
passes in front, while the hidden one rests). Fixtures are not tracked.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from dominfer.errors import SimError
from dominfer.logic.geometry import FloatArray, quaternion_multiply, rotation_matrices
from dominfer.rollout.human_motion import HumanMotion, problem_key

HAND_COVER_S = 0.3
"""How long the hand covers an object it grasps before the object leaves its place, and after
it lands (``TrackerConfig.hide_carried``)."""


SETTLED_S = 1.0
"""How long an object has rested, at least, when it is hidden behind another
(``TrackerConfig.hide_resting_s``): it is seen resting before it is hidden."""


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
    # Share of each carry, its middle, hidden by the hand that carries the object, in [0, 1]:
    # 1 hides all of it, from HAND_COVER_S before the object leaves its place to as long after
    # it lands (it is seen only where it rests before and after).
    hide_carried: float = 0.0
    # Seconds a resting object is hidden behind another: from the moment another object's carry
    # starts (it passes in front), cut short before the hidden one is handled itself; one that
    # rested for SETTLED_S at least before. 0: none.
    hide_resting_s: float = 0.0
    # How many resting objects are so hidden, each once, each behind a different carry.
    hidden_resting: int = 1

    def __post_init__(self) -> None:
        for name in ("noise_mm", "noise_deg", "drop_run_s", "handled_occlusion", "hide_resting_s"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise SimError(f"TrackerConfig.{name} must be a number >= 0, got {value!r}")
        if not 0.0 <= self.drop_rate < 1.0:
            raise SimError(f"TrackerConfig.drop_rate must lie in [0, 1), got {self.drop_rate}")
        if not 0.0 <= self.hide_carried <= 1.0:
            raise SimError(
                f"TrackerConfig.hide_carried must lie in [0, 1], got {self.hide_carried}"
            )
        count = self.hidden_resting
        if isinstance(count, bool) or not isinstance(count, int) or count < 0:
            raise SimError(f"TrackerConfig.hidden_resting must be an integer >= 0, got {count!r}")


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
    _hide_carried(motion, seen, cfg.hide_carried)
    if cfg.hide_resting_s > 0 and cfg.hidden_resting > 0:
        # a generator of its own: without these occlusions, the same frames as before
        occlusion = [*problem_key(problem), 31, round(1000 * cfg.hide_resting_s)]
        _hide_resting(motion, seen, cfg, np.random.default_rng(occlusion))
    return Observation(positions, quaternions, seen)


def _hide_carried(motion: HumanMotion, seen: dict[str, np.ndarray], share: float) -> None:
    """Hide in ``seen`` the middle ``share`` of every carry, seen as the hand covers it: from
    :data:`HAND_COVER_S` before the object leaves its place to as long after it lands."""
    if share <= 0:
        return
    times = motion.times_ns
    cover = round(HAND_COVER_S * 1e9)
    for move in motion.moves:
        if len(move.actions) < 2:  # a process in place: nothing is carried
            continue
        inside = np.flatnonzero((times >= move.start_ns - cover) & (times <= move.end_ns + cover))
        keep = round(len(inside) * (1.0 - share) / 2)
        seen[move.object][inside[keep : len(inside) - keep]] = False


def _hide_resting(
    motion: HumanMotion, seen: dict[str, np.ndarray], cfg: TrackerConfig, rng: np.random.Generator
) -> None:
    """Hide ``cfg.hidden_resting`` resting objects, each for ``cfg.hide_resting_s`` from the
    start of another object's carry, while it rests (see the module docstring)."""
    times = motion.times_ns
    length = round(cfg.hide_resting_s * 1e9)
    pairs = [
        (name, k)
        for k, move in enumerate(motion.moves)
        for name in sorted(seen)
        if name != move.object and len(move.actions) == 2
    ]
    order = rng.permutation(len(pairs))
    used_objects: set[str] = set()
    used_moves: set[int] = set()
    for i in order:
        if len(used_objects) >= cfg.hidden_resting:
            break
        name, k = pairs[int(i)]
        if name in used_objects or k in used_moves:
            continue
        start = motion.moves[k].start_ns
        before = (times >= start - round(SETTLED_S * 1e9)) & (times < start)
        if motion.handled[name][before].any():  # it has not been resting long: no rest to hide
            continue
        span = np.flatnonzero((times >= start) & (times < start + length))
        handled = np.flatnonzero(motion.handled[name][span])
        if len(handled):  # the person takes it up: seen from then on
            span = span[: handled[0]]
        if not len(span):
            continue
        seen[name][span] = False
        used_objects.add(name)
        used_moves.add(k)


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
