"""Lost frames and the atoms that depend on them: what a tracker did not see is unknown."""

from __future__ import annotations

import numpy as np
import pytest

from dominfer.errors import IngestError
from dominfer.ingest.atoms.series import (
    SeriesConfig,
    align,
    classify,
    clock,
    evaluate,
    unknown_atoms,
)
from dominfer.ingest.atoms.unseen import frame_probes, lost_ticks
from dominfer.ingest.tables import IngestedLog
from dominfer.log_format import GRIPPER_FRAME, SceneObject
from dominfer.logic.atoms import Atom
from dominfer.logic.classifiers import BoolArray
from dominfer.logic.scene import SceneArrays
from dominfer.logic.vocabulary import Vocabulary
from tests.ingest.conftest_series import (
    CUBE,
    SECOND,
    TABLE,
    TABLE_POSE,
    Sample,
    cube_track,
    make_log,
)

VOCAB = Vocabulary.default()
OBJECTS = [TABLE, SceneObject("a", "block", CUBE), SceneObject("b", "block", CUBE)]
PERIOD = SECOND // 30


def _without(samples: list[Sample], missing: tuple[float, float] | None) -> list[Sample]:
    """``samples`` with those in ``missing`` (seconds, half-open) left out."""
    if missing is None:
        return samples
    lo, hi = missing
    return [s for s in samples if not lo * SECOND <= s[0] < hi * SECOND]


def _log(
    a_missing: tuple[float, float] | None = None,
    b_rate: float = 30.0,
    gripper_missing: tuple[float, float] | None = None,
) -> IngestedLog:
    """Cubes a and b resting on the table for 3 s, ``a`` unseen over ``a_missing`` (s); with
    ``gripper_missing``, a gripper far above them, unseen over that."""
    poses = {
        "table": [(0, *TABLE_POSE)],
        "a": _without(cube_track(30.0, 3.0, lambda t: (0.5, 0.2, 0.02)), a_missing),
        "b": cube_track(b_rate, 3.0, lambda t: (0.5, 0.0, 0.02)),
    }
    if gripper_missing is not None:
        gripper = cube_track(30.0, 3.0, lambda t: (0.5, 0.2, 0.5))
        poses[GRIPPER_FRAME] = _without(gripper, gripper_missing)
    return make_log(OBJECTS, poses)


def _lost(
    log: IngestedLog, frames: tuple[str, ...] = ("a", "b"), limit: float | None = 15.0
) -> BoolArray:
    return lost_ticks(log, clock(log), frames, limit)


def test_a_long_gap_is_lost_and_a_short_one_is_bridged() -> None:
    ticks = clock(_log())
    long = _lost(_log((1.0, 2.0)))  # 30 frames unseen: more than 15 of its periods
    at = np.flatnonzero(long[:, 0])
    assert ticks[at[0]] > 1.0 * SECOND - PERIOD and ticks[at[-1]] < 2.0 * SECOND
    assert len(at) == 30 and not long[:, 1].any()
    assert not _lost(_log((1.0, 1.3))).any()  # 9 frames: a dropout, bridged
    assert not _lost(_log((1.0, 2.0)), limit=None).any()  # the old rule: the last pose holds
    assert not _lost(_log((1.0, 2.0)), limit=40.0).any()  # the threshold is the option's


def test_losing_a_frame_at_the_ends_counts_too() -> None:
    start = _lost(_log((0.0, 0.99)))[:, 0]  # its first 30 frames
    end = _lost(_log((2.0, 3.1)))[:, 0]  # its last 30
    assert start[:30].all() and not start[30:].any()
    assert end[-30:].all() and not end[:-30].any()


def test_each_frame_is_measured_by_its_own_rate_and_fixtures_are_never_lost() -> None:
    slow = _log(b_rate=3.0)  # b at 3 Hz: a third of a second between poses is no loss
    assert not _lost(slow).any()
    table_only = _lost(slow, frames=("table",))
    assert not table_only.any()


def _scene() -> SceneArrays:
    return align(_log())[1]


def test_the_probes_find_which_atoms_depend_on_which_pose() -> None:
    scene = _scene()
    atoms, _ = classify(VOCAB, scene)
    rows = [scene.index("a"), scene.index("b"), scene.num_objects]  # a, b and the gripper
    probes = frame_probes(scene, rows, [scene.index("a"), scene.index("b")])
    _, values = classify(VOCAB, probes.scene)
    depends = probes.dependence(values)

    def on(row: int) -> set[str]:
        return {str(atoms[i]) for i in np.flatnonzero(depends[row])}

    a, b, gripper = (on(r) for r in rows)
    assert {"on(a,b)", "on(b,a)", "on_table(a)", "clear(a)", "clear(b)", "upright(a)"} <= a
    assert {"left_of(a,b)", "left_of(b,a)", "near(a,b)", "holding(a)", "hand_empty()"} <= a
    assert "on_table(b)" not in a and "upright(b)" not in a and "holding(b)" not in a
    assert {"smaller(a,b)", "smaller(b,a)"}.isdisjoint(a | b | gripper)  # sizes, no pose
    assert {"holding(a)", "holding(b)", "hand_empty()"} == gripper


def test_an_unseen_carried_object_is_held_and_on_nothing_but_elsewhere_unknown() -> None:
    scene = _scene()
    atoms, _ = classify(VOCAB, scene)
    steps = scene.num_steps
    lost = np.zeros((steps, scene.num_objects), dtype=np.bool_)
    lost[10:20, scene.index("a")] = True
    carried = np.zeros_like(lost)
    carried[10:20, scene.index("a")] = True
    resting = unknown_atoms(VOCAB, scene, atoms, lost)
    held = unknown_atoms(VOCAB, scene, atoms, lost, carried)
    index = {str(a): i for i, a in enumerate(atoms)}
    for name in ("on_table(a)", "on(a,b)", "clear(b)", "holding(a)", "hand_empty()", "near(a,b)"):
        assert resting[10:20, index[name]].all() and not resting[:10, index[name]].any(), name
    for name in ("on_table(a)", "on(a,b)", "clear(b)", "holding(a)", "hand_empty()"):
        assert not held[:, index[name]].any(), name  # implied by the carry
    for name in ("near(a,b)", "left_of(a,b)", "above(a,b)", "upright(a)"):
        assert held[10:20, index[name]].all(), name  # where in the air is not known
    assert not held[:, index["on_table(b)"]].any()


@pytest.mark.parametrize("frames", [15.0, 1.0])
def test_the_threshold_is_checked(frames: float) -> None:
    assert SeriesConfig(max_unseen_frames=frames).max_unseen_frames == frames


@pytest.mark.parametrize("bad", [0.5, 0, -3.0, float("nan"), float("inf"), True])
def test_a_bad_threshold_is_refused(bad: float) -> None:
    with pytest.raises(IngestError, match="max_unseen_frames"):
        SeriesConfig(max_unseen_frames=bad)


def test_a_lost_gripper_makes_its_atoms_unknown() -> None:
    series = evaluate(_log(gripper_missing=(1.0, 2.0)), VOCAB)
    middle = series.index_at_or_before(int(1.5 * SECOND))
    grip = {Atom.parse(t) for t in ("holding(a)", "holding(b)", "hand_empty()")}
    assert series.unknown_at(middle) == grip
    assert not series.unknown_at(5) and Atom.parse("hand_empty()") in series.state_at(5)
