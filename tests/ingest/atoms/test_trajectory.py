from __future__ import annotations

import json
from collections.abc import Callable, Iterator
from dataclasses import replace
from pathlib import Path

import polars as pl
import pytest

from dominfer.errors import IngestError
from dominfer.ingest.atoms.series import SeriesConfig, evaluate
from dominfer.ingest.atoms.trajectory import (
    TRAJECTORY_SCHEMA,
    LogicalTrajectory,
    TrajectoryStep,
    from_labels,
)
from dominfer.log_format import ActionLabel
from dominfer.logic.action import GroundAction
from dominfer.logic.atoms import Atom
from dominfer.logic.tasks import TASKS
from dominfer.logic.vocabulary import Vocabulary
from dominfer.rollout.demonstrator import DemoResult, record_demo
from tests.ingest.conftest_series import SECOND, ingest_file, two_cubes_log

VOCAB = Vocabulary.default()
ON_AB = Atom("on", ("a", "b"))
ON_TABLE_A = Atom("on_table", ("a",))


def _stack_label(start_s: float, end_s: float) -> ActionLabel:
    return ActionLabel("stack", ("a", "b"), round(start_s * SECOND), round(end_s * SECOND))


def _handmade() -> LogicalTrajectory:
    series = evaluate(two_cubes_log(rate_hz=20.0), VOCAB, SeriesConfig(rate_hz=20.0))
    return from_labels(series, [_stack_label(0.5, 1.2)])


def test_labels_take_the_state_before_the_start_and_after_the_end() -> None:
    series = evaluate(two_cubes_log(rate_hz=20.0), VOCAB, SeriesConfig(rate_hz=20.0))
    # a label that starts on the tick of the change still sees the state before it
    trajectory = from_labels(series, [_stack_label(1.0, 1.0 + 1e-9)])
    (step,) = trajectory.steps
    assert step.action == GroundAction("stack", ("a", "b"))
    assert step.source == "label" and step.confidence == 1.0
    assert ON_TABLE_A in step.pre and ON_AB not in step.pre
    assert ON_AB in step.post and ON_TABLE_A not in step.post
    assert ON_AB in step.added and ON_TABLE_A in step.deleted
    assert step.pre == series.state_at(19) and step.post == series.state_at(20)
    assert trajectory.initial_state == series.state_at(0)
    assert trajectory.final_state == series.state_at(-1)
    assert trajectory.source == "handmade.mcap"


def test_labels_past_the_ends_of_the_log_are_clamped() -> None:
    series = evaluate(two_cubes_log(rate_hz=20.0), VOCAB, SeriesConfig(rate_hz=20.0))
    early = ActionLabel("pick", ("a",), 0, 1)
    late = ActionLabel("stack", ("a", "b"), SECOND, 5 * SECOND)
    trajectory = from_labels(series, [late, early])  # given out of order
    assert [s.action.name for s in trajectory.steps] == ["pick", "stack"]
    assert trajectory.steps[0].pre == series.state_at(0)
    assert trajectory.steps[1].post == series.state_at(-1)


def test_json_round_trip_is_equal_and_readable() -> None:
    trajectory = _handmade()
    text = trajectory.to_json()
    assert LogicalTrajectory.from_json(text) == trajectory
    data = json.loads(text)
    assert data["schema"] == TRAJECTORY_SCHEMA
    step = data["steps"][0]
    assert step["action"] == "stack(a,b)"
    assert "on(a,b)" in step["post"] and step["post"] == sorted(step["post"])
    assert step["source"] == "label" and step["confidence"] == 1.0
    assert text.count("\n") > 10  # indented, one item a line


def test_a_segmented_step_round_trips_with_its_confidence() -> None:
    step = TrajectoryStep(
        GroundAction("hand_wave"), 1, 2, frozenset(), frozenset(), "segmented", 0.5
    )
    trajectory = LogicalTrajectory("x.mcap", (step,), frozenset({Atom("hand_empty")}), frozenset())
    assert LogicalTrajectory.from_json(trajectory.to_json().encode()) == trajectory


def test_unknown_atoms_round_trip_and_are_written_only_when_there_are_some() -> None:
    plain = _handmade()
    assert "_unknown" not in plain.to_json()  # a fully observed trajectory reads as before
    step = TrajectoryStep(
        GroundAction("stack", ("a", "b")),
        1,
        2,
        frozenset({ON_TABLE_A}),
        frozenset({ON_AB}),
        pre_unknown=frozenset({Atom("clear", ("b",))}),
    )
    trajectory = LogicalTrajectory("x.mcap", (step,), step.pre, step.post)
    data = json.loads(trajectory.to_json())
    assert data["steps"][0]["pre_unknown"] == ["clear(b)"]
    assert "post_unknown" not in data["steps"][0]
    back = LogicalTrajectory.from_json(trajectory.to_json())
    assert back == trajectory and back.steps[0].pre_unknown == {Atom("clear", ("b",))}


def test_labels_carry_the_atoms_unknown_around_them() -> None:
    log = two_cubes_log(rate_hz=20.0)
    poses = log.poses.filter(
        ~((pl.col("frame") == "a") & (pl.col("t_ns") >= SECOND) & (pl.col("t_ns") < 2 * SECOND))
    )
    series = evaluate(replace(log, poses=poses), VOCAB, SeriesConfig(rate_hz=20.0))
    # a is lost from its landing on b to the end of the log: the label's end sees nothing of it
    (step,) = from_labels(series, [_stack_label(0.5, 1.2)]).steps
    assert not step.pre_unknown and ON_TABLE_A in step.pre
    assert {ON_AB, ON_TABLE_A, Atom("clear", ("b",))} <= step.post_unknown
    assert ON_AB not in step.post and ON_AB not in step.added  # not seen to be stacked
    assert ON_TABLE_A not in step.deleted  # nor seen to leave the table
    assert "unknown 0 before" in LogicalTrajectory("x", (step,), step.pre, step.post).to_text()


def test_an_inferred_step_round_trips() -> None:
    step = TrajectoryStep(
        GroundAction("stack", ("a", "b")), 1, 2, frozenset(), frozenset({ON_AB}), "inferred", 0.2
    )
    trajectory = LogicalTrajectory("x.mcap", (step,), frozenset(), step.post)
    assert LogicalTrajectory.from_json(trajectory.to_json()) == trajectory
    assert "[inferred 0.20]" in trajectory.to_text()


def test_to_text_has_one_line_per_step_with_the_changes() -> None:
    text = _handmade().to_text()
    lines = text.splitlines()
    (step_line,) = [line for line in lines if "stack(a,b)" in line]
    assert "+on(a,b)" in step_line and "-on_table(a)" in step_line and "-clear(b)" in step_line
    assert "[label]" in step_line
    assert lines[0] == "handmade.mcap: 1 step(s)"


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (lambda d: d.update(schema="dominfer.trajectory/99"), "schema"),
        (lambda d: d.pop("final_state"), "missing key"),
        (lambda d: d.update(extra=1), "unknown key"),
        (lambda d: d["steps"][0].update(action="stack a b"), "cannot read action"),
        (lambda d: d["steps"][0].update(pre=["on(a,"]), "cannot read atom"),
        (lambda d: d["steps"][0].update(confidence=2.0), "confidence"),
        (lambda d: d["steps"][0].update(source="guess"), "source"),
        (lambda d: d["steps"][0].update(end_ns=0), "not before"),
    ],
)
def test_bad_json_is_refused(edit: Callable[[dict[str, object]], object], message: str) -> None:
    data = json.loads(_handmade().to_json())
    edit(data)
    with pytest.raises(IngestError, match=message):
        LogicalTrajectory.from_json(json.dumps(data))


def test_not_json_is_refused() -> None:
    with pytest.raises(IngestError, match="not valid JSON"):
        LogicalTrajectory.from_json("{", where="t.json")


def test_a_labelled_step_has_full_confidence() -> None:
    with pytest.raises(IngestError, match=r"confidence 1\.0"):
        TrajectoryStep(GroundAction("pick", ("a",)), 0, 1, frozenset(), frozenset(), "label", 0.9)


# --- simulated demos -----------------------------------------------------------------------------


@pytest.fixture(scope="module")
def labelled_demo(
    tmp_path_factory: pytest.TempPathFactory,
) -> Iterator[Callable[[str, int], DemoResult]]:
    cache: dict[tuple[str, int], DemoResult] = {}
    root: Path = tmp_path_factory.mktemp("labelled")

    def record(task: str, n: int) -> DemoResult:
        if (task, n) not in cache:
            cache[task, n] = record_demo(task, n, 0, root / f"{task}-{n}.mcap")
        return cache[task, n]

    yield record


CASES = [(t, 2) for t in sorted(TASKS)] + [("stacking", 3), ("hanoi", 3), ("cooking", 3)]


@pytest.mark.parametrize(("task", "n"), CASES)
def test_a_labelled_demo_ingests_to_the_executed_trajectory(
    task: str, n: int, labelled_demo: Callable[[str, int], DemoResult]
) -> None:
    result = labelled_demo(task, n)
    log = ingest_file(result.path)
    trajectory = from_labels(evaluate(log, VOCAB), log.actions)
    assert trajectory.actions == tuple(t.action for t in result.transitions)
    for step, executed in zip(trajectory.steps, result.transitions, strict=True):
        assert (step.start_ns, step.end_ns) == (executed.start_ns, executed.end_ns)
        assert step.pre == executed.pre, f"{step.action}: pre-image differs"
        assert step.post == executed.post, f"{step.action}: post-image differs"
    assert trajectory.initial_state == result.transitions[0].pre
    assert trajectory.final_state == result.final_state
    assert LogicalTrajectory.from_json(trajectory.to_json()) == trajectory
