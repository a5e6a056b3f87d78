from __future__ import annotations

import itertools
from collections.abc import Callable, Iterator
from dataclasses import replace
from pathlib import Path

import numpy as np
import polars as pl
import pytest

from dominfer.errors import IngestError, UnknownNameError
from dominfer.ingest import IngestConfig, LogicalTrajectory, ingest
from dominfer.ingest.atoms.series import SeriesConfig, evaluate
from dominfer.ingest.capture.tracker import import_poses
from dominfer.ingest.scene.scene_file import read_scene, reader_config
from dominfer.ingest.segment.segmentation import (
    GRIPPER_PREDICATES,
    SegmentationConfig,
    effects,
    name_change,
    segment,
)
from dominfer.ingest.tables import IngestedLog
from dominfer.log_format import GRIPPER_FRAME, SceneObject
from dominfer.logic.action import State
from dominfer.logic.atoms import Atom
from dominfer.logic.tasks import TASKS
from dominfer.logic.vocabulary import Vocabulary
from dominfer.rollout.demonstrator import DemoConfig, DemoResult, record_demo
from dominfer.rollout.human import Format, HumanConfig, HumanDemo, TrackerConfig, record_human_demo
from tests.ingest.conftest_series import (
    CUBE,
    IDENTITY,
    SECOND,
    TABLE,
    TABLE_POSE,
    ingest_file,
    make_log,
    two_cubes_log,
)

VOCAB = Vocabulary.default()
TYPES = {
    "a": "block",
    "b": "block",
    "region_red": "region",
    "pen": "pen",
    "paper0": "paper",
    "table": "table",
    "sink": "sink",
}
EFFECTS = tuple(effects().values())
ALL = frozenset(VOCAB.predicate_names)


def _state(*atoms: str) -> State:
    return frozenset(Atom.parse(a) for a in atoms)


def _name(pre: State, post: State, observable: frozenset[str] = ALL) -> tuple[str, float] | None:
    named = name_change(pre, post, EFFECTS, observable, TYPES, VOCAB)
    return None if named is None else (str(named[0]), named[1])


# --- naming a change -----------------------------------------------------------------------------


def test_a_grasp_off_the_table_is_a_pick_and_off_a_block_an_unstack() -> None:
    before = _state("hand_empty()", "on_table(a)", "on_table(b)", "clear(a)", "clear(b)")
    after = _state("holding(a)", "on_table(b)", "clear(a)", "clear(b)")
    assert _name(before, after) == ("pick(a)", 1.0)
    stacked = _state("hand_empty()", "on(a,b)", "on_table(b)", "clear(a)")
    lifted = _state("holding(a)", "on_table(b)", "clear(a)", "clear(b)")
    assert _name(stacked, lifted) == ("unstack(a,b)", 1.0)


def test_a_release_is_named_by_where_the_object_lands() -> None:
    held = _state("holding(a)", "on_table(b)", "clear(a)", "clear(b)")
    on_b = _state("hand_empty()", "on(a,b)", "on_table(b)", "clear(a)")
    assert _name(held, on_b) == ("stack(a,b)", 1.0)
    assert _name(
        held, held - {Atom.parse("holding(a)")} | _state("hand_empty()", "on_table(a)")
    ) == (
        "put_down(a)",
        1.0,
    )
    # a region lies on the table: both appear, and the region's action explains more
    in_region = held - {Atom.parse("holding(a)")} | _state(
        "hand_empty()", "on_table(a)", "in_region(a,region_red)"
    )
    assert _name(held, in_region) == ("place(a,region_red)", 1.0)


def test_a_process_is_named_with_its_context() -> None:
    pen_held = _state("holding(pen)", "on_table(paper0)")
    assert _name(pen_held, pen_held | _state("drawn(paper0)")) == ("draw(pen,paper0)", 1.0)
    assert _name(pen_held, pen_held | _state("labeled(a)")) == ("label(pen,a)", 1.0)
    # drawn without the pen seen in hand: still a drawing, with less confidence
    assert _name(_state("on_table(paper0)"), _state("on_table(paper0)", "drawn(paper0)")) == (
        "draw(pen,paper0)",
        0.5,
    )
    in_sink = _state("in_sink(a)", "hand_empty()")
    assert _name(in_sink, in_sink | _state("cleaned(a)")) == ("wash(a)", 1.0)


def test_a_change_no_action_explains_gets_no_name() -> None:
    assert _name(_state("near(a,b)"), _state()) is None
    held = _state("holding(a)")
    assert _name(held, _state("hand_empty()")) is None  # released onto nothing known


def test_without_a_gripper_the_hand_is_not_evidence() -> None:
    observable = ALL - GRIPPER_PREDICATES
    stacked = _state("on(a,b)", "on_table(b)", "clear(a)", "hand_empty()")
    lifted = _state("on_table(b)", "clear(a)", "clear(b)", "hand_empty()")
    assert _name(stacked, lifted, observable) == ("unstack(a,b)", 1.0)
    assert _name(lifted, stacked, observable) == ("stack(a,b)", 1.0)


def test_the_registry_fits_the_vocabulary() -> None:
    for name, effect in effects().items():
        action = VOCAB.action(name)
        assert effect.arity == action.arity, name
        assert any(c.key for c in effect.changes), name
        for change in effect.changes:
            for atom in change.atoms:
                assert atom.predicate in VOCAB.predicate_names, (name, str(change))


# --- a hand-made log without a gripper -----------------------------------------------------------


def _carried_cube_log() -> IngestedLog:
    """Cube a is lifted off the table (1.0-1.3 s), held still (to 1.8 s), carried over b and set
    down on it (2.6 s); nothing tracks the hand."""
    waypoints = [
        (0.0, (0.5, 0.2, 0.02)),
        (1.0, (0.5, 0.2, 0.02)),
        (1.3, (0.5, 0.2, 0.15)),
        (1.8, (0.5, 0.2, 0.15)),
        (2.3, (0.5, 0.0, 0.15)),
        (2.6, (0.5, 0.0, 0.06)),
        (4.0, (0.5, 0.0, 0.06)),
    ]

    def a_at(t: float) -> tuple[float, float, float]:
        for (t0, p0), (t1, p1) in itertools.pairwise(waypoints):
            if t <= t1:
                w = (t - t0) / (t1 - t0)
                return (
                    p0[0] + w * (p1[0] - p0[0]),
                    p0[1] + w * (p1[1] - p0[1]),
                    p0[2] + w * (p1[2] - p0[2]),
                )
        return waypoints[-1][1]

    period = round(SECOND / 30)
    objects = [TABLE, SceneObject("a", "block", CUBE), SceneObject("b", "block", CUBE)]
    poses = {
        "table": [(0, *TABLE_POSE)],
        "a": [(k * period, a_at(k * period / SECOND), IDENTITY) for k in range(121)],
        "b": [(k * period, (0.5, 0.0, 0.02), IDENTITY) for k in range(121)],
    }
    return make_log(objects, poses)


def test_a_carried_cube_without_a_gripper_is_picked_then_stacked() -> None:
    log = _carried_cube_log()
    series = evaluate(log, VOCAB)
    trajectory = segment(log, series, VOCAB)
    assert [str(a) for a in trajectory.actions] == ["pick(a)", "stack(a,b)"]
    pick, stack = trajectory.steps
    assert {s.source for s in trajectory.steps} == {"segmented"}
    assert pick.confidence == stack.confidence == 1.0
    # the pick starts as a leaves the calm table and ends in the calm hold; the stack follows
    assert 0.9 * SECOND <= pick.start_ns <= 1.0 * SECOND
    assert 1.3 * SECOND <= pick.end_ns < stack.start_ns <= 1.8 * SECOND
    assert 2.6 * SECOND <= stack.end_ns <= 2.8 * SECOND
    assert Atom.parse("on_table(a)") in pick.pre and Atom.parse("on(a,b)") in stack.post
    assert trajectory.final_state == series.state_at(-1)


def test_config_actions_limits_the_names() -> None:
    log = _carried_cube_log()
    series = evaluate(log, VOCAB)
    only_pick = segment(log, series, VOCAB, SegmentationConfig(actions=("pick",)))
    assert [str(a) for a in only_pick.actions] == ["pick(a)"]
    with pytest.raises(UnknownNameError, match=r"known segmentable actions: .*stack"):
        SegmentationConfig(actions=("juggle",))


def test_an_action_missing_from_the_vocabulary_is_not_named() -> None:
    log = _carried_cube_log()
    series = evaluate(log, VOCAB)
    no_stack = replace(VOCAB, actions=tuple(a for a in VOCAB.actions if a.name != "stack"))
    # without stack nothing explains the landing on b (put_down needs on_table(a))
    assert [str(a) for a in segment(log, series, no_stack).actions] == ["pick(a)"]


def _drawing_without_a_pen_log() -> IngestedLog:
    """Paper whose ink rises from 0 to 1 over 1-2 s while the tracked gripper holds nothing."""
    period = round(SECOND / 30)
    objects = [
        TABLE,
        SceneObject("paper0", "paper", (0.09, 0.12, 0.002)),
        SceneObject("pen", "pen", (0.016, 0.13, 0.016)),
    ]
    ticks = range(91)
    poses = {
        "table": [(0, *TABLE_POSE)],
        "paper0": [(k * period, (0.5, 0.0, 0.001), IDENTITY) for k in ticks],
        "pen": [(k * period, (0.5, 0.3, 0.008), IDENTITY) for k in ticks],
        GRIPPER_FRAME: [(k * period, (0.3, 0.0, 0.4), (1.0, 0.0, 0.0, 0.0)) for k in ticks],
    }
    ink = [(k * period, "paper0", "ink", min(max(k / 30 - 1.0, 0.0), 1.0)) for k in ticks]
    width = [(k * period, GRIPPER_FRAME, "width", 0.08) for k in ticks]
    return make_log(objects, poses, ink + width)


def test_min_confidence_drops_weak_segments() -> None:
    log = _drawing_without_a_pen_log()
    series = evaluate(log, VOCAB)
    (step,) = segment(log, series, VOCAB).steps
    assert str(step.action) == "draw(pen,paper0)" and step.confidence == 0.5  # pen not held
    assert 0.9 * SECOND <= step.start_ns <= SECOND and 2 * SECOND <= step.end_ns <= 2.2 * SECOND
    assert len(segment(log, series, VOCAB, SegmentationConfig(min_confidence=0.4))) == 1
    assert len(segment(log, series, VOCAB, SegmentationConfig(min_confidence=0.6))) == 0


def test_a_still_log_has_no_actions() -> None:
    log = two_cubes_log(stack_at_s=10.0)  # never stacked: nothing moves
    trajectory = segment(log, evaluate(log, VOCAB), VOCAB)
    assert trajectory.steps == () and trajectory.initial_state == trajectory.final_state


def test_the_series_must_come_from_the_log() -> None:
    log = two_cubes_log()
    other = evaluate(log, VOCAB, SeriesConfig(rate_hz=10.0))
    with pytest.raises(IngestError, match="other ticks"):
        segment(two_cubes_log(duration_s=3.0), other, VOCAB)


def test_bad_config_is_refused() -> None:
    with pytest.raises(IngestError, match="speed_threshold"):
        SegmentationConfig(speed_threshold=-1.0)
    with pytest.raises(IngestError, match="min_confidence"):
        SegmentationConfig(min_confidence=1.5)


# --- simulated demos without labels --------------------------------------------------------------


@pytest.fixture(scope="module")
def unlabelled_demo(
    tmp_path_factory: pytest.TempPathFactory,
) -> Iterator[Callable[..., DemoResult]]:
    cache: dict[tuple[str, int, bool], DemoResult] = {}
    root: Path = tmp_path_factory.mktemp("unlabelled")

    def record(task: str, n: int, noisy: bool = False) -> DemoResult:
        if (task, n, noisy) not in cache:
            config = DemoConfig(labels=False)
            if noisy:
                config = replace(config, pose_noise_m=0.003, pose_noise_deg=3.0, drop_rate=0.1)
            path = root / f"{task}-{n}-{'noisy' if noisy else 'clean'}.mcap"
            cache[task, n, noisy] = record_demo(task, n, 0, path, config)
        return cache[task, n, noisy]

    yield record


def _without_gripper(log: IngestedLog) -> IngestedLog:
    """The log as a human demonstration would give it: no gripper pose, no gripper width."""
    return replace(
        log,
        poses=log.poses.filter(pl.col("frame") != GRIPPER_FRAME),
        properties=log.properties.filter(pl.col("object") != GRIPPER_FRAME),
    )


def _check_segmented(log: IngestedLog, result: DemoResult, *, exact_states: bool) -> None:
    assert not log.labelled
    trajectory = segment(log, evaluate(log, VOCAB), VOCAB)
    assert trajectory.actions == tuple(t.action for t in result.transitions)
    assert all(s.source == "segmented" for s in trajectory.steps)
    if not exact_states:
        return
    hidden = set() if GRIPPER_FRAME in log.frames else GRIPPER_PREDICATES

    def seen(state: State) -> State:
        return frozenset(a for a in state if a.predicate not in hidden)

    for step, executed in zip(trajectory.steps, result.transitions, strict=True):
        assert step.confidence == 1.0, step.action
        assert seen(step.pre) == seen(executed.pre), f"{step.action}: pre-image differs"
        assert seen(step.post) == seen(executed.post), f"{step.action}: post-image differs"


@pytest.mark.parametrize("task", sorted(TASKS))
def test_an_unlabelled_demo_segments_into_the_executed_actions(
    task: str, unlabelled_demo: Callable[..., DemoResult]
) -> None:
    result = unlabelled_demo(task, 2)
    _check_segmented(ingest_file(result.path), result, exact_states=True)


@pytest.mark.parametrize("task", ["stacking", "unstacking", "sorting", "table_cleaning", "hanoi"])
def test_without_a_gripper_the_objects_alone_give_the_actions(
    task: str, unlabelled_demo: Callable[..., DemoResult]
) -> None:
    result = unlabelled_demo(task, 2)
    _check_segmented(_without_gripper(ingest_file(result.path)), result, exact_states=True)


@pytest.mark.parametrize("task", ["hanoi", "cooking", "painting"])
def test_three_object_demos_segment(task: str, unlabelled_demo: Callable[..., DemoResult]) -> None:
    result = unlabelled_demo(task, 3)
    _check_segmented(ingest_file(result.path), result, exact_states=True)


@pytest.mark.slow
@pytest.mark.parametrize("task", sorted(TASKS))
@pytest.mark.parametrize("n", [3, 4])
def test_larger_demos_segment_with_and_without_a_gripper(
    task: str, n: int, unlabelled_demo: Callable[..., DemoResult]
) -> None:
    result = unlabelled_demo(task, n)
    log = ingest_file(result.path)
    _check_segmented(log, result, exact_states=True)
    _check_segmented(_without_gripper(log), result, exact_states=True)


@pytest.mark.slow
@pytest.mark.parametrize("task", sorted(TASKS))
def test_noisy_demos_segment_into_the_executed_actions(
    task: str, unlabelled_demo: Callable[..., DemoResult]
) -> None:
    result = unlabelled_demo(task, 2, noisy=True)
    _check_segmented(ingest_file(result.path), result, exact_states=False)


# --- human demonstrations: no gripper, camera-frame poses, tracker noise, lost frames ----------


def _noisy(
    rng: np.random.Generator, position: tuple[float, float, float], sigma: float
) -> tuple[float, ...]:
    return tuple(float(v) for v in np.asarray(position) + rng.normal(0.0, sigma, 3))


def test_a_jittering_and_briefly_occluded_still_cube_makes_no_action() -> None:
    """5 mm tracker noise, single-frame jumps of 2 cm, and 0.4 s lost twice: nothing moved."""
    rng = np.random.default_rng(0)
    period = round(SECOND / 30)
    objects = [TABLE, SceneObject("a", "block", CUBE), SceneObject("b", "block", CUBE)]
    samples: dict[str, list[tuple[int, tuple[float, ...], tuple[float, ...]]]] = {"a": [], "b": []}
    for k in range(300):
        for name, where in (("a", (0.5, 0.2, 0.02)), ("b", (0.5, 0.0, 0.02))):
            if name == "a" and (60 <= k < 72 or 200 <= k < 212):
                continue  # occluded by the hand reaching past it
            position = _noisy(rng, where, 0.005)
            if k % 47 == 5:  # the tracker jumps for one frame
                position = (position[0] + 0.02, position[1], position[2] + 0.01)
            samples[name].append((k * period, position, IDENTITY))
    log = make_log(objects, {"table": [(0, *TABLE_POSE)], **samples})
    trajectory = segment(log, evaluate(log, VOCAB), VOCAB)
    assert trajectory.steps == ()
    assert Atom.parse("on_table(a)") in trajectory.final_state


def test_a_noisy_carried_cube_without_a_gripper_is_picked_then_stacked() -> None:
    """The carried cube of the hand-made log, with 3 mm noise and its lift lost to occlusion."""
    rng = np.random.default_rng(1)
    clean = _carried_cube_log()
    rows = []
    for t, frame, *pose in clean.poses.iter_rows():
        if frame == "a" and 1.0 * SECOND <= t < 1.2 * SECOND:
            continue  # the hand hides the cube as it lifts it
        if frame in ("a", "b"):
            pose[:3] = _noisy(rng, (pose[0], pose[1], pose[2]), 0.003)
        rows.append((t, frame, *pose))
    log = replace(clean, poses=pl.DataFrame(rows, schema=clean.poses.schema, orient="row"))
    trajectory = segment(log, evaluate(log, VOCAB), VOCAB)
    assert [str(a) for a in trajectory.actions] == ["pick(a)", "stack(a,b)"]
    pick, stack = trajectory.steps
    # the lift was not seen: the pick is less sure than the stack, whose landing was
    assert 0.5 <= pick.confidence < stack.confidence == 1.0
    assert Atom.parse("holding(a)") in pick.post and Atom.parse("hand_empty()") in stack.post


# --- what the tracker did not see ---------------------------------------------------------------


def _along(
    waypoints: list[tuple[float, tuple[float, float, float]]], t: float
) -> tuple[float, float, float]:
    """The position at ``t`` (s) on the straight lines between timed ``waypoints``."""
    for (t0, p0), (t1, p1) in itertools.pairwise(waypoints):
        if t <= t1:
            w = (t - t0) / (t1 - t0)
            return (
                p0[0] + w * (p1[0] - p0[0]),
                p0[1] + w * (p1[1] - p0[1]),
                p0[2] + w * (p1[2] - p0[2]),
            )
    return waypoints[-1][1]


def _without(log: IngestedLog, frame: str, start_s: float, end_s: float) -> IngestedLog:
    """``log`` with the poses of ``frame`` in ``[start_s, end_s)`` lost."""
    poses = log.poses.filter(
        ~(
            (pl.col("frame") == frame)
            & (pl.col("t_ns") >= round(start_s * SECOND))
            & (pl.col("t_ns") < round(end_s * SECOND))
        )
    )
    return replace(log, poses=poses)


def test_a_carry_the_tracker_did_not_see_is_still_the_move_with_lower_confidence() -> None:
    """Cube a vanishes as it is lifted off the table and reappears on b: seen only at rest."""
    log = _without(_carried_cube_log(), "a", 0.97, 2.63)
    series = evaluate(log, VOCAB)
    assert series.has_unknown
    trajectory = segment(log, series, VOCAB)
    assert [str(a) for a in trajectory.actions] == ["pick(a)", "stack(a,b)"]
    pick, stack = trajectory.steps
    assert {pick.source, stack.source} == {"segmented"}
    seen = segment(_carried_cube_log(), evaluate(_carried_cube_log(), VOCAB), VOCAB)
    assert max(pick.confidence, stack.confidence) <= 0.6 < min(s.confidence for s in seen.steps)
    # seen at rest before and after; in between held, on nothing, but where in the air unknown
    assert not pick.pre_unknown and not stack.post_unknown
    assert Atom.parse("on_table(a)") in pick.pre and Atom.parse("on(a,b)") in stack.post
    held = _state("holding(a)", "clear(b)", "on_table(b)")
    assert held <= pick.post and held <= stack.pre
    assert _state("near(a,b)", "left_of(b,a)", "upright(a)") <= pick.post_unknown
    assert not {Atom.parse("holding(a)"), Atom.parse("on_table(a)")} & pick.post_unknown


def _hidden_rest_log(a_lost: tuple[float, float], a_lands_on_b: bool) -> IngestedLog:
    """Cube c is carried across the table from 1.0 s to 2.0 s; cube a rests by b and is lost
    over ``a_lost`` (s): it stays where it was, or reappears on b."""
    period = round(SECOND / 30)
    c_path = [
        (0.0, (0.3, 0.2, 0.02)),
        (1.0, (0.3, 0.2, 0.02)),
        (1.2, (0.3, 0.2, 0.15)),
        (1.8, (0.3, -0.2, 0.15)),
        (2.0, (0.3, -0.2, 0.02)),
    ]
    a_end = (0.5, 0.0, 0.06) if a_lands_on_b else (0.5, 0.2, 0.02)
    samples = {
        "a": [
            (k * period, (0.5, 0.2, 0.02) if k * period < a_lost[0] * SECOND else a_end, IDENTITY)
            for k in range(151)
        ],
        "b": [(k * period, (0.5, 0.0, 0.02), IDENTITY) for k in range(151)],
        "c": [(k * period, _along(c_path, k * period / SECOND), IDENTITY) for k in range(151)],
    }
    objects = [TABLE, *(SceneObject(n, "block", CUBE) for n in "abc")]
    log = make_log(objects, {"table": [(0, *TABLE_POSE)], **samples})
    return _without(log, "a", *a_lost)


def test_a_cube_hidden_at_rest_makes_no_move_and_the_steps_say_what_was_unknown() -> None:
    log = _hidden_rest_log((0.5, 6.0), a_lands_on_b=False)  # lost from 0.5 s to the end
    series = evaluate(log, VOCAB)
    trajectory = segment(log, series, VOCAB)
    assert [str(a) for a in trajectory.actions] == ["pick(c)", "put_down(c)"]
    pick, put_down = trajectory.steps
    # nothing moves in the calm before the pick: its pre-image is read before a was lost
    assert not pick.pre_unknown and Atom.parse("on_table(a)") in pick.pre
    assert {Atom.parse("on_table(a)"), Atom.parse("clear(b)")} <= put_down.post_unknown
    assert Atom.parse("on_table(a)") not in put_down.post
    assert Atom.parse("on_table(c)") in put_down.post and pick.confidence == 1.0


def test_a_move_never_seen_is_inferred_from_the_changed_rest() -> None:
    """Cube a is lost from 0.5 s to 3.5 s, while the hand carries c, and reappears on b."""
    log = _hidden_rest_log((0.5, 3.5), a_lands_on_b=True)
    trajectory = segment(log, evaluate(log, VOCAB), VOCAB)
    assert [str(a) for a in trajectory.actions] == [
        "pick(c)",
        "put_down(c)",
        "pick(a)",
        "stack(a,b)",
    ]
    seen, inferred = trajectory.steps[:2], trajectory.steps[2:]
    assert {s.source for s in seen} == {"segmented"} and {s.source for s in inferred} == {
        "inferred"
    }
    assert all(s.confidence <= 0.3 for s in inferred) and all(s.confidence == 1 for s in seen)
    # placed where the hand was free: after c was set down, before a reappeared
    assert seen[1].end_ns <= inferred[0].start_ns and inferred[1].end_ns <= 3.5 * SECOND
    assert "[inferred 0.30" in trajectory.to_text()
    assert Atom.parse("on(a,b)") in trajectory.final_state


def _ingest_human(demo: HumanDemo, tmp: Path) -> LogicalTrajectory:
    scene = read_scene(demo.scene_file)
    path = demo.path
    if demo.format == "foundationpose":
        path = tmp / f"{demo.path.name}.mcap"
        import_poses(demo.path, path, scene)
    return ingest(path, IngestConfig(reader=reader_config(scene))).trajectory


@pytest.mark.parametrize("fmt", ["ros2", "foundationpose"])
@pytest.mark.parametrize(("noise", "drop"), [(0.0, 0.0), (1.0, 0.0), (2.0, 0.05)])
def test_a_person_stacking_three_cubes_is_two_picks_and_two_stacks(
    fmt: Format, noise: float, drop: float, tmp_path: Path
) -> None:
    """The issue's recording: a ROS 2 bag (or FoundationPose folder) of a person stacking three
    cubes, camera-frame poses at 30 Hz, the cube tilting in the hand, pauses between moves."""
    tracker = TrackerConfig(noise_mm=noise, noise_deg=noise, drop_rate=drop)
    out = tmp_path / ("fp" if fmt == "foundationpose" else "bag.mcap")
    demo = record_human_demo("stacking", 3, 0, out, HumanConfig(tracker=tracker), format=fmt)
    trajectory = _ingest_human(demo, tmp_path)
    assert trajectory.actions == demo.actions
    assert [a.name for a in trajectory.actions] == ["pick", "stack", "pick", "stack"]
    assert all(s.confidence >= 0.75 for s in trajectory.steps)  # lost frames lower it a little
    for step, move in zip(trajectory.steps[::2], demo.moves, strict=True):
        assert step.start_ns <= move.start_ns + SECOND // 3  # found where it happened


@pytest.mark.parametrize(
    ("task", "n"),
    [("unstacking", 3), ("sorting", 3), ("hanoi", 3), ("cooking", 2), ("table_cleaning", 3)],
)
def test_human_demos_of_the_tasks_segment_at_3_mm_3_degrees_10_percent_lost(
    task: str, n: int, tmp_path: Path
) -> None:
    tracker = TrackerConfig(noise_mm=3.0, noise_deg=3.0, drop_rate=0.1)
    demo = record_human_demo(task, n, 1, tmp_path / "h.mcap", HumanConfig(tracker=tracker))
    assert _ingest_human(demo, tmp_path).actions == demo.actions
