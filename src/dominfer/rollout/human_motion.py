"""How a hand moves the objects of a generated human demonstration.

Each move of :mod:`dominfer.rollout.human_plan` (a grasp with the release that follows it)
becomes a hand-like path of the object alone: lifted straight up until it clears everything (so
a disk leaves its peg), carried along an arc at a height above the scene with a tilt and a
wobble (tremor), lowered onto its place, at an uneven speed (a minimum-jerk profile with a
random time warp), sometimes with a hesitation in mid-air. Between moves the person pauses
0.3–2 s, or now and then lifts the next object right as the last one lands. Washing and cooking
leave the object where it is, scrubbed in place in the sink, while its property (dirt,
temperature) ramps. The robot's own motion is never used.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from dominfer.errors import SimError
from dominfer.ingest.capture.rigid import matrix_to_quaternion
from dominfer.log_format import SceneInfo
from dominfer.logic.action import GroundAction
from dominfer.logic.geometry import ArrayPose, FloatArray, Pose, quaternion_multiply
from dominfer.logic.object_models import PEG_HEIGHT
from dominfer.logic.task_problem import TaskProblem
from dominfer.rollout.demonstrator import scene_info
from dominfer.rollout.human_plan import Placements, changed_property, grasps, releases

START_NS = 1_700_000_000 * 10**9
"""The recording's first time stamp: a real clock, as a tracker's frames are stamped."""


def _look_at(eye: tuple[float, float, float], target: tuple[float, float, float]) -> Pose:
    """The pose of an OpenCV camera (x right, y down, z forward) at ``eye`` looking at
    ``target`` with the world's z up in the image."""
    forward = np.subtract(target, eye).astype(np.float64)
    forward /= np.linalg.norm(forward)
    right = np.cross(forward, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    down = np.cross(forward, right)
    rotation = np.column_stack([right, down, forward])
    x, y, z = (float(v) for v in eye)
    qx, qy, qz, qw = matrix_to_quaternion(rotation)
    return (x, y, z), (qx, qy, qz, qw)


@dataclass(frozen=True)
class MotionConfig:
    """How the person moves, and the camera and clock of the recording."""

    # Frames per second of the tracker.
    rate_hz: float = 30.0
    # Seconds of still scene before the first and after the last move.
    idle_s: float = 1.0
    # Pause between two moves, seconds (drawn uniformly).
    pause_s: tuple[float, float] = (0.3, 2.0)
    # Chance that the next object is lifted right as the last one lands (0–0.15 s later).
    close_moves: float = 0.2
    # Height the object is carried above what it must clear, metres (drawn uniformly).
    lift_m: tuple[float, float] = (0.05, 0.12)
    # Mean speed along the path, m/s (drawn uniformly per move).
    speed_m_s: tuple[float, float] = (0.25, 0.5)
    # Largest tilt of the object in the hand, degrees.
    tilt_deg: float = 20.0
    # Amplitude of the hand's tremor while carrying, millimetres (and a tenth as many degrees).
    wobble_mm: float = 3.0
    # Chance of a hesitation in mid-air (0.2–0.6 s) during a move.
    hesitate: float = 0.15
    # How long washing or cooking takes, seconds (drawn uniformly).
    process_s: tuple[float, float] = (2.0, 4.0)
    # Amplitude of scrubbing an object in place while it is washed, millimetres.
    scrub_mm: float = 3.0
    # The camera's pose in the world (OpenCV frame: x right, y down, z forward).
    camera: Pose = field(default_factory=lambda: _look_at((1.25, 0.0, 0.8), (0.55, 0.0, 0.0)))

    def __post_init__(self) -> None:
        if not (self.rate_hz > 0 and math.isfinite(self.rate_hz)):
            raise SimError(f"rate_hz must be a positive number, got {self.rate_hz}")
        for name in ("pause_s", "lift_m", "speed_m_s", "process_s"):
            low, high = getattr(self, name)
            if not 0 <= low <= high or (name == "speed_m_s" and low <= 0):
                raise SimError(f"{name} must be a range (low, high) with 0 <= low <= high")
        for name in ("close_moves", "hesitate"):
            if not 0.0 <= getattr(self, name) <= 1.0:
                raise SimError(f"{name} is a probability in [0, 1], got {getattr(self, name)}")


@dataclass(frozen=True)
class Move:
    """One thing the person does: the steps it shows (a grasp and a release, or a process), the
    object, and when it happens: ``start_ns`` as the object leaves its place (or the process
    starts), ``end_ns`` as it lands (or the process ends)."""

    actions: tuple[GroundAction, ...]
    object: str
    start_ns: int
    end_ns: int


@dataclass(frozen=True)
class HumanMotion:
    """The true motion of a human demonstration, frame by frame, before the tracker.

    ``times_ns`` (F,); ``positions[name]`` (F, 3) and ``quaternions[name]`` (F, 4, xyzw) of each
    movable object in the world; ``handled[name]`` (F,) whether the hand is at it;
    ``properties[name][key]`` (F,) its property values.
    """

    placements: Placements
    moves: tuple[Move, ...]
    times_ns: np.ndarray
    positions: dict[str, FloatArray]
    quaternions: dict[str, FloatArray]
    handled: dict[str, np.ndarray]
    properties: dict[str, dict[str, FloatArray]]
    camera: Pose

    @property
    def problem(self) -> TaskProblem:
        """The problem shown."""
        return self.placements.problem

    @property
    def actions(self) -> tuple[GroundAction, ...]:
        """The ground truth: every step shown, in order."""
        return tuple(a for m in self.moves for a in m.actions)

    def scene_info(self) -> SceneInfo:
        """The scene of the recording (objects, task and seed)."""
        return scene_info(self.problem, {"source": "dominfer human generator"})

    def fixture_poses(self) -> dict[str, Pose]:
        """The world pose of every fixture (nothing tracks them)."""
        return {o.name: (o.position, o.quaternion) for o in self.problem.objects if o.fixture}


Still = Literal["initial", "final"]
STILLS: tuple[Still, ...] = ("initial", "final")


def synthesize(
    placements: Placements, config: MotionConfig | None = None, *, still: Still | None = None
) -> HumanMotion:
    """The hand-like motion of ``placements`` (see the module docstring); deterministic for a
    problem and config. With ``still``, no motion: the scene stands still in its initial or its
    final state for twice ``idle_s`` (as a photo of the start or the goal would show it)."""
    cfg = config or MotionConfig()
    problem = placements.problem
    rng = np.random.default_rng([*problem_key(problem), 23])
    period = 1e9 / cfg.rate_hz
    names = [o.name for o in problem.movables]
    pose = {
        o.name: (np.asarray(o.position, float), np.asarray(o.quaternion, float))
        for o in problem.movables
    }
    props = {o.name: dict(o.properties) for o in problem.objects if o.properties}
    # one entry per frame: every movable's pose, the objects in the hand, the properties
    frames: list[tuple[dict[str, ArrayPose], set[str], dict[str, dict[str, float]]]] = []

    def hold(seconds: float) -> None:
        for _ in range(max(0, round(seconds * cfg.rate_hz))):
            frames.append(({n: pose[n] for n in names}, set(), _copy(props)))

    moves: list[Move] = []
    steps = list(placements.steps)
    if still is not None:
        for step in steps if still == "final" else []:
            for name, (position, quaternion) in step.after.items():
                pose[name] = (np.asarray(position), np.asarray(quaternion))
            for name, values in step.properties_after.items():
                props.setdefault(name, {}).update(values)
        steps = []
        hold(cfg.idle_s)
    hold(cfg.idle_s)
    i = 0
    grasping, releasing = grasps(), releases()
    while i < len(steps):
        step = steps[i]
        if i:
            close = rng.random() < cfg.close_moves
            hold(rng.uniform(0.0, 0.15) if close else rng.uniform(*cfg.pause_s))
        key = changed_property(step)
        if step.action.name in grasping:
            if i + 1 >= len(steps) or steps[i + 1].action.name not in releasing:
                raise SimError(f"{step.action} is not followed by a release in the plan")
            release = steps[i + 1]
            name = step.action.objects[0]
            start = len(frames)
            path = _carry(name, pose, release.after[name], problem, cfg, rng)
            for p, q in path:
                frames.append(({**{n: pose[n] for n in names}, name: (p, q)}, {name}, _copy(props)))
            pose[name] = (np.asarray(release.after[name][0]), np.asarray(release.after[name][1]))
            frames.append(({n: pose[n] for n in names}, set(), _copy(props)))
            moves.append(
                Move(
                    (step.action, release.action),
                    name,
                    _ns(start, period),
                    _ns(len(frames) - 1, period),
                )
            )
            i += 2
        elif key is not None:
            name = step.action.objects[0]
            begin = props.get(name, {}).get(key, 0.0)
            end = step.properties_after.get(name, {}).get(key, begin)
            start = len(frames)
            for p, q, value in _process(pose[name], begin, end, step.action.name, cfg, rng):
                props.setdefault(name, {})[key] = value
                frames.append(({**{n: pose[n] for n in names}, name: (p, q)}, set(), _copy(props)))
            props[name][key] = end
            moves.append(Move((step.action,), name, _ns(start, period), _ns(len(frames), period)))
            i += 1
        else:
            raise SimError(f"a hand cannot show {step.action} (a step of a held tool)")
    hold(cfg.idle_s)
    count = len(frames)
    times = START_NS + np.round(np.arange(count) * period).astype(np.int64)
    positions = {n: np.array([f[0][n][0] for f in frames]) for n in names}
    quaternions = {n: np.array([f[0][n][1] for f in frames]) for n in names}
    handled = {n: np.array([n in f[1] for f in frames]) for n in names}
    keys = {(n, k) for f in frames for n, ps in f[2].items() for k in ps}
    properties: dict[str, dict[str, FloatArray]] = {}
    for n, k in sorted(keys):
        properties.setdefault(n, {})[k] = np.array([f[2].get(n, {}).get(k, np.nan) for f in frames])
    shifted = tuple(
        Move(m.actions, m.object, START_NS + m.start_ns, START_NS + m.end_ns) for m in moves
    )
    return HumanMotion(
        placements, shifted, times, positions, quaternions, handled, properties, cfg.camera
    )


def _ns(frame: int, period: float) -> int:
    return round(frame * period)


def _copy(props: dict[str, dict[str, float]]) -> dict[str, dict[str, float]]:
    return {n: dict(p) for n, p in props.items()}


def problem_key(problem: TaskProblem) -> list[int]:
    """Integers that name ``problem`` in random seeds: its seed, object count and task."""
    return [
        problem.seed,
        problem.n_objects,
        sum((i + 1) * ord(c) for i, c in enumerate(problem.task)),
    ]


def _tops(pose: dict[str, ArrayPose], problem: TaskProblem, moving: str) -> float:
    """The highest point the carried object must clear: every other object's top, a peg's
    stick included."""
    top = 0.0
    for o in problem.objects:
        if o.name == moving or o.type == "table":
            continue
        z = (pose[o.name][0][2] if o.name in pose else o.position[2]) + o.size[2] / 2
        if o.type == "peg":
            z += PEG_HEIGHT
        top = max(top, float(z))
    return top


def _carry(
    name: str,
    pose: dict[str, ArrayPose],
    target: Pose,
    problem: TaskProblem,
    cfg: MotionConfig,
    rng: np.random.Generator,
) -> list[tuple[FloatArray, FloatArray]]:
    """The frames of one move of ``name`` from its pose to ``target`` (the last one excluded)."""
    a, qa = pose[name]
    b, qb = np.asarray(target[0], float), np.asarray(target[1], float)
    half = problem.object(name).size[2] / 2
    clear = _tops(pose, problem, name) + half + 0.015
    lift = rng.uniform(*cfg.lift_m)
    up_a = max(clear, a[2] + 0.5 * lift)
    up_b = max(clear, b[2] + 0.5 * lift)
    high = max(up_a, up_b) + rng.uniform(0.3, 1.0) * lift
    across = b[:2] - a[:2]
    side = np.array([-across[1], across[0]]) / max(float(np.linalg.norm(across)), 1e-9)
    middle = (a[:2] + b[:2]) / 2 + side * rng.uniform(-0.05, 0.05)
    waypoints = np.array(
        [a, [a[0], a[1], up_a], [middle[0], middle[1], high], [b[0], b[1], up_b], b]
    )
    dense = _smooth_path(waypoints)
    length = float(np.sum(np.linalg.norm(np.diff(dense, axis=0), axis=1)))
    duration = max(0.8, length / rng.uniform(*cfg.speed_m_s) + 0.3)
    frames = max(3, round(duration * cfg.rate_hz))
    tau = np.arange(frames) / frames
    k = int(rng.integers(1, 3))
    warp = rng.uniform(-0.6, 0.6)
    tau = tau - warp / (2 * math.pi * k) * np.sin(2 * math.pi * k * tau)  # uneven speed
    s = 10 * tau**3 - 15 * tau**4 + 6 * tau**5
    if rng.random() < cfg.hesitate:  # a pause in mid-air: the same s for a while
        at = int(frames * rng.uniform(0.35, 0.65))
        s = np.concatenate(
            [s[:at], np.full(round(rng.uniform(0.2, 0.6) * cfg.rate_hz), s[at]), s[at:]]
        )
    arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(dense, axis=0), axis=1))])
    arc /= max(arc[-1], 1e-12)
    positions = np.stack([np.interp(s, arc, dense[:, j]) for j in range(3)], axis=1)
    time = np.arange(len(s)) / cfg.rate_hz
    envelope = np.sqrt(np.clip(np.sin(np.pi * s), 0.0, 1.0))
    tremor = np.stack(
        [
            np.sin(2 * math.pi * rng.uniform(2.0, 6.0) * time + rng.uniform(0, 2 * math.pi))
            for _ in range(3)
        ],
        axis=1,
    )
    positions = positions + cfg.wobble_mm * 1e-3 * envelope[:, None] * tremor
    axis = rng.normal(size=2)
    axis = np.array([axis[0], axis[1], 0.0]) / max(float(np.linalg.norm(axis)), 1e-9)
    tilt = math.radians(cfg.tilt_deg) * rng.uniform(0.3, 1.0) * np.sin(np.pi * s)
    shake = math.radians(cfg.wobble_mm / 10) * envelope * tremor[:, 0]
    out = []
    for j in range(len(s)):
        q = _slerp(qa, qb, float(s[j]))
        q = quaternion_multiply(_axis_angle(axis, float(tilt[j] + shake[j])), q)
        out.append((positions[j], q / np.linalg.norm(q)))
    return out


def _smooth_path(waypoints: FloatArray, samples: int = 400) -> FloatArray:
    """A dense path through ``waypoints`` with its corners rounded (a moving average of the
    polyline, its ends kept)."""
    seg = np.linalg.norm(np.diff(waypoints, axis=0), axis=1)
    arc = np.concatenate([[0.0], np.cumsum(seg)])
    grid = np.linspace(0.0, arc[-1], samples)
    line = np.stack([np.interp(grid, arc, waypoints[:, j]) for j in range(3)], axis=1)
    width = max(1, samples // 10)
    padded = np.concatenate([np.repeat(line[:1], width, 0), line, np.repeat(line[-1:], width, 0)])
    kernel = np.ones(2 * width + 1) / (2 * width + 1)
    smooth = np.stack(
        [np.convolve(padded[:, j], kernel, mode="same")[width:-width] for j in range(3)], axis=1
    )
    # the ends must stay where the object rests; blend the smoothing in over the first and
    # last tenth so the object leaves and reaches its place straight up and down
    blend = np.clip(np.minimum(grid, arc[-1] - grid) / max(arc[-1] * 0.1, 1e-12), 0.0, 1.0)
    result: FloatArray = line + (smooth - line) * blend[:, None]
    return result


def _process(
    pose: tuple[FloatArray, FloatArray],
    begin: float,
    end: float,
    action: str,
    cfg: MotionConfig,
    rng: np.random.Generator,
) -> list[tuple[FloatArray, FloatArray, float]]:
    """The frames of washing or cooking an object in place: the property ramps from ``begin`` to
    ``end``; a washed object is scrubbed (small circles and turns), a cooked one lies still."""
    p, q = pose
    frames = max(2, round(rng.uniform(*cfg.process_s) * cfg.rate_hz))
    amplitude = cfg.scrub_mm * 1e-3 if action == "wash" else 0.0
    frequency = rng.uniform(1.5, 3.0)
    out = []
    for j in range(frames):
        phase = 2 * math.pi * frequency * j / cfg.rate_hz
        envelope = math.sin(math.pi * j / frames)
        offset = amplitude * envelope * np.array([math.cos(phase), math.sin(phase), 0.0])
        turn = _axis_angle(np.array([0.0, 0.0, 1.0]), 5 * amplitude * envelope * math.sin(phase))
        value = begin + (end - begin) * (j + 1) / frames
        out.append((p + offset, quaternion_multiply(turn, q), value))
    return out


def _axis_angle(axis: FloatArray, angle: float) -> FloatArray:
    return np.concatenate([np.asarray(axis) * math.sin(angle / 2), [math.cos(angle / 2)]])


def _slerp(a: FloatArray, b: FloatArray, s: float) -> FloatArray:
    a, b = np.asarray(a, float), np.asarray(b, float)
    dot = float(np.dot(a, b))
    if dot < 0:
        b, dot = -b, -dot
    if dot > 0.9995:
        q = a + s * (b - a)
        return q / np.linalg.norm(q)
    theta = math.acos(dot)
    q = (math.sin((1 - s) * theta) * a + math.sin(s * theta) * b) / math.sin(theta)
    return q / np.linalg.norm(q)
