"""Tests of sim/motion.py, sim/ik.py and sim/collision.py: IK, collision checks, OMPL planning."""

from __future__ import annotations

import math
import re
from collections.abc import Callable, Iterator
from pathlib import Path

import numpy as np
import pybullet as p
import pybullet_data
import pytest

from dominfer.errors import SimError
from dominfer.sim.ik import ORIENTATION_TOLERANCE, POSITION_TOLERANCE, orientation_error
from dominfer.sim.motion import (
    PLANNERS,
    Attachment,
    CollisionChecker,
    MotionFailure,
    MotionResult,
    PandaArm,
    PlanningStats,
    grasp_down_quaternion,
    interpolate,
    plan_path,
    plan_to_pose,
    solve_ik,
)

BoxFactory = Callable[..., int]
DOWN = grasp_down_quaternion(0.0)
WALL_SIDES = (np.array([0.5, 0.25, 0.1]), np.array([0.5, -0.25, 0.1]))


@pytest.fixture(scope="module")
def client() -> Iterator[int]:
    cid = p.connect(p.DIRECT)
    yield cid
    p.disconnect(cid)


@pytest.fixture(scope="module")
def arm(client: int) -> PandaArm:
    return PandaArm.load(client)


@pytest.fixture
def box(client: int, arm: PandaArm) -> Iterator[BoxFactory]:
    """Makes static boxes (half extents, centre) and removes them after the test."""
    made: list[int] = []

    def make(half: tuple[float, float, float], centre: tuple[float, float, float]) -> int:
        shape = p.createCollisionShape(p.GEOM_BOX, halfExtents=half, physicsClientId=client)
        body = p.createMultiBody(0.0, shape, basePosition=centre, physicsClientId=client)
        made.append(body)
        return int(body)

    arm.set_configuration(arm.home)
    arm.set_gripper(0.08)
    yield make
    for body in made:
        p.removeBody(body, physicsClientId=client)


@pytest.fixture
def wall_scene(arm: PandaArm, box: BoxFactory) -> tuple[CollisionChecker, np.ndarray, np.ndarray]:
    """A table and a wall between two top-down poses left and right of it; start and goal IK."""
    table = box((0.6, 0.8, 0.02), (0.3, 0.0, -0.02))
    wall = box((0.25, 0.02, 0.15), (0.5, 0.0, 0.15))
    checker = CollisionChecker(arm, [table, wall])
    rng = np.random.default_rng(1)
    q_a = solve_ik(arm, WALL_SIDES[0], DOWN, rng=rng, checker=checker)
    q_b = solve_ik(arm, WALL_SIDES[1], DOWN, rng=rng, checker=checker)
    assert q_a is not None and q_b is not None
    return checker, q_a, q_b


def tcp_at(arm: PandaArm, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    with arm.preserving_state():
        arm.set_configuration(q)
        return arm.tcp_pose()


def assert_reaches(arm: PandaArm, q: np.ndarray, position: np.ndarray, quat: np.ndarray) -> None:
    pos, orn = tcp_at(arm, q)
    assert np.linalg.norm(pos - position) < POSITION_TOLERANCE
    assert orientation_error(orn, quat) < ORIENTATION_TOLERANCE
    assert arm.within_limits(q)


def assert_valid_path(checker: CollisionChecker, result: MotionResult, resolution: float) -> None:
    assert result.path is not None
    path = result.path
    steps = np.abs(np.diff(path, axis=0))
    assert steps.max() <= resolution + 1e-9
    for q in path:
        assert not checker.in_collision(q)


# --- the arm ----------------------------------------------------------------------------------


def test_arm_finds_joints_limits_and_tcp(client: int, arm: PandaArm) -> None:
    assert arm.dof == 7
    assert len(arm.finger_joints) == 2
    name = p.getJointInfo(arm.body, arm.tcp_link, physicsClientId=client)[12].decode()
    assert name == "panda_grasptarget"
    assert np.all(arm.lower < arm.upper)
    assert arm.within_limits(arm.home)
    arm.set_configuration(arm.home)
    np.testing.assert_allclose(arm.configuration(), arm.home, atol=1e-9)
    pos, quat = arm.tcp_pose()
    # Home holds the hand pointing down, 30.7 cm in front of the base.
    np.testing.assert_allclose(pos, [0.307, 0.0, 0.485], atol=2e-3)
    assert orientation_error(quat, grasp_down_quaternion(0.0)) < 1e-3
    arm.set_gripper(0.05)
    assert arm.gripper_width() == pytest.approx(0.05)
    arm.set_gripper(0.08)


def test_arm_rejects_bad_input(arm: PandaArm) -> None:
    with pytest.raises(SimError, match="7 finite joint angles"):
        arm.set_configuration([0.0] * 6)
    with pytest.raises(SimError, match="gripper width"):
        arm.set_gripper(0.1)
    assert not arm.within_limits([0.0, 0.0, 0.0, 0.5, 0.0, 0.0, 0.0])  # joint 4 must be <= 0


def test_tcp_falls_back_to_hand_offset(client: int, arm: PandaArm, tmp_path: Path) -> None:
    """Without a panda_grasptarget link the TCP is 10.5 cm in front of the hand, as in the URDF."""
    data = Path(pybullet_data.getDataPath()) / "franka_panda"
    text = (data / "panda.urdf").read_text()
    text = re.sub(r"<link name=\"panda_grasptarget\">.*?</link>", "", text, flags=re.S)
    text = re.sub(r"<joint name=\"panda_grasptarget_hand\".*?</joint>", "", text, flags=re.S)
    text = text.replace("package://meshes/", f"{data}/meshes/")
    urdf = tmp_path / "panda_no_tcp.urdf"
    urdf.write_text(text)
    body = p.loadURDF(str(urdf), basePosition=[0, 2, 0], useFixedBase=True, physicsClientId=client)
    try:
        bare = PandaArm(client, body)
        assert bare.tcp_offset == (0.0, 0.0, 0.105)
        q = np.array([0.3, -0.2, 0.1, -2.0, 0.2, 1.9, 0.5])
        bare.set_configuration(q)
        arm.set_configuration(q)
        pos, quat = bare.tcp_pose()
        ref_pos, ref_quat = arm.tcp_pose()
        np.testing.assert_allclose(pos - [0, 2, 0], ref_pos, atol=1e-6)
        assert orientation_error(quat, ref_quat) < 1e-6
        target = np.array([0.45, 2.1, 0.2])
        solution = solve_ik(bare, target, DOWN, rng=np.random.default_rng(0))
        assert solution is not None
        assert_reaches(bare, solution, target, DOWN)
    finally:
        p.removeBody(body, physicsClientId=client)


def test_grasp_down_quaternion_points_down_with_yaw() -> None:
    for yaw in (0.0, 0.7, -2.0):
        rot = np.array(p.getMatrixFromQuaternion(grasp_down_quaternion(yaw).tolist())).reshape(3, 3)
        np.testing.assert_allclose(rot[:, 2], [0, 0, -1], atol=1e-12)
        np.testing.assert_allclose(rot[:, 0], [math.cos(yaw), math.sin(yaw), 0], atol=1e-12)


# --- IK ---------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("position", "yaw"),
    [
        ((0.5, 0.0, 0.05), 0.0),
        ((0.4, 0.3, 0.1), 0.8),
        ((0.6, -0.25, 0.2), -1.2),
        ((0.35, 0, 0.4), 2),
    ],
)
def test_ik_reaches_poses_above_the_table(
    arm: PandaArm, position: tuple[float, float, float], yaw: float
) -> None:
    target, quat = np.array(position), grasp_down_quaternion(yaw)
    before = arm.configuration()
    q = solve_ik(arm, target, quat, attempts=20, rng=np.random.default_rng(0))
    assert q is not None
    assert_reaches(arm, q, target, quat)
    np.testing.assert_allclose(arm.configuration(), before)  # the arm is left where it was


def test_ik_returns_none_out_of_reach(arm: PandaArm) -> None:
    assert solve_ik(arm, [2.0, 0.0, 0.3], DOWN, attempts=5, rng=np.random.default_rng(0)) is None


def test_ik_is_deterministic_given_the_seed(arm: PandaArm) -> None:
    target = np.array([0.45, 0.15, 0.15])
    first = solve_ik(arm, target, DOWN, rng=np.random.default_rng(3), seed_q=arm.lower * 0.5)
    again = solve_ik(arm, target, DOWN, rng=np.random.default_rng(3), seed_q=arm.lower * 0.5)
    assert first is not None and again is not None
    np.testing.assert_array_equal(first, again)


def test_ik_with_checker_rejects_colliding_solutions(arm: PandaArm, box: BoxFactory) -> None:
    target = np.array([0.5, 0.0, 0.2])
    block = box((0.05, 0.05, 0.05), (0.5, 0.0, 0.2))  # the target pose is inside this box
    checker = CollisionChecker(arm, [block])
    rng = np.random.default_rng(0)
    assert solve_ik(arm, target, DOWN, attempts=5, rng=rng) is not None
    assert solve_ik(arm, target, DOWN, attempts=5, rng=rng, checker=checker) is None


# --- collision checking -----------------------------------------------------------------------


def test_checker_detects_a_box_through_the_arm_and_not_a_far_one(
    client: int, arm: PandaArm, box: BoxFactory
) -> None:
    elbow = p.getLinkState(arm.body, 3, computeForwardKinematics=True, physicsClientId=client)[4]
    through = box((0.03, 0.03, 0.03), tuple(elbow))
    far = box((0.1, 0.1, 0.1), (2.0, 2.0, 0.5))
    assert CollisionChecker(arm, [through]).in_collision(arm.home)
    assert not CollisionChecker(arm, [far]).in_collision(arm.home)
    both = CollisionChecker(arm, [far, through])
    assert both.in_collision(arm.home)
    assert both.num_checks == 1


def test_checker_follows_the_arm_without_stepping(arm: PandaArm, box: BoxFactory) -> None:
    """Teleporting the arm in and out of a box flips the answer; no physics step in between."""
    block = box((0.05, 0.05, 0.05), (0.307, 0.0, 0.55))  # around the hand at home
    checker = CollisionChecker(arm, [block])
    away = np.array([1.5, *arm.home[1:]])
    assert checker.in_collision(arm.home)
    assert not checker.in_collision(away)
    assert checker.in_collision(arm.home)


def test_margin_widens_what_counts_as_collision(arm: PandaArm, box: BoxFactory) -> None:
    tcp = tcp_at(arm, arm.home)[0]
    below = box((0.05, 0.05, 0.01), (tcp[0], tcp[1], tcp[2] - 0.05))  # 4 cm under the fingertips
    assert not CollisionChecker(arm, [below], margin=0.0).in_collision(arm.home)
    assert CollisionChecker(arm, [below], margin=0.06).in_collision(arm.home)


def test_base_link_touching_the_table_is_not_a_collision(arm: PandaArm, box: BoxFactory) -> None:
    table = box((0.6, 0.8, 0.02), (0.3, 0.0, -0.015))  # 5 mm into the base
    assert not CollisionChecker(arm, [table]).in_collision(arm.home)


def test_self_collision(arm: PandaArm) -> None:
    checker = CollisionChecker(arm)
    assert not checker.in_collision(arm.home)
    folded = [0.0, 0.0, 0.0, -3.1, 0.0, 0.0, 0.0]  # the forearm folded back onto the upper arm
    assert checker.in_collision(folded)
    pairs = set(checker.self_pairs)
    assert (9, 10) not in pairs  # the finger pair
    assert (3, 4) not in pairs  # adjacent links
    assert (6, 8) not in pairs  # link7 and the hand, adjacent through the collision-less link8


def test_attached_object_collides_where_the_bare_arm_does_not(
    client: int, arm: PandaArm, box: BoxFactory
) -> None:
    wall = box((0.25, 0.02, 0.15), (0.5, 0.0, 0.15))
    above = np.array([0.5, 0.0, 0.4])  # fingertips 10 cm above the wall
    q = solve_ik(arm, above, DOWN, rng=np.random.default_rng(0))
    assert q is not None
    arm.set_configuration(q)
    # A 20 cm rod hanging from the fingers reaches 5 cm into the wall.
    rod = box((0.015, 0.015, 0.1), (0.5, 0.0, 0.35))
    held = Attachment.grasped(arm, rod)
    np.testing.assert_allclose(held.position, [0.0, 0.0, 0.05], atol=POSITION_TOLERANCE)
    bare = CollisionChecker(arm, [wall])
    holding = CollisionChecker(arm, [wall, rod], attached=held)  # the held rod is no obstacle
    assert holding.obstacles == (wall,)
    assert not bare.in_collision(q)
    assert holding.in_collision(q)
    # Higher up, the rod clears the wall.
    higher = solve_ik(
        arm, above + np.array([0.0, 0.0, 0.1]), DOWN, rng=np.random.default_rng(0), seed_q=q
    )
    assert higher is not None
    start_pose = p.getBasePositionAndOrientation(rod, physicsClientId=client)
    with holding.preserving_state():
        assert not holding.in_collision(higher)
        moved = p.getBasePositionAndOrientation(rod, physicsClientId=client)
        assert moved[0][2] == pytest.approx(start_pose[0][2] + 0.1, abs=2e-3)
    assert p.getBasePositionAndOrientation(rod, physicsClientId=client) == start_pose


def test_attached_object_hitting_the_arm_is_a_collision(arm: PandaArm, box: BoxFactory) -> None:
    arm.set_configuration(arm.home)
    plate = box((0.2, 0.2, 0.005), (0.0, 0.0, 0.0))
    # A wide plate held 20 cm above the TCP, i.e. through the forearm.
    held = Attachment(plate, (0.0, 0.0, -0.2), (0.0, 0.0, 0.0, 1.0))
    assert CollisionChecker(arm, attached=held).in_collision(arm.home)
    small = Attachment(plate, (0.0, 0.0, 0.25), (0.0, 0.0, 0.0, 1.0))  # well below the fingers
    assert not CollisionChecker(arm, attached=small).in_collision(arm.home)


def test_checker_rejects_bad_obstacles(arm: PandaArm) -> None:
    with pytest.raises(SimError, match="own body"):
        CollisionChecker(arm, [arm.body])
    with pytest.raises(SimError, match="not in PyBullet client"):
        CollisionChecker(arm, [9999])
    with pytest.raises(SimError, match="margin"):
        CollisionChecker(arm, margin=-0.1)


def test_interpolate_keeps_to_the_resolution() -> None:
    a, b = np.zeros(7), np.array([0.5, -0.2, 0, 0, 0, 0, 0.1])
    points = interpolate(a, b, 0.05)
    assert len(points) == 11
    np.testing.assert_array_equal(points[0], a)
    np.testing.assert_array_equal(points[-1], b)
    assert np.abs(np.diff(points, axis=0)).max() <= 0.05 + 1e-12
    assert len(interpolate(a, a, 0.05)) == 2


def test_segment_free_sees_the_wall(
    wall_scene: tuple[CollisionChecker, np.ndarray, np.ndarray],
) -> None:
    checker, q_a, q_b = wall_scene
    assert not checker.in_collision(q_a) and not checker.in_collision(q_b)
    assert not checker.segment_free(q_a, q_b)
    assert checker.segment_free(q_a, q_a)


# --- planning with OMPL ------------------------------------------------------------------------

# Short budgets for bitstar: it plans for all of optimize_time_s, or all of max_iterations. An
# iteration budget, not a time budget, so that a loaded machine plans the same search.
FAST = {"rrtconnect": {}, "bitstar": {"max_iterations": 200, "optimize_time_s": 60.0}}


def length(result: MotionResult) -> float:
    assert result.path is not None
    return float(np.linalg.norm(np.diff(result.path, axis=0), axis=1).sum())


def test_interpolation_is_the_same_both_ways() -> None:
    """A segment checked from either end is checked at the points a path runs through."""
    rng = np.random.default_rng(0)
    for _ in range(200):
        a, b = rng.uniform(-2.5, 2.5, size=7), rng.uniform(-2.5, 2.5, size=7)
        resolution = float(rng.uniform(0.01, 0.3))
        forward, backward = interpolate(a, b, resolution), interpolate(b, a, resolution)
        np.testing.assert_array_equal(forward, backward[::-1])
        np.testing.assert_array_equal(forward[0], a)
        np.testing.assert_array_equal(forward[-1], b)


@pytest.mark.parametrize("planner", PLANNERS)
def test_planners_go_around_the_wall(
    wall_scene: tuple[CollisionChecker, np.ndarray, np.ndarray], planner: str
) -> None:
    checker, q_a, q_b = wall_scene
    before = checker.arm.configuration()
    result = plan_path(
        checker, q_a, q_b, rng=np.random.default_rng(0), planner=planner, **FAST[planner]
    )
    assert result.ok and result.failure is None and result.path is not None
    np.testing.assert_array_equal(result.path[0], q_a)
    np.testing.assert_array_equal(result.path[-1], q_b)
    assert result.stats.iterations > 0
    assert result.stats.collision_checks > len(result.path)
    np.testing.assert_array_equal(checker.arm.configuration(), before)
    assert_valid_path(checker, result, 0.05)
    with pytest.raises(ValueError):
        result.path[0, 0] = 1.0  # read-only


def test_planner_option_picks_the_planner(
    wall_scene: tuple[CollisionChecker, np.ndarray, np.ndarray],
) -> None:
    """RRT-Connect stops at its first path; BIT* spends its whole budget improving its path."""
    checker, q_a, q_b = wall_scene

    def plan(planner: str, iterations: int) -> MotionResult:
        rng = np.random.default_rng(0)
        return plan_path(
            checker,
            q_a,
            q_b,
            rng=rng,
            planner=planner,
            max_iterations=iterations,
            optimize_time_s=60.0,
            simplify=False,
        )

    first = plan("rrtconnect", 1000)
    early, best = plan("bitstar", 200), plan("bitstar", 1000)
    assert first.ok and early.ok and best.ok
    assert first.stats.iterations < 1000
    assert (early.stats.iterations, best.stats.iterations) == (200, 1000)
    assert length(best) <= length(early)  # the same search, run longer, keeps its best path
    assert length(best) < length(first)
    with pytest.raises(
        SimError, match=r"unknown motion planner 'prm' \(known: rrtconnect, bitstar\)"
    ):
        plan_path(checker, q_a, q_b, rng=np.random.default_rng(0), planner="prm")


@pytest.mark.parametrize(
    ("planner", "settings"),
    [
        ("rrtconnect", {}),
        # Deterministic only when its iteration budget, not its time, stops it.
        ("bitstar", {"max_iterations": 200, "optimize_time_s": 60.0}),
    ],
)
def test_planning_is_deterministic_given_the_seed(
    wall_scene: tuple[CollisionChecker, np.ndarray, np.ndarray],
    planner: str,
    settings: dict[str, float],
) -> None:
    checker, q_a, q_b = wall_scene

    def plan(seed: int) -> MotionResult:
        rng = np.random.default_rng(seed)
        return plan_path(checker, q_a, q_b, rng=rng, planner=planner, **settings)

    first, again, other = plan(7), plan(7), plan(8)
    assert first.path is not None and again.path is not None and other.path is not None
    np.testing.assert_array_equal(first.path, again.path)
    assert first.stats.collision_checks == again.stats.collision_checks
    assert first.stats.iterations == again.stats.iterations
    assert first.path.shape != other.path.shape or not np.array_equal(first.path, other.path)


def test_optimize_time_stops_bitstar(
    wall_scene: tuple[CollisionChecker, np.ndarray, np.ndarray],
) -> None:
    checker, q_a, q_b = wall_scene
    rng = np.random.default_rng(0)
    result = plan_path(
        checker, q_a, q_b, rng=rng, planner="bitstar", max_iterations=10**9, optimize_time_s=0.2
    )
    # the clock stopped it (whether it found a path in 0.2 s depends on the machine's load)
    assert 0 < result.stats.iterations < 10**9
    assert result.stats.time_s < 10.0


@pytest.mark.parametrize("planner", PLANNERS)
def test_time_limit_bounds_the_query(
    wall_scene: tuple[CollisionChecker, np.ndarray, np.ndarray], planner: str
) -> None:
    checker, q_a, q_b = wall_scene
    roomy = plan_path(
        checker,
        q_a,
        q_b,
        rng=np.random.default_rng(0),
        planner=planner,
        time_limit_s=60.0,
        **FAST[planner],
    )
    assert_valid_path(checker, roomy, 0.05)  # simplified under a deadline, then checked
    assert roomy.stats.iterations > 0
    hurried = plan_path(
        checker, q_a, q_b, rng=np.random.default_rng(0), planner=planner, time_limit_s=1e-6
    )
    assert hurried.failure is MotionFailure.NO_PATH
    assert hurried.stats.iterations == 0


def test_simplification_shortens_the_path(
    wall_scene: tuple[CollisionChecker, np.ndarray, np.ndarray],
) -> None:
    checker, q_a, q_b = wall_scene
    raw = plan_path(checker, q_a, q_b, rng=np.random.default_rng(2), simplify=False)
    smooth = plan_path(checker, q_a, q_b, rng=np.random.default_rng(2), simplify=True)
    assert length(smooth) < length(raw)
    assert smooth.stats.collision_checks > raw.stats.collision_checks
    assert_valid_path(checker, raw, 0.05)
    assert_valid_path(checker, smooth, 0.05)


def test_free_straight_segment_needs_no_search(arm: PandaArm) -> None:
    checker = CollisionChecker(arm)
    goal = arm.home + np.array([0.3, 0.1, 0.0, 0.1, 0.0, -0.1, 0.2])
    result = plan_path(checker, arm.home, goal, rng=np.random.default_rng(0), resolution=0.02)
    assert result.path is not None
    assert result.stats.iterations == 0
    assert len(result.path) == 16  # 0.3 rad in steps of at most 0.02
    assert_valid_path(checker, result, 0.02)


@pytest.mark.parametrize("planner", PLANNERS)
def test_planning_failures(
    wall_scene: tuple[CollisionChecker, np.ndarray, np.ndarray], planner: str
) -> None:
    checker, q_a, q_b = wall_scene
    rng = np.random.default_rng(0)
    inside = solve_ik(checker.arm, [0.5, 0.0, 0.15], DOWN, rng=rng)  # fingers in the wall
    assert inside is not None and checker.in_collision(inside)
    goal = plan_path(checker, q_a, inside, rng=rng, planner=planner)
    assert goal.failure is MotionFailure.GOAL_IN_COLLISION and goal.path is None
    start = plan_path(checker, inside, q_b, rng=rng, planner=planner)
    assert start.failure is MotionFailure.START_IN_COLLISION
    hopeless = plan_path(checker, q_a, q_b, rng=rng, planner=planner, max_iterations=0)
    assert hopeless.failure is MotionFailure.NO_PATH and not hopeless.ok
    assert hopeless.stats.iterations == 0
    # Too few iterations to get round the wall: the planner stops at its budget, with no path.
    short = plan_path(
        checker, q_a, q_b, rng=np.random.default_rng(0), planner=planner, max_iterations=2
    )
    assert short.failure is MotionFailure.NO_PATH
    assert short.stats.iterations == 2


def test_plan_path_rejects_bad_settings(arm: PandaArm) -> None:
    checker = CollisionChecker(arm)
    outside = arm.home.copy()
    outside[3] = 0.5
    rng = np.random.default_rng(0)
    with pytest.raises(SimError, match="outside the joint limits"):
        plan_path(checker, arm.home, outside, rng=rng)
    with pytest.raises(SimError, match="step"):
        plan_path(checker, arm.home, arm.home, rng=rng, step=0.0)
    with pytest.raises(SimError, match="optimize_time_s"):
        plan_path(checker, arm.home, arm.home, rng=rng, optimize_time_s=0.0)
    with pytest.raises(SimError, match="max_iterations"):
        plan_path(checker, arm.home, arm.home, rng=rng, max_iterations=-1)


@pytest.mark.parametrize("planner", PLANNERS)
def test_plan_to_pose_reaches_the_pose_behind_the_wall(
    wall_scene: tuple[CollisionChecker, np.ndarray, np.ndarray], planner: str
) -> None:
    checker, q_a, _ = wall_scene
    target = WALL_SIDES[1]
    result = plan_to_pose(
        checker,
        target,
        DOWN,
        rng=np.random.default_rng(0),
        q_start=q_a,
        planner=planner,
        **{**FAST[planner], "max_iterations": 500},
    )
    assert result.path is not None
    np.testing.assert_array_equal(result.path[0], q_a)
    assert_reaches(checker.arm, result.path[-1], target, DOWN)
    assert result.stats.ik_attempts >= 1
    assert_valid_path(checker, result, 0.05)


def test_plan_to_pose_failures(
    wall_scene: tuple[CollisionChecker, np.ndarray, np.ndarray],
) -> None:
    checker, q_a, _ = wall_scene
    rng = np.random.default_rng(0)
    in_wall = plan_to_pose(checker, [0.5, 0.0, 0.15], DOWN, rng=rng, q_start=q_a, ik_attempts=5)
    assert in_wall.failure is MotionFailure.GOAL_IN_COLLISION
    far = plan_to_pose(checker, [2.0, 0.0, 0.3], DOWN, rng=rng, q_start=q_a, ik_attempts=3)
    assert far.failure is MotionFailure.NO_IK
    assert far.stats.ik_attempts == 3


def test_motion_result_holds_a_path_or_a_failure() -> None:
    with pytest.raises(SimError):
        MotionResult(None, None, PlanningStats())
    with pytest.raises(SimError):
        MotionResult(np.zeros((2, 7)), MotionFailure.NO_PATH, PlanningStats())
    total = PlanningStats(1, 10, 2, 0.5) + PlanningStats(2, 5, 1, 0.25)
    assert total == PlanningStats(3, 15, 3, 0.75)


def test_paths_in_random_clutter_are_collision_free(arm: PandaArm, box: BoxFactory) -> None:
    """Random start/goal pairs in random tabletop clutter: every path row is checked free."""
    rng = np.random.default_rng(11)
    obstacles = [box((0.6, 0.8, 0.02), (0.3, 0.0, -0.02))]
    for _ in range(6):
        half = rng.uniform(0.02, 0.08, size=3)
        centre = (rng.uniform(0.3, 0.7), rng.uniform(-0.5, 0.5), half[2])
        obstacles.append(box(tuple(half), centre))
    obstacles.append(box((0.02, 0.2, 0.2), (0.5, 0.0, 0.2)))
    checker = CollisionChecker(arm, obstacles, margin=0.01)
    solved = 0
    for _ in range(20):
        ends = []
        while len(ends) < 2:
            q = arm.sample_configuration(rng)
            if not checker.in_collision(q):
                ends.append(q)
        result = plan_path(checker, ends[0], ends[1], rng=rng, max_iterations=1000)
        if result.path is not None:
            solved += 1
            assert_valid_path(checker, result, 0.05)
    assert solved >= 18
