"""Generated human demonstrations: objects moved by hand, seen by a pose tracker, for tests.

A person demonstrating a task moves the objects themselves; a 6D pose tracker (FoundationPose and
the like) reports each object's pose in the camera frame. Nothing tracks a gripper and nothing
labels the actions. :func:`record_human_demo` makes such a recording with a known ground truth:

1. **What moves where** (:mod:`~dominfer.rollout.human_plan`): a sampled problem solved with the
   task's reference domain by the kinematic skills, unrecorded. Its executed steps are the
   ground truth (:attr:`HumanDemo.actions`); each grasp with the release that follows it is one
   move of one object (:attr:`HumanDemo.moves`).
2. **How a hand moves it** (:mod:`~dominfer.rollout.human_motion`): lift, carry with tilt and
   wobble, lower, at an uneven speed, with pauses of 0.3–2 s between moves and sometimes two
   objects moved close in time; processes (washing, cooking) in place while a property ramps.
3. **What the tracker sees** (:mod:`~dominfer.rollout.human_tracker`): camera-frame poses with
   noise in position and orientation, frames lost in runs (occlusion by the hand); on demand,
   the carried object hidden for the middle of each carry, and resting objects hidden behind
   another for seconds.
4. **How it is written** (:mod:`~dominfer.rollout.human_files`): a dominfer MCAP log, a ROS 2
   bag of ``tf2_msgs/msg/TFMessage``, or a FoundationPose output folder, with the scene file
   (objects, the fixtures' poses) beside it.

Painting and labeling are not generated: a person's pen is held throughout, which a tracker of
objects alone cannot show.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from dominfer.errors import SimError
from dominfer.logic.action import GroundAction
from dominfer.rollout.human_files import FORMATS, Format, write_recording
from dominfer.rollout.human_motion import HumanMotion, MotionConfig, Move, Still, synthesize
from dominfer.rollout.human_plan import Placements, human_tasks, place_objects
from dominfer.rollout.human_tracker import TrackerConfig, track

__all__ = [
    "FORMATS",
    "Format",
    "HumanConfig",
    "HumanDemo",
    "MotionConfig",
    "Placements",
    "TrackerConfig",
    "human_tasks",
    "place_objects",
    "record_human_demo",
]


@dataclass(frozen=True)
class HumanConfig:
    """How the person moves and what the tracker makes of it."""

    motion: MotionConfig = field(default_factory=MotionConfig)
    tracker: TrackerConfig = field(default_factory=TrackerConfig)


@dataclass(frozen=True)
class HumanDemo:
    """A written human demonstration: the recording, the scene file beside it, the truth."""

    path: Path
    scene_file: Path
    format: Format
    motion: HumanMotion = field(repr=False)

    @property
    def actions(self) -> tuple[GroundAction, ...]:
        """The ground truth: every step shown, in order."""
        return self.motion.actions

    @property
    def moves(self) -> tuple[Move, ...]:
        """The moves shown, in order."""
        return self.motion.moves


def record_human_demo(
    task_name: str,
    n_objects: int,
    seed: int,
    out: str | Path,
    config: HumanConfig | None = None,
    *,
    format: Format = "mcap",
    placements: Placements | None = None,
    still: Still | None = None,
) -> HumanDemo:
    """Generate a human demonstration of ``task_name`` and write it to ``out`` in ``format``,
    with the scene file beside it (see :mod:`dominfer.rollout.human_files`).

    ``placements`` (from :func:`place_objects` of the same task, count and seed) skips the
    simulation, so that one problem can be written at several noise levels quickly. ``still``
    writes no moves but the scene standing still in its ``initial`` or ``final`` state, as a
    recording of a problem's start or goal.
    """
    cfg = config or HumanConfig()
    found = placements or place_objects(task_name, n_objects, seed)
    problem = found.problem
    if (problem.task, problem.n_objects, problem.seed) != (task_name, n_objects, seed):
        raise SimError(f"the placements are of {problem.name}, not {task_name}-{n_objects}-{seed}")
    motion = synthesize(found, cfg.motion, still=still)
    seen = track(motion, cfg.tracker)
    path, scene_file = write_recording(motion, seen, out, format)
    return HumanDemo(path, scene_file, format, motion)
