"""A person's stacking demonstration as a tracker records it (a ROS 2 bag and its scene file),
generated once for the scene tests, and its pieces to write variants of it."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import pytest

from dominfer.rollout.human_motion import HumanMotion, synthesize
from dominfer.rollout.human_plan import place_objects
from dominfer.rollout.human_tracker import Observation, track


@dataclass(frozen=True)
class HandDemo:
    """The bag, its scene file, and the motion and tracker view they were written from."""

    path: Path
    scene_file: Path
    motion: HumanMotion
    seen: Observation


@pytest.fixture(scope="session")
def hand_demo(tmp_path_factory: pytest.TempPathFactory) -> HandDemo:
    """A hand stacking three 4 cm cubes (seed 0), poses in the camera frame, no scene record:
    the README's human demo."""
    from dominfer.rollout.human_files import write_recording

    motion = synthesize(place_objects("stacking", 3, 0))
    seen = track(motion)
    folder = tmp_path_factory.mktemp("hand-demo")
    path, scene_file = write_recording(motion, seen, folder / "demo.mcap", "ros2")
    return HandDemo(path, scene_file, motion, seen)
