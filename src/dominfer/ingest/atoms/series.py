"""Predicate time series: every frame on one clock, every classifier evaluated, flickers removed.

:func:`align` resamples an :class:`~dominfer.ingest.tables.IngestedLog` onto a common clock with
as-of joins and returns the :class:`~dominfer.logic.scene.SceneArrays` the classifiers read;
:func:`evaluate` runs every classifier of a vocabulary over it, drops changes that last less than
a minimum duration (tracker jitter) and returns an :class:`AtomSeries`: the truth of every ground
atom at every tick, three-valued — true, false, or unknown where a frame it depends on was lost
(:mod:`~dominfer.ingest.atoms.unseen`: not seen for longer than
``SeriesConfig.max_unseen_frames`` of its frame periods) — with its intervals as a table in
:data:`~dominfer.ingest.tables.ATOM_SCHEMA` (:data:`~dominfer.ingest.tables.ATOM_STATUS_SCHEMA`
when some are unknown).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np
import polars as pl
from numpy.typing import NDArray

from dominfer.errors import IngestError, LogicError
from dominfer.ingest.atoms.unseen import carried_probes, frame_probes, lost_ticks
from dominfer.ingest.tables import ATOM_SCHEMA, ATOM_STATUS_SCHEMA, IngestedLog
from dominfer.log_format import GRIPPER_FRAME, GRIPPER_WIDTH
from dominfer.logic.action import State
from dominfer.logic.atoms import Atom
from dominfer.logic.classifiers import BoolArray
from dominfer.logic.geometry import FloatArray
from dominfer.logic.registry import registry
from dominfer.logic.scene import SceneArrays
from dominfer.logic.vocabulary import Vocabulary

IntArray = NDArray[np.int64]

ABSENT_GRIPPER_POSITION = (0.0, 0.0, 10.0)
"""Where the gripper is taken to be when a log tracks none (a human demonstration): far away."""
OPEN_GRIPPER_WIDTH = 0.08
"""The finger distance taken when a log has no gripper width: open, so nothing is held."""
_DOWN = (1.0, 0.0, 0.0, 0.0)  # xyzw, tool pointing down

_POSE_COLUMNS = ("x", "y", "z", "qx", "qy", "qz", "qw")


@dataclass(frozen=True)
class SeriesConfig:
    """How a log is put on one clock and how its predicate series are filtered."""

    # Rate of the common clock in ticks per second; ticks run from the first to the last pose.
    rate_hz: float = 30.0
    # A change of an atom's value that lasts less than this (seconds), on→off or off→on, is a
    # flicker and is removed: the atom keeps its previous value. 0 keeps every change.
    min_duration_s: float = 0.1
    # Longest time (seconds) a frame may go without a pose, between two of its poses or from
    # its last one to the end of the log. None: a frame the tracker lost keeps its last pose
    # for as long as it is gone. A number: a longer gap is an IngestError (fixtures and frames
    # with a single pose are static and exempt).
    max_gap_s: float | None = None
    # A frame (object or gripper) not seen for longer than this many of its median frame
    # periods (the median time between two of its poses: 15 at 30 Hz is 0.5 s) is lost over
    # that gap: every atom that depends on its pose is unknown there, neither true nor false.
    # Shorter dropouts are bridged (the last pose holds). None: never unknown, a lost frame keeps
    # its last pose for as long as it is gone.
    max_unseen_frames: float | None = 15.0
    # Most clock ticks a log may have (at 30 Hz, 1,000,000 ticks are 9.3 hours). A log that
    # would need more is an IngestError before anything is allocated: usually a timestamp far
    # off (one object stamped years before the others); memory grows with ticks × atoms.
    max_ticks: int = 1_000_000

    def __post_init__(self) -> None:
        if not (isinstance(self.rate_hz, int | float) and math.isfinite(self.rate_hz)):
            raise IngestError(f"rate_hz must be a finite number, got {self.rate_hz!r}")
        if not 0 < self.rate_hz <= 1e6:
            raise IngestError(f"rate_hz must lie in (0, 1e6] ticks per second, got {self.rate_hz}")
        if not (math.isfinite(self.min_duration_s) and self.min_duration_s >= 0):
            raise IngestError(f"min_duration_s must be a number >= 0, got {self.min_duration_s}")
        if self.max_gap_s is not None and not (
            math.isfinite(self.max_gap_s) and self.max_gap_s > 0
        ):
            raise IngestError(f"max_gap_s must be a positive number or None, got {self.max_gap_s}")
        unseen = self.max_unseen_frames
        if unseen is not None and not (
            isinstance(unseen, int | float)
            and not isinstance(unseen, bool)
            and math.isfinite(unseen)
            and unseen >= 1
        ):
            raise IngestError(
                f"max_unseen_frames must be a number of frame periods >= 1, or None, got {unseen!r}"
            )
        ticks = self.max_ticks
        if isinstance(ticks, bool) or not isinstance(ticks, int) or ticks < 1:
            raise IngestError(f"max_ticks must be a positive integer, got {ticks!r}")

    @property
    def period_ns(self) -> int:
        """The clock's tick period in whole nanoseconds."""
        return max(1, round(1e9 / self.rate_hz))

    @property
    def min_ticks(self) -> int:
        """The fewest consecutive ticks a value must hold to count as a change (at least 1)."""
        return max(1, math.ceil(self.min_duration_s * self.rate_hz - 1e-9))


# --- alignment ---------------------------------------------------------------------------------


def clock(log: IngestedLog, config: SeriesConfig | None = None) -> IntArray:
    """The clock ticks (int64 ns): from the first to the last pose time, at ``config.rate_hz``.

    IngestError when that takes more than ``config.max_ticks`` ticks, naming the frames whose
    poses lie farthest apart.
    """
    return _clock(log, _tracked_poses(log), config or SeriesConfig())


def _clock(log: IngestedLog, poses: pl.DataFrame, cfg: SeriesConfig) -> IntArray:
    """:func:`clock` of ``log``, whose tracked poses are ``poses``."""
    if poses.height == 0:
        raise IngestError(f"{log.source}: the log has no poses of its scene's objects")
    times = poses.get_column("t_ns")
    start, end = int(times.min()), int(times.max())  # type: ignore[arg-type]
    period = cfg.period_ns
    count = (end - start) // period + 1
    if count > cfg.max_ticks:
        raise IngestError(_too_long(log.source, poses, count, cfg))
    ticks: IntArray = start + np.arange(count, dtype=np.int64) * period
    return ticks


def _too_long(source: object, poses: pl.DataFrame, count: int, cfg: SeriesConfig) -> str:
    """Why a clock of ``count`` ticks is refused, with the frames that span it."""
    spans = poses.group_by("frame").agg(
        pl.col("t_ns").min().alias("first"), pl.col("t_ns").max().alias("last")
    )
    first = spans.sort(["first", "frame"]).row(0, named=True)
    last = spans.sort(["last", "frame"], descending=[True, False]).row(0, named=True)
    span_s = (last["last"] - first["first"]) / 1e9
    years = span_s / (365.25 * 86400)
    length = f"{years:.1f} years" if years >= 1 else f"{span_s / 3600:.1f} hours"
    return (
        f"{source}: the poses span {length}, from t={first['first']} ns (the first pose of "
        f"{first['frame']!r}) to t={last['last']} ns (the last pose of {last['frame']!r}): "
        f"{count} ticks at {cfg.rate_hz:g} Hz, more than max_ticks={cfg.max_ticks} (a timestamp "
        "is likely far off: check the recorder's clock; for a log this long raise "
        "SeriesConfig.max_ticks or lower rate_hz)"
    )


def align(log: IngestedLog, config: SeriesConfig | None = None) -> tuple[IntArray, SceneArrays]:
    """The clock ticks and the scene at every tick: each frame's and property's latest sample.

    Every object of ``log.scene`` needs at least one pose (else IngestError). At a tick, an object
    takes its newest pose at or before the tick; before its first pose it takes its first pose
    (back-filled), and after a gap it keeps its last pose (see ``SeriesConfig.max_gap_s``; where
    the gap is longer than ``SeriesConfig.max_unseen_frames``, :func:`evaluate` makes what
    depends on that pose unknown).
    Properties are matched the same way per (object, property); an object without a property is
    NaN there. Properties of objects outside the scene, and properties no plugin registered,
    are not classifier input and are left out.

    The gripper is frame ``gripper`` with property ``gripper``/``width``. A log without a gripper
    pose (a human demonstration) gets one far above the scene
    (:data:`ABSENT_GRIPPER_POSITION`) and open, so ``holding`` is false and ``hand_empty`` true; a
    log with gripper poses but no width gets an open gripper.
    """
    cfg = config or SeriesConfig()
    samples = _tracked_poses(log)
    ticks = _clock(log, samples, cfg)
    names = log.scene.names
    every = (*names, GRIPPER_FRAME)
    keys = _codes(samples.get_column("frame"), every)
    tracked = {every[k] for k in np.flatnonzero(np.bincount(keys, minlength=len(every)))}
    missing = [n for n in names if n not in tracked]
    if missing:
        raise IngestError(
            f"{log.source}: no pose at all for object(s) {', '.join(missing)} of the scene "
            "(check the pose topic and the frame names; give a fixture no frame tracks, such as "
            "the table, its pose in the scene file passed with --scene; or leave them out of "
            "the scene)"
        )
    has_gripper = GRIPPER_FRAME in tracked
    frames = every if has_gripper else names
    if cfg.max_gap_s is not None:
        _check_gaps(log, samples, int(ticks[-1]), cfg.max_gap_s)
    poses = _asof(  # (F, T, 7)
        keys,
        samples.get_column("t_ns").to_numpy(),
        samples.select(_POSE_COLUMNS).to_numpy().astype(np.float64),
        len(frames),
        ticks,
    )
    steps = len(ticks)
    if has_gripper:
        gripper_position = poses[-1, :, :3]
        gripper_quaternion = poses[-1, :, 3:]
    else:
        gripper_position = np.broadcast_to(ABSENT_GRIPPER_POSITION, (steps, 3))
        gripper_quaternion = np.broadcast_to(_DOWN, (steps, 4))
    properties = _properties_at(log, ticks, names)
    width = properties.pop((GRIPPER_FRAME, GRIPPER_WIDTH), None)
    if width is None or not has_gripper:
        width = np.full(steps, OPEN_GRIPPER_WIDTH)
    tables: dict[str, FloatArray] = {}
    known = registry().properties
    for (obj, prop), values in sorted(properties.items()):
        if prop in known and obj in names:
            table = tables.setdefault(prop, np.full((steps, len(names)), np.nan))
            table[:, names.index(obj)] = values
    objects = poses[: len(names)]
    try:
        scene = SceneArrays(
            names=names,
            types=tuple(o.type for o in log.scene.objects),
            sizes=np.array([o.size for o in log.scene.objects], dtype=np.float64).reshape(-1, 3),
            positions=objects[:, :, :3].transpose(1, 0, 2),
            quaternions=objects[:, :, 3:].transpose(1, 0, 2),
            gripper_position=gripper_position,
            gripper_quaternion=gripper_quaternion,
            gripper_width=width,
            properties=tables,
        )
    except LogicError as exc:
        raise IngestError(
            f"{log.source}: the aligned scene is not valid classifier input: {exc}"
        ) from None
    return ticks, scene


def _tracked_poses(log: IngestedLog) -> pl.DataFrame:
    """The pose rows of the scene's objects and the gripper."""
    wanted = [*log.scene.names, GRIPPER_FRAME]
    return log.poses.filter(pl.col("frame").is_in(wanted))


def _asof(
    keys: IntArray, t_ns: IntArray, values: FloatArray, count: int, ticks: IntArray
) -> FloatArray:
    """(count, T, V): for each key ``k`` in ``range(count)`` and each tick, the ``values`` row
    of the key's newest sample at or before the tick; before the key's first sample, its first
    sample (back-filled). Rows are sample ``i`` of key ``keys[i]`` at ``t_ns[i]``; of several at
    one time the last one given counts. Every key needs a sample."""
    cuts = np.flatnonzero(keys[1:] != keys[:-1]) + 1
    firsts = keys[np.r_[0, cuts]] if len(keys) else keys
    grouped = len(firsts) == len(np.unique(firsts))  # each key's rows side by side
    if grouped and not (t_ns[1:] < t_ns[:-1])[keys[1:] == keys[:-1]].any():
        bounds = np.r_[0, cuts, len(keys)]  # already by key and time, as a pose table is
        rows = {int(k): (int(bounds[i]), int(bounds[i + 1])) for i, k in enumerate(firsts)}
    else:
        order = np.lexsort((t_ns, keys))  # stable: equal times keep their order
        keys, t_ns, values = keys[order], t_ns[order], values[order]
        found = np.searchsorted(keys, np.arange(count + 1))
        rows = {k: (int(found[k]), int(found[k + 1])) for k in range(count)}
    out = np.empty((count, len(ticks), values.shape[1]))
    for key in range(count):
        lo, hi = rows[key]
        index = np.searchsorted(t_ns[lo:hi], ticks, side="right") - 1
        out[key] = values[lo + np.maximum(index, 0)]
    return out


def _codes(column: pl.Series, names: tuple[str, ...]) -> IntArray:
    """The index in ``names`` of each value of ``column`` (each is one of them)."""
    codes: IntArray = column.replace_strict(
        {n: i for i, n in enumerate(names)}, return_dtype=pl.Int64
    ).to_numpy()
    return codes


def _check_gaps(log: IngestedLog, samples: pl.DataFrame, end_ns: int, max_gap_s: float) -> None:
    """IngestError when a moving frame has no pose for longer than ``max_gap_s``: between two
    of its poses, or from its last pose to ``end_ns``. Fixtures and frames with a single pose
    never move and are exempt."""
    fixtures = [o.name for o in log.scene.objects if o.fixture]
    times = samples.select("frame", "t_ns").filter(
        ~pl.col("frame").is_in(fixtures) & (pl.len().over("frame") > 1)
    )
    ends = times.select("frame").unique().with_columns(pl.lit(end_ns, dtype=pl.Int64).alias("t_ns"))
    gaps = (
        pl.concat([times, ends])
        .sort(["frame", "t_ns"])
        .with_columns(pl.col("t_ns").shift(1).over("frame").alias("last"))
        .filter(pl.col("t_ns") - pl.col("last") > round(max_gap_s * 1e9))
        .sort("last")
    )
    if gaps.height:
        frame, until, since = gaps.row(0)
        raise IngestError(
            f"{log.source}: frame {frame!r} has no pose for {(until - since) / 1e9:.3f} s, from "
            f"t={since} ns to t={until} ns, more than max_gap_s={max_gap_s} (raise max_gap_s, or "
            "set it to None to keep the last pose while a frame is lost)"
        )


def _properties_at(
    log: IngestedLog, ticks: IntArray, names: tuple[str, ...]
) -> dict[tuple[str, str], FloatArray]:
    """(T,) values at every tick of each (object, property) of the scene and of the gripper."""
    keep = pl.col("object").is_in([*names, GRIPPER_FRAME]) & (
        pl.col("property").is_in(list(registry().properties))
        | (pl.col("property") == GRIPPER_WIDTH)
    )
    samples = log.properties.filter(keep)
    if samples.height == 0:
        return {}
    pairs = samples.select("object", "property").unique().sort(["object", "property"])
    keys = [f"{o}\x00{p}" for o, p in pairs.iter_rows()]
    key = samples.select(pl.concat_str("object", pl.lit("\x00"), "property")).to_series()
    table = _asof(
        _codes(key, tuple(keys)),
        samples.get_column("t_ns").to_numpy(),
        samples.get_column("value").to_numpy().astype(np.float64)[:, None],
        len(keys),
        ticks,
    )
    return {(obj, prop): table[i, :, 0] for i, (obj, prop) in enumerate(pairs.iter_rows())}


# --- evaluation --------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class AtomSeries:
    """The truth of every ground atom of a vocabulary at every clock tick of one log, filtered.

    ``ticks`` (T,) are int64 ns; ``atoms`` are sorted; ``values`` is (T, A) bool, ``values[t, a]``
    whether ``atoms[a]`` was observed true at ``ticks[t]`` after the minimum-duration filter;
    ``unknown`` (T, A) bool where its truth was not observed (a frame it depends on was lost;
    None: nowhere). An atom is false where it is neither; ``values`` is False wherever
    ``unknown`` is True. Tick ``t`` stands for the half-open window ``[ticks[t], ticks[t] +
    period)``; the series ends at :attr:`end_ns`. Arrays are read-only; equality is identity.
    """

    source: str
    ticks: IntArray
    atoms: tuple[Atom, ...]
    values: BoolArray
    config: SeriesConfig
    unknown: BoolArray | None = None

    def __post_init__(self) -> None:
        ticks = np.array(self.ticks, dtype=np.int64)
        values = np.array(self.values, dtype=np.bool_, order="C")
        atoms = tuple(self.atoms)
        where = f"atom series of {self.source}"
        if ticks.ndim != 1 or len(ticks) == 0:
            raise IngestError(f"{where}: ticks must be a non-empty 1-d array")
        if len(ticks) > 1 and (np.diff(ticks) <= 0).any():
            raise IngestError(f"{where}: ticks must increase")
        if values.shape != (len(ticks), len(atoms)):
            raise IngestError(
                f"{where}: values have shape {values.shape}, expected {(len(ticks), len(atoms))}"
            )
        if list(atoms) != sorted(set(atoms)):
            raise IngestError(f"{where}: atoms must be sorted and unique")
        if self.unknown is None:
            unknown = np.zeros(values.shape, dtype=np.bool_)
        else:
            unknown = np.array(self.unknown, dtype=np.bool_, order="C")
            if unknown.shape != values.shape:
                raise IngestError(
                    f"{where}: unknown has shape {unknown.shape}, expected {values.shape}"
                )
            if (values & unknown).any():
                raise IngestError(f"{where}: an atom is both true and unknown at a tick")
        ticks.flags.writeable = False
        values.flags.writeable = False
        unknown.flags.writeable = False
        object.__setattr__(self, "ticks", ticks)
        object.__setattr__(self, "values", values)
        object.__setattr__(self, "unknown", unknown)
        object.__setattr__(self, "atoms", atoms)

    @property
    def unknowns(self) -> BoolArray:
        """The (T, A) unknown ticks (all False for a fully observed series)."""
        unknown = self.unknown
        if unknown is None:  # pragma: no cover - set in __post_init__
            raise IngestError(f"atom series of {self.source} has no unknown array")
        return unknown

    @cached_property
    def has_unknown(self) -> bool:
        """True when some atom is unknown at some tick."""
        return bool(self.unknowns.any())

    @property
    def num_steps(self) -> int:
        """T, the number of ticks."""
        return len(self.ticks)

    @property
    def start_ns(self) -> int:
        """The first tick."""
        return int(self.ticks[0])

    @property
    def end_ns(self) -> int:
        """The end of the series: one tick period after the last tick."""
        return int(self.ticks[-1]) + self.config.period_ns

    @property
    def predicates(self) -> frozenset[str]:
        """Names of the predicates the series has atoms of."""
        return frozenset(a.predicate for a in self.atoms)

    def column(self, atom: Atom) -> BoolArray:
        """The (T,) truth of ``atom`` (False where unknown); IngestError if the series has no
        such atom."""
        column: BoolArray = self.values[:, self._index(atom)]
        return column

    def unknown_column(self, atom: Atom) -> BoolArray:
        """The (T,) ticks where ``atom`` is unknown."""
        column: BoolArray = self.unknowns[:, self._index(atom)]
        return column

    def _index(self, atom: Atom) -> int:
        index = self._columns.get(atom)
        if index is None:
            raise IngestError(f"atom series of {self.source} has no atom {atom}")
        return index

    @cached_property
    def _columns(self) -> dict[Atom, int]:
        return {a: i for i, a in enumerate(self.atoms)}

    def _tick(self, index: int) -> int:
        if not -self.num_steps <= index < self.num_steps:
            raise IngestError(
                f"tick index {index} is outside the series of {self.source} "
                f"({self.num_steps} ticks)"
            )
        return index

    def state_at(self, index: int) -> State:
        """The atoms observed true at tick ``index`` (negative counts from the end)."""
        row = self.values[self._tick(index)]
        return frozenset(self.atoms[a] for a in np.flatnonzero(row))

    def unknown_at(self, index: int) -> State:
        """The atoms whose truth is unknown at tick ``index``."""
        row = self.unknowns[self._tick(index)]
        return frozenset(self.atoms[a] for a in np.flatnonzero(row))

    def index_at_or_before(self, t_ns: int) -> int:
        """The index of the last tick at or before ``t_ns``; IngestError before the first."""
        index = int(np.searchsorted(self.ticks, t_ns, side="right")) - 1
        if index < 0:
            raise IngestError(
                f"t={t_ns} ns is before the series of {self.source} starts (t={self.start_ns} ns)"
            )
        return index

    def index_before(self, t_ns: int) -> int:
        """The index of the last tick strictly before ``t_ns`` (0 if there is none)."""
        return max(int(np.searchsorted(self.ticks, t_ns, side="left")) - 1, 0)

    def index_from(self, t_ns: int) -> int:
        """The index of the first tick at or after ``t_ns`` (the last if there is none)."""
        return min(int(np.searchsorted(self.ticks, t_ns, side="left")), self.num_steps - 1)

    def state_at_time(self, t_ns: int) -> State:
        """The state at the last tick at or before ``t_ns``."""
        return self.state_at(self.index_at_or_before(t_ns))

    def state_before(self, t_ns: int) -> State:
        """The state at the last tick strictly before ``t_ns`` (the first tick if there is none)."""
        return self.state_at(self.index_before(t_ns))

    def state_from(self, t_ns: int) -> State:
        """The state at the first tick at or after ``t_ns`` (the last tick if there is none)."""
        return self.state_at(self.index_from(t_ns))

    def bridged(self) -> BoolArray:
        """(T, A) two-valued: :attr:`values` with each atom's unknown ticks taking its last
        known value (the first one after them where the series starts unknown; False for an
        atom never known)."""
        if not self.has_unknown:
            return self.values
        steps = self.num_steps
        known = ~self.unknowns
        index = np.where(known, np.arange(steps)[:, None], -1)
        last = np.maximum.accumulate(index, axis=0)  # the last known tick at or before each
        following = np.where(known, np.arange(steps)[:, None], steps)
        following = np.minimum.accumulate(following[::-1], axis=0)[::-1]
        source = np.where(last >= 0, last, following)
        columns = np.arange(len(self.atoms))[None, :]
        ever = source < steps
        out: BoolArray = np.where(ever, self.values[np.minimum(source, steps - 1), columns], False)
        return out

    def changed_atoms(self) -> tuple[Atom, ...]:
        """The atoms whose observed value changes at least once, sorted (an atom that is only
        unknown for a while has not changed)."""
        values = self.bridged()
        changed = (values != values[:1]).any(axis=0)
        return tuple(self.atoms[a] for a in np.flatnonzero(changed))

    def unknown_atoms(self) -> tuple[Atom, ...]:
        """The atoms that are unknown at some tick, sorted."""
        return tuple(self.atoms[a] for a in np.flatnonzero(self.unknowns.any(axis=0)))

    def intervals(self) -> pl.DataFrame:
        """Every maximal run of ticks where an atom was observed true, as rows of
        ``ATOM_SCHEMA``.

        A run is the half-open ``[t_start_ns, t_end_ns)`` from its first tick to the tick after
        its last (:attr:`end_ns` for a run that lasts to the end). Sorted by atom (in the order
        of :attr:`atoms`), then start.
        """
        atoms, starts, ends = self._runs(self.values)
        return self._rows(atoms, starts, ends, ATOM_SCHEMA)

    def unknown_intervals(self) -> pl.DataFrame:
        """Every maximal run of ticks where an atom was unknown, as :meth:`intervals` gives
        those where it was true."""
        atoms, starts, ends = self._runs(self.unknowns)
        return self._rows(atoms, starts, ends, ATOM_SCHEMA)

    def table(self) -> pl.DataFrame:
        """The table of ``atoms.parquet``: :meth:`intervals` alone (``ATOM_SCHEMA``) for a series
        without unknowns; else the true and the unknown intervals in ``ATOM_STATUS_SCHEMA``,
        sorted by atom, then start."""
        if not self.has_unknown:
            return self.intervals()
        true = self._runs(self.values)
        unknown = self._runs(self.unknowns)
        atoms, starts, ends = (np.concatenate([a, b]) for a, b in zip(true, unknown, strict=True))
        status = np.repeat(np.array(["true", "unknown"]), [len(true[0]), len(unknown[0])])
        order = np.lexsort((starts, atoms))
        frame = self._rows(atoms[order], starts[order], ends[order], ATOM_SCHEMA)
        column = pl.Series("status", status[order], dtype=ATOM_STATUS_SCHEMA["status"])
        return frame.with_columns(column)

    def _runs(self, flags: BoolArray) -> tuple[IntArray, IntArray, IntArray]:
        """The maximal runs of True in each column of ``flags`` (T, A): (atom index, start ns,
        end ns), by atom then start."""
        steps = self.num_steps
        held = np.flatnonzero(flags.any(axis=0))  # atoms with some True tick
        padded = np.zeros((len(held), steps + 2), dtype=np.int8)
        padded[:, 1:-1] = flags[:, held].T
        edges = np.diff(padded, axis=1)  # (A', T + 1): 1 where a run starts, -1 after it ends
        start_h, start_t = np.nonzero(edges == 1)
        _, end_t = np.nonzero(edges == -1)
        bounds = np.append(self.ticks, self.end_ns)
        return held[start_h].astype(np.int64), bounds[start_t], bounds[end_t]

    def _rows(
        self,
        atoms: IntArray,
        starts: IntArray,
        ends: IntArray,
        schema: dict[str, pl.DataType],
    ) -> pl.DataFrame:
        names = [str(a) for a in self.atoms]
        predicates = [a.predicate for a in self.atoms]
        return pl.DataFrame(
            {
                "atom": [names[a] for a in atoms],
                "predicate": [predicates[a] for a in atoms],
                "t_start_ns": starts,
                "t_end_ns": ends,
            },
            schema=schema,
        )


def evaluate(
    log: IngestedLog, vocabulary: Vocabulary | None = None, config: SeriesConfig | None = None
) -> AtomSeries:
    """Every ground atom of ``vocabulary`` (the default one when None) at every tick of the log.

    The scene is :func:`align`'s; each classifier runs once over all ticks, and each atom's
    changes shorter than ``config.min_duration_s`` are removed (:func:`remove_flickers`). Where
    a frame is lost (:func:`~dominfer.ingest.atoms.unseen.lost_ticks`), every atom that depends
    on its pose is unknown (:func:`unknown_atoms`).
    """
    cfg = config or SeriesConfig()
    vocab = vocabulary or Vocabulary.default()
    ticks, scene = align(log, cfg)
    atoms, by_atom = _classify_by_atom(vocab, scene)
    values = _filter_atoms(by_atom, cfg.min_ticks).T
    frames = (*scene.names, GRIPPER_FRAME) if GRIPPER_FRAME in log.frames else scene.names
    lost = lost_ticks(log, ticks, frames, cfg.max_unseen_frames)
    if not lost.any():
        return AtomSeries(str(log.source), ticks, atoms, values, cfg)
    unknown = unknown_atoms(vocab, scene, atoms, lost)
    return AtomSeries(str(log.source), ticks, atoms, values & ~unknown, cfg, unknown)


def classify(vocabulary: Vocabulary, scene: SceneArrays) -> tuple[tuple[Atom, ...], BoolArray]:
    """Every ground atom of ``vocabulary`` in ``scene``, sorted, and their (T, A) truth (not
    filtered for flicker)."""
    atoms, by_atom = _classify_by_atom(vocabulary, scene)
    return atoms, by_atom.T


def _classify_by_atom(
    vocabulary: Vocabulary, scene: SceneArrays
) -> tuple[tuple[Atom, ...], BoolArray]:
    """:func:`classify` with the truth as (A, T), one atom per row."""
    with np.errstate(over="ignore", invalid="ignore"):  # huge poses: comparisons stay exact
        evaluation = vocabulary.evaluate(scene)
    atoms: list[Atom] = []
    blocks: list[BoolArray] = []
    for series in evaluation.values():
        atoms.extend(series.atoms)
        blocks.append(series.values.T)
    order = sorted(range(len(atoms)), key=atoms.__getitem__)
    if blocks:  # atoms by row while they are sorted and filtered: rows are contiguous
        by_atom = np.concatenate(blocks, axis=0)[order]
    else:
        by_atom = np.zeros((0, scene.num_steps), dtype=np.bool_)
    return tuple(atoms[i] for i in order), by_atom


def unknown_atoms(
    vocabulary: Vocabulary,
    scene: SceneArrays,
    atoms: tuple[Atom, ...],
    lost: BoolArray,
    carried: BoolArray | None = None,
) -> BoolArray:
    """(T, A): where each of ``atoms`` (:func:`classify`'s of ``scene``) is unknown, given where
    each frame is lost (``lost`` (T, F): the objects of ``scene`` in order, then the gripper
    when F is one more).

    An atom is unknown where a lost frame it depends on is (see
    :mod:`~dominfer.ingest.atoms.unseen`). Where ``carried`` (T, N) says a lost object is
    carried by the hand, only the atoms that differ between the poses it may be held at are.
    """
    steps, count = scene.num_steps, scene.num_objects
    held = np.zeros((steps, count), dtype=np.bool_)
    if carried is not None:
        held = carried & lost[:, :count]
    free = lost.copy()
    free[:, :count] &= ~held
    rows = [int(r) for r in np.flatnonzero(free.any(axis=0))]
    unknown = np.zeros((steps, len(atoms)), dtype=np.bool_)
    if rows:
        movable = [int(i) for i in scene.indices_of_type("movable")]
        probes = frame_probes(scene, rows, movable)
        depends = probes.dependence(_probe_values(vocabulary, probes.scene, atoms))
        for row in rows:
            unknown[np.ix_(free[:, row], depends[row])] = True
    for index in np.flatnonzero(held.any(axis=0)):
        values = _probe_values(vocabulary, carried_probes(scene, int(index)), atoms)
        varies = (values != values[:1]).any(axis=0)
        unknown[np.ix_(held[:, index], varies)] = True
    return unknown


def _probe_values(
    vocabulary: Vocabulary, probes: SceneArrays, atoms: tuple[Atom, ...]
) -> BoolArray:
    """(P, A): ``atoms`` classified in the probe scene ``probes``."""
    found, values = classify(vocabulary, probes)
    if found != atoms:
        raise IngestError("the probe scene has other atoms than the series (a bug in dominfer)")
    return values


def remove_flickers(values: BoolArray, min_ticks: int) -> BoolArray:
    """``values`` (T, A) with every run of fewer than ``min_ticks`` equal ticks in a column
    replaced by the value of the last long run before it.

    A run is long when it holds at least ``min_ticks`` ticks. Short runs before a column's first
    long run take that run's value (a glitch as the tracker starts); a column with no long run
    at all is left as it is.
    """
    values = np.asarray(values, dtype=np.bool_)
    filtered: BoolArray = _filter_atoms(np.array(values.T, order="C"), min_ticks).T.copy()
    return filtered


def _filter_atoms(by_atom: BoolArray, min_ticks: int) -> BoolArray:
    """:func:`remove_flickers` of ``by_atom`` (A, T): one atom per row, in place."""
    count, steps = by_atom.shape
    if min_ticks <= 1 or steps == 0 or count == 0:
        return by_atom
    # an atom that never changes is one run, left as it is: only the others are filtered
    changing = np.flatnonzero((by_atom[:, 1:] != by_atom[:, :-1]).any(axis=1))
    if len(changing):
        by_atom[changing] = _filter_runs(by_atom[changing], min_ticks)
    return by_atom


def _filter_runs(by_atom: BoolArray, min_ticks: int) -> BoolArray:
    """The runs of ``by_atom`` (A, T), ``min_ticks`` > 1, filtered."""
    count, steps = by_atom.shape
    change = np.ones((count, steps), dtype=np.bool_)
    change[:, 1:] = by_atom[:, 1:] != by_atom[:, :-1]
    starts = np.flatnonzero(change)
    lengths = np.diff(np.append(starts, count * steps))
    column = starts // steps
    runs = np.arange(len(starts))
    long = lengths >= min_ticks
    last_long = np.maximum.accumulate(np.where(long, runs, -1))
    has_last = (last_long >= 0) & (column[np.maximum(last_long, 0)] == column)
    next_long = np.minimum.accumulate(np.where(long, runs, len(runs))[::-1])[::-1]
    has_next = (next_long < len(runs)) & (column[np.minimum(next_long, len(runs) - 1)] == column)
    source = np.where(has_last, last_long, np.where(has_next, next_long, runs))
    run_values = by_atom.ravel()[starts][source]
    filtered: BoolArray = np.repeat(run_values, lengths).reshape(count, steps)
    return filtered
