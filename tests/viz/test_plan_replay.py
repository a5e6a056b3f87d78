from __future__ import annotations

import numpy as np

from dominfer.logic.action import GroundAction
from dominfer.logic.tasks import sample_problem
from dominfer.viz.plan_replay import replay_plan


def test_a_plan_replayed_reaches_its_goal_and_is_sampled_at_the_rate() -> None:
    problem = sample_problem("stacking", 2, 3)
    [goal] = problem.goal  # on(top, bottom)
    top, bottom = goal.objects
    plan = [GroundAction("pick", (top,)), GroundAction("stack", (top, bottom))]
    replay = replay_plan(problem, plan, rate_hz=20.0)
    assert replay.goal_reached and replay.complete and replay.unmet == ()
    assert replay.frames[-1] == "gripper" and len(replay.frames) == len(problem.objects) + 1
    steps = np.diff(replay.t_ns)
    assert (steps > 0).all() and np.median(steps) == round(1e9 / 20.0)
    i = replay.frames.index(top)
    assert replay.positions[-1, i, 2] > replay.positions[0, i, 2] + 0.03  # it went up on bottom
    assert replay.gripper_width.min() < replay.gripper_width.max()  # closed on the block
    assert [s.action for s in replay.steps] == plan
    assert all(s.start_ns < s.end_ns for s in replay.steps)


def test_a_step_that_fails_ends_the_replay() -> None:
    problem = sample_problem("stacking", 2, 3)
    a, b = (o.name for o in problem.movables)
    plan = [GroundAction("stack", (a, b)), GroundAction("pick", (a,))]
    replay = replay_plan(problem, plan)
    assert not replay.complete and not replay.goal_reached
    assert len(replay.steps) == 1 and "precondition" in replay.steps[0].message
