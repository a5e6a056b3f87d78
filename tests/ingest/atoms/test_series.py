from __future__ import annotations

import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import polars as pl
import pytest

from dominfer.errors import IngestError
from dominfer.ingest.atoms.series import (
    ABSENT_GRIPPER_POSITION,
    OPEN_GRIPPER_WIDTH,
    AtomSeries,
    SeriesConfig,
    align,
    clock,
    evaluate,
    remove_flickers,
)
from dominfer.ingest.tables import ATOM_SCHEMA, ATOM_STATUS_SCHEMA, IngestedLog
from dominfer.log_format import GRIPPER_FRAME, GRIPPER_WIDTH, SceneObject
from dominfer.logic.atoms import Atom
from dominfer.logic.vocabulary import Vocabulary
from tests.ingest.conftest_series import (
    CUBE,
    IDENTITY,
    SECOND,
    TABLE,
    TABLE_POSE,
    cube_track,
    make_log,
    two_cubes_log,
)

VOCAB = Vocabulary.default()
ON_AB = Atom("on", ("a", "b"))
ON_TABLE_A = Atom("on_table", ("a",))
CLEAR_B = Atom("clear", ("b",))


def _intervals_of(series: AtomSeries, atom: Atom) -> list[tuple[int, int]]:
    rows = series.intervals().filter(pl.col("atom") == str(atom))
    return list(zip(rows["t_start_ns"].to_list(), rows["t_end_ns"].to_list(), strict=True))


# --- the two-cube log ------------------------------------------------------------------------


def test_two_cubes_stacked_at_one_second_give_the_right_atoms_and_times() -> None:
    series = evaluate(two_cubes_log(rate_hz=20.0), VOCAB, SeriesConfig(rate_hz=20.0))
    assert series.num_steps == 41 and series.ticks[-1] == 2 * SECOND
    assert series.end_ns == 2 * SECOND + SECOND // 20
    assert _intervals_of(series, ON_AB) == [(SECOND, series.end_ns)]
    assert _intervals_of(series, ON_TABLE_A) == [(0, SECOND)]
    assert _intervals_of(series, CLEAR_B) == [(0, SECOND)]
    assert _intervals_of(series, Atom("on_table", ("b",))) == [(0, series.end_ns)]
    assert ON_AB not in series.state_at_time(SECOND - 1)
    assert ON_AB in series.state_at_time(SECOND)
    assert {ON_AB, CLEAR_B, ON_TABLE_A} <= set(series.changed_atoms())
    assert Atom("on_table", ("b",)) not in series.changed_atoms()


def test_no_gripper_means_a_hand_far_away_and_empty() -> None:
    log = two_cubes_log()
    _, scene = align(log)
    assert np.allclose(scene.gripper_position, ABSENT_GRIPPER_POSITION)
    assert np.allclose(scene.gripper_width, OPEN_GRIPPER_WIDTH)
    series = evaluate(log, VOCAB)
    assert series.column(Atom("hand_empty")).all()
    assert not series.column(Atom("holding", ("a",))).any()


def test_a_tracked_gripper_closed_on_a_cube_holds_it() -> None:
    log = two_cubes_log()
    gripper = cube_track(30.0, 2.0, lambda t: (0.5, 0.2, 0.02))  # at cube a until it jumps
    widths = [
        (t, GRIPPER_FRAME, GRIPPER_WIDTH, 0.036 if t < SECOND else 0.08) for t, _, _ in gripper
    ]
    with_gripper = make_log(
        log.scene.objects,
        {
            **_poses_by_frame(log),
            GRIPPER_FRAME: [(t, p, (1.0, 0.0, 0.0, 0.0)) for t, p, _ in gripper],
        },
        widths,
    )
    series = evaluate(with_gripper, VOCAB)
    holding = series.column(Atom("holding", ("a",)))
    assert holding[series.ticks < SECOND].all() and not holding[series.ticks >= SECOND].any()
    assert not series.column(Atom("hand_empty"))[series.ticks < SECOND].any()


Samples = dict[str, list[tuple[int, tuple[float, ...], tuple[float, ...]]]]


def _poses_by_frame(log: IngestedLog) -> Samples:
    out: Samples = {}
    for row in log.poses.iter_rows(named=True):
        out.setdefault(row["frame"], []).append(
            (
                row["t_ns"],
                (row["x"], row["y"], row["z"]),
                (row["qx"], row["qy"], row["qz"], row["qw"]),
            )
        )
    return out


# --- the clock -----------------------------------------------------------------------------------


def test_rate_hz_sets_the_number_of_ticks() -> None:
    log = two_cubes_log(duration_s=2.0, rate_hz=20.0)  # samples every 50 ms up to 2 s
    assert len(clock(log, SeriesConfig(rate_hz=30.0))) == 61
    assert len(clock(log, SeriesConfig(rate_hz=10.0))) == 21
    slow = evaluate(log, VOCAB, SeriesConfig(rate_hz=10.0))
    assert slow.values.shape == (21, len(slow.atoms))
    assert np.array_equal(slow.ticks, np.arange(21) * 100_000_000)


def test_one_object_stamped_decades_off_is_refused_before_the_clock_is_allocated() -> None:
    log = two_cubes_log()
    poses = _poses_by_frame(log)
    decades = 68 * 365 * 86400 * SECOND  # 68 years: 7e10 ticks, hundreds of GiB of poses
    poses["b"] = [(t + decades, p, q) for t, p, q in poses["b"]]
    late = make_log(log.scene.objects, poses)
    with pytest.raises(
        IngestError,
        match=r"handmade\.mcap: the poses span 68\.0 years, from t=0 ns \(the first pose of "
        r"'a'\) to t=\d+ ns \(the last pose of 'b'\): 643\d+ ticks at 30 Hz, more than "
        r"max_ticks=1000000 \(a timestamp is likely far off",
    ):
        evaluate(late, VOCAB)
    hours = 3 * 3600 * SECOND  # 324,000 ticks at 30 Hz: a long log, within the default limit
    poses["b"] = [(t - decades + hours, p, q) for t, p, q in poses["b"]]
    long = make_log(log.scene.objects, poses)
    assert len(clock(long)) == 3 * 3600 * 30 + 61
    with pytest.raises(IngestError, match=r"span 3\.0 hours.*more than max_ticks=100000 "):
        clock(long, SeriesConfig(max_ticks=100_000))


def test_a_late_first_pose_is_back_filled_and_a_gap_keeps_the_last_pose() -> None:
    log = two_cubes_log()
    poses = _poses_by_frame(log)
    poses["b"] = [
        s for s in poses["b"] if 0.5 * SECOND <= s[0] < 0.8 * SECOND or s[0] > 1.5 * SECOND
    ]
    poses["b"][-1] = (poses["b"][-1][0], (0.5, 0.0, 0.5), IDENTITY)  # b's last sample is up high
    ticks, scene = align(make_log(log.scene.objects, poses))
    b = scene.index("b")
    assert np.allclose(scene.positions[ticks < 0.5 * SECOND, b], (0.5, 0.0, 0.02))  # back-filled
    gap = (ticks >= 0.8 * SECOND) & (ticks <= 1.5 * SECOND)
    assert np.allclose(scene.positions[gap, b], (0.5, 0.0, 0.02))  # carried forward
    assert np.allclose(scene.positions[-1, b], (0.5, 0.0, 0.5))


def test_max_gap_turns_a_long_gap_into_an_error() -> None:
    log = two_cubes_log()
    poses = _poses_by_frame(log)
    poses["b"] = [s for s in poses["b"] if not 0.8 * SECOND < s[0] < 1.5 * SECOND]
    gappy = make_log(log.scene.objects, poses)
    align(gappy, SeriesConfig(max_gap_s=1.0))
    message = r"frame 'b' has no pose for 0\.733 s, from t=799999992 ns to t=1533333318 ns, more"
    with pytest.raises(IngestError, match=message + r" than max_gap_s=0\.5 \(raise max_gap_s"):
        align(gappy, SeriesConfig(max_gap_s=0.5))
    poses["b"] = [s for s in poses["b"] if s[0] < 1.2 * SECOND]  # lost until the end
    with pytest.raises(IngestError, match=r"frame 'b' .* to t=1999999980 ns"):
        align(make_log(log.scene.objects, poses), SeriesConfig(max_gap_s=0.5))


def test_an_object_without_any_pose_is_an_error() -> None:
    log = two_cubes_log()
    objects = (*log.scene.objects, SceneObject("c", "block", CUBE))
    with pytest.raises(IngestError, match=r"no pose at all for object\(s\) c"):
        align(make_log(objects, _poses_by_frame(log)))


def test_an_empty_log_is_an_error() -> None:
    with pytest.raises(IngestError, match="no poses"):
        align(make_log([TABLE], {}))


def test_properties_are_matched_as_of_each_tick() -> None:
    food = SceneObject("food0", "food", (0.04, 0.04, 0.03))
    poses = {"table": [(0, *TABLE_POSE)], "food0": cube_track(30.0, 2.0, lambda t: (0.5, 0, 0.015))}
    dirt = [(int(0.4 * SECOND), "food0", "dirt", 1.0), (SECOND, "food0", "dirt", 0.0)]
    unknown = [(0, "food0", "smell", 3.0), (0, "ghost", "dirt", 1.0)]
    series = evaluate(make_log([TABLE, food], poses, dirt + unknown), VOCAB)
    cleaned = Atom("cleaned", ("food0",))
    # before the first sample the first value holds (dirty), from 1 s on it is clean
    first_clean = series.ticks[series.ticks >= SECOND][0]
    assert _intervals_of(series, cleaned) == [(int(first_clean), series.end_ns)]


def test_an_object_without_a_property_has_none() -> None:
    _, scene = align(two_cubes_log())
    assert np.isnan(scene.property("dirt")).all()


# --- the minimum-duration filter -----------------------------------------------------------------


def _flicker_log(base_on_b: bool, ticks: int) -> IngestedLog:
    """Cube a on b (or on the table), switching to the other for ``ticks`` ticks from 1 s."""
    period = round(SECOND / 30)
    start = 30  # tick of 1 s at 30 Hz

    def a_at(k: int) -> tuple[float, float, float]:
        on_b = base_on_b != (start <= k < start + ticks)
        return (0.5, 0.0, 0.06) if on_b else (0.5, 0.2, 0.02)

    objects = [TABLE, SceneObject("a", "block", CUBE), SceneObject("b", "block", CUBE)]
    poses = {
        "table": [(0, *TABLE_POSE)],
        "a": [(k * period, a_at(k), IDENTITY) for k in range(61)],
        "b": [(k * period, (0.5, 0.0, 0.02), IDENTITY) for k in range(61)],
    }
    return make_log(objects, poses)


@pytest.mark.parametrize("base_on_b", [True, False], ids=["on-off-on", "off-on-off"])
@pytest.mark.parametrize(("ticks", "kept"), [(1, False), (2, False), (3, True), (5, True)])
def test_changes_shorter_than_min_duration_are_flickers(
    base_on_b: bool, ticks: int, kept: bool
) -> None:
    log = _flicker_log(base_on_b, ticks)
    config = SeriesConfig(rate_hz=30.0, min_duration_s=0.1)  # 3 ticks
    assert config.min_ticks == 3
    column = evaluate(log, VOCAB, config).column(ON_AB)
    raw = evaluate(log, VOCAB, replace(config, min_duration_s=0.0)).column(ON_AB)
    assert raw[30 : 30 + ticks].tolist() == [not base_on_b] * ticks  # the change is in the data
    if kept:
        assert np.array_equal(column, raw)
    else:
        assert column.tolist() == [base_on_b] * 61


def test_remove_flickers_keeps_the_previous_value_through_chatter() -> None:
    raw = np.array(
        [[1, 1, 1, 0, 1, 0, 1, 0, 0, 0, 0, 1]],  # long 1s, chatter, long 0s, a last-tick glitch
        dtype=bool,
    ).T
    assert remove_flickers(raw, 3)[:, 0].tolist() == [1, 1, 1, 1, 1, 1, 1, 0, 0, 0, 0, 0]
    start_glitch = np.array([[0, 1, 1, 1, 1]], dtype=bool).T
    assert remove_flickers(start_glitch, 3)[:, 0].tolist() == [1, 1, 1, 1, 1]
    no_long_run = np.array([[0, 1, 0, 1]], dtype=bool).T
    assert remove_flickers(no_long_run, 3)[:, 0].tolist() == [0, 1, 0, 1]
    assert np.array_equal(remove_flickers(raw, 1), raw)
    both = np.concatenate([raw, raw[::-1]], axis=1)  # runs never cross from one atom to the next
    filtered = remove_flickers(both, 3)
    assert np.array_equal(filtered[:, 1], remove_flickers(raw[::-1], 3)[:, 0])


def test_bad_config_is_refused() -> None:
    with pytest.raises(IngestError, match="rate_hz"):
        SeriesConfig(rate_hz=0)
    with pytest.raises(IngestError, match="min_duration_s"):
        SeriesConfig(min_duration_s=-1)
    with pytest.raises(IngestError, match="max_gap_s"):
        SeriesConfig(max_gap_s=0.0)
    with pytest.raises(IngestError, match="max_ticks must be a positive integer"):
        SeriesConfig(max_ticks=0)
    with pytest.raises(IngestError, match="max_unseen_frames"):
        SeriesConfig(max_unseen_frames=0.5)


# --- the series value ----------------------------------------------------------------------------


def test_intervals_match_the_matrix() -> None:
    series = evaluate(_flicker_log(True, 5), VOCAB)
    table = series.intervals()
    assert table.schema == pl.Schema(ATOM_SCHEMA)
    rebuilt = np.zeros_like(series.values)
    bounds = [*series.ticks.tolist(), series.end_ns]
    index = {str(a): i for i, a in enumerate(series.atoms)}
    for atom, predicate, start, end in table.iter_rows():
        assert predicate == atom.split("(")[0]
        a = index[atom]
        first, after = bounds.index(start), bounds.index(end)
        assert first < after
        assert after == len(series.ticks) or not series.values[after, a]  # maximal
        rebuilt[first:after, a] = True
    assert np.array_equal(rebuilt, series.values)


def test_state_lookups() -> None:
    series = evaluate(two_cubes_log(rate_hz=20.0), VOCAB, SeriesConfig(rate_hz=20.0))
    assert ON_AB in series.state_at(-1) and ON_AB not in series.state_at(0)
    assert series.state_before(SECOND) == series.state_at(19)
    assert series.state_from(SECOND) == series.state_at(20)
    assert series.state_from(10 * SECOND) == series.state_at(-1)
    assert series.state_before(-5) == series.state_at(0)
    with pytest.raises(IngestError, match="before the series"):
        series.state_at_time(-1)
    with pytest.raises(IngestError, match="outside the series"):
        series.state_at(41)
    with pytest.raises(IngestError, match="no atom"):
        series.column(Atom("on", ("b", "nothing")))
    assert list(series.atoms) == sorted(series.atoms)
    assert not series.values.flags.writeable


def test_ingest_needs_no_simulator() -> None:
    code = (
        "import sys, dominfer.ingest.atoms.series, dominfer.ingest.atoms.trajectory, "
        "dominfer.ingest.segment.segmentation; "
        "bad = [m for m in ('pybullet', 'torch', 'dominfer.sim') if m in sys.modules]; "
        "print(', '.join(bad)); sys.exit(1 if bad else 0)"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stdout + proc.stderr


# --- what was not seen ---------------------------------------------------------------------------


def _lose(log: IngestedLog, frame: str, start_s: float, end_s: float) -> IngestedLog:
    """``log`` with the poses of ``frame`` in ``[start_s, end_s)`` left out."""
    poses = _poses_by_frame(log)
    poses[frame] = [s for s in poses[frame] if not start_s * SECOND <= s[0] < end_s * SECOND]
    return make_log(log.scene.objects, poses)


def test_a_cube_lost_for_a_second_is_unknown_there_and_atoms_parquet_says_so(
    tmp_path: Path,
) -> None:
    series = evaluate(_lose(two_cubes_log(), "a", 0.5, 1.5), VOCAB)  # a is stacked unseen
    inside = (series.ticks > 0.5 * SECOND) & (series.ticks < 1.5 * SECOND - 1)
    for atom in (ON_AB, ON_TABLE_A, CLEAR_B, Atom("near", ("a", "b"))):
        assert series.unknown_column(atom)[inside].all(), atom
        assert not series.unknown_column(atom)[~inside].any(), atom
        assert not series.column(atom)[inside].any()  # neither true nor false: unknown
    assert not series.unknown_column(Atom("on_table", ("b",))).any()
    assert ON_AB in series.state_at(-1) and ON_TABLE_A in series.state_at(0)
    assert ON_AB in series.unknown_at(30) and ON_AB not in series.state_at(30)
    table = series.table()
    assert table.schema == pl.Schema(ATOM_STATUS_SCHEMA)
    rows = table.filter(pl.col("atom") == str(ON_AB)).select("t_start_ns", "status").rows()
    assert [status for _, status in rows] == ["unknown", "true"]
    assert series.unknown_intervals().height == table.filter(pl.col("status") == "unknown").height
    assert table.filter(pl.col("status") == "true").drop("status").equals(series.intervals())
    path = tmp_path / "atoms.parquet"
    table.write_parquet(path)
    assert pl.read_parquet(path).equals(table)
    # an older reader still reads its columns
    assert pl.read_parquet(path, columns=list(ATOM_SCHEMA)).height == table.height
    # what changed is what was seen to change
    assert ON_AB in series.changed_atoms()
    assert Atom("on_table", ("b",)) not in series.changed_atoms()
    bridged = series.bridged()[:, series.atoms.index(ON_AB)]
    assert not bridged[inside].any()  # unknown ticks hold the last known value: not stacked


def test_short_dropouts_are_bridged_as_before() -> None:
    dropped = _lose(two_cubes_log(), "a", 0.9, 1.2)  # 9 frames: bridged by the last pose
    series = evaluate(dropped, VOCAB)
    assert not series.has_unknown and series.table().schema == pl.Schema(ATOM_SCHEMA)
    before = evaluate(dropped, VOCAB, SeriesConfig(max_unseen_frames=None))
    assert series.table().equals(before.table()) and series.table().equals(series.intervals())
    # a lower threshold makes the same dropout unknown; None never does
    assert evaluate(dropped, VOCAB, SeriesConfig(max_unseen_frames=5)).has_unknown
    longer = _lose(two_cubes_log(), "a", 0.5, 1.5)
    assert not evaluate(longer, VOCAB, SeriesConfig(max_unseen_frames=None)).has_unknown


def test_a_series_is_never_true_and_unknown_at_once() -> None:
    series = evaluate(two_cubes_log(), VOCAB)
    unknown = np.zeros_like(series.values)
    with pytest.raises(IngestError, match="unknown has shape"):
        replace(series, unknown=unknown[1:])
    unknown[3] = series.values[3]
    with pytest.raises(IngestError, match="both true and unknown"):
        replace(series, unknown=unknown)
    assert not series.has_unknown and not series.unknowns.flags.writeable
