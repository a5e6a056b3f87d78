"""Checks and repairs of the transforms read from a log, before and after the transform tree.

What is wrong with a sample either stops ingest with an :class:`~dominfer.errors.IngestError`
(the data cannot be trusted) or is repaired with a counted
:class:`~dominfer.ingest.tables.IngestWarning` (the data can still be used):

================================  ===========================================================
NaN or infinite value             the sample is dropped, counted (or an error, if so configured)
quaternion norm off by ≤ tol      normalized, counted (silently below float rounding)
quaternion norm off by more       error
time going backwards              error naming the topic, the frame and both times
two samples of a frame at one t   the last one read is kept, counted
a frame gone longer than max gap  warning with the frame and the times it was missing
a scene pose of a tracked frame   warned when it agrees with the log's poses, else an error
================================  ===========================================================
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping

import numpy as np
from numpy.typing import NDArray

from dominfer.ingest.read.places import Place
from dominfer.ingest.read.transforms import ALWAYS, FrameSamples, PoseTrack, RawTransforms
from dominfer.ingest.tables import IngestWarning
from dominfer.logic.geometry import Pose

_SHOWN_GAPS = 3  # gaps spelled out in one warning


def _groups(raw: RawTransforms, mask: NDArray[np.bool_]) -> Iterator[tuple[str, str, int, int]]:
    """``(topic, frame, count, first time)`` of the rows in ``mask``, by (topic, child frame)."""
    rows = np.flatnonzero(mask)
    if not len(rows):
        return
    key = raw.topic[rows] * len(raw.frame_names) + raw.child[rows]
    _, first, counts = np.unique(key, return_index=True, return_counts=True)
    for i in np.argsort(first, kind="stable"):
        row = rows[first[i]]
        yield (
            raw.topic_names[raw.topic[row]],
            raw.frame_names[raw.child[row]],
            int(counts[i]),
            int(raw.t_ns[row]),
        )


def drop_nonfinite(
    raw: RawTransforms, place: Place, drop: bool, warnings: list[IngestWarning]
) -> RawTransforms:
    """``raw`` without the samples holding NaN or inf; an IngestError instead if not ``drop``."""
    bad = np.asarray(~np.isfinite(raw.values).all(axis=1), dtype=np.bool_)
    if not bad.any():
        return raw
    if not drop:
        row = int(np.flatnonzero(bad)[0])
        raise place.at(
            topic=raw.topic_names[raw.topic[row]], frame=raw.frame_names[raw.child[row]]
        ).error(
            f"pose {tuple(raw.values[row].tolist())} is not finite",
            int(raw.t_ns[row]),
            "drop such samples with ReaderConfig(nonfinite='drop')",
        )
    for topic, frame, count, first in _groups(raw, bad):
        warnings.append(
            place.at(topic=topic, frame=frame).warning("pose with NaN or inf dropped", count, first)
        )
    return raw.take(~bad)


def normalize_quaternions(
    raw: RawTransforms,
    place: Place,
    tolerance: float,
    silent: float,
    warnings: list[IngestWarning],
) -> RawTransforms:
    """``raw`` with unit quaternions; IngestError for one whose norm is off by more than
    ``tolerance``; a counted warning for those off by more than ``silent``."""
    quaternion = raw.values[:, 3:]
    norm = np.linalg.norm(quaternion, axis=1)
    off = np.abs(norm - 1.0)
    far = off > tolerance
    if far.any():
        row = int(np.flatnonzero(far)[0])
        raise place.at(
            topic=raw.topic_names[raw.topic[row]], frame=raw.frame_names[raw.child[row]]
        ).error(
            f"quaternion {tuple(quaternion[row].tolist())} has norm {norm[row]:.6g}, which is "
            f"more than {tolerance:g} from 1",
            int(raw.t_ns[row]),
            "the orientation is not a rotation: check the tracker's output or its field order "
            "(x, y, z, w); ReaderConfig.quaternion_tolerance sets how far off is repaired",
        )
    values = raw.values.copy()
    values[:, 3:] /= norm[:, None]
    for topic, frame, count, first in _groups(raw, off > silent):
        warnings.append(
            place.at(topic=topic, frame=frame).warning("quaternion normalized", count, first)
        )
    return RawTransforms(
        raw.topic, raw.t_ns, raw.parent, raw.child, values, raw.frame_names, raw.topic_names
    )


def check_time_order(raw: RawTransforms, place: Place, static: NDArray[np.bool_]) -> None:
    """IngestError if a frame's time goes backwards on a (non-static) topic, in reading order."""
    rows = np.flatnonzero(~static[raw.topic])
    if len(rows) < 2:
        return
    key = raw.topic[rows] * len(raw.frame_names) + raw.child[rows]
    order = rows[np.argsort(key, kind="stable")]  # by topic, then child, then reading order
    t, topic, child = raw.t_ns[order], raw.topic[order], raw.child[order]
    back = (topic[1:] == topic[:-1]) & (child[1:] == child[:-1]) & (t[1:] < t[:-1])
    if back.any():
        i = int(np.flatnonzero(back)[0])
        frame = raw.frame_names[child[i]]
        raise place.at(topic=raw.topic_names[topic[i]], frame=frame).error(
            f"time goes backwards: a sample at t={t[i + 1]} ns follows one at t={t[i]} ns",
            int(t[i + 1]),
            "the message timestamps of a frame must not decrease on a topic; fix the "
            "recorder's clock or re-stamp the log",
        )


def frame_samples(
    raw: RawTransforms,
    place: Place,
    static: NDArray[np.bool_],
    warnings: list[IngestWarning],
) -> dict[str, FrameSamples]:
    """The samples of each child frame, sorted by time, for the transform tree.

    Of several samples of a frame at one time the last one read is kept (counted); of several
    static transforms of a frame the last one read holds. A frame with both static and moving
    transforms keeps the moving ones (warned).
    """
    is_static = static[raw.topic]
    out: dict[str, FrameSamples] = {}
    moving = np.flatnonzero(~is_static)
    if len(moving):
        order = moving[np.argsort(raw.child[moving], kind="stable")]
        t, child = raw.t_ns[order], raw.child[order]
        if (t[1:] < t[:-1])[child[1:] == child[:-1]].any():  # not read in time order
            order = moving[np.lexsort((moving, raw.t_ns[moving], raw.child[moving]))]
            t, child = raw.t_ns[order], raw.child[order]
        dup = np.zeros(len(order), dtype=bool)
        dup[:-1] = (child[1:] == child[:-1]) & (t[1:] == t[:-1])
        if dup.any():
            mask = np.zeros(len(raw), dtype=bool)
            mask[order[dup]] = True
            for topic, frame, count, first in _groups(raw, mask):
                warnings.append(
                    place.at(topic=topic, frame=frame).warning(
                        "duplicate timestamp: the last sample read is kept", count, first
                    )
                )
            order = order[~dup]
        starts = np.flatnonzero(np.r_[True, raw.child[order][1:] != raw.child[order][:-1]])
        for rows in np.split(order, starts[1:]):
            out[raw.frame_names[raw.child[rows[0]]]] = _samples(raw, rows)
    last_static: dict[int, int] = {}
    for row in np.flatnonzero(is_static).tolist():
        last_static[int(raw.child[row])] = row
    for code, row in last_static.items():
        frame = raw.frame_names[code]
        if frame in out:
            topics = sorted({raw.topic_names[c] for c in raw.topic[raw.child == code].tolist()})
            warnings.append(
                place.at(topic=", ".join(topics), frame=frame).warning(
                    "frame has both static and moving transforms: the static ones are ignored"
                )
            )
            continue
        rows = np.array([row])
        samples = _samples(raw, rows)
        out[frame] = FrameSamples(
            np.array([ALWAYS], dtype=np.int64),
            samples.parent,
            samples.parents,
            samples.position,
            samples.quaternion,
        )
    return out


def _samples(raw: RawTransforms, rows: NDArray[np.intp]) -> FrameSamples:
    parents = raw.parent[rows]
    if len(parents) and (parents == parents[0]).all():  # one parent, as most frames have
        codes, parent = parents[:1], np.zeros(len(rows), dtype=np.int64)
    else:
        codes, parent = np.unique(parents, return_inverse=True)
    return FrameSamples(
        raw.t_ns[rows],
        parent.astype(np.int64),
        tuple(raw.frame_names[c] for c in codes.tolist()),
        raw.values[rows, :3],
        raw.values[rows, 3:],
    )


def gap_warnings(
    trajectories: Mapping[str, PoseTrack],
    places: Mapping[str, Place],
    max_gap_ns: int,
    warnings: list[IngestWarning],
) -> None:
    """A warning for each frame missing longer than ``max_gap_ns`` from the log's span.

    The span runs from the first to the last pose of any moving frame; a frame is missing
    between two of its samples, before its first and after its last.
    """
    moving = [tr for tr in trajectories.values() if not tr.static]
    if not moving:
        return
    start = min(int(tr.t_ns[0]) for tr in moving)
    end = max(int(tr.t_ns[-1]) for tr in moving)
    for frame, tr in trajectories.items():
        if tr.static:
            continue
        times = np.r_[start, tr.t_ns, end]
        gaps = np.flatnonzero(np.diff(times) > max_gap_ns)
        if not len(gaps):
            continue
        shown = ", ".join(
            f"{(times[i + 1] - times[i]) / 1e9:.3g} s from t={times[i]} ns to t={times[i + 1]} ns"
            for i in gaps[:_SHOWN_GAPS].tolist()
        )
        more = len(gaps) - _SHOWN_GAPS
        if more > 0:
            shown += f", and {more} more"
        warnings.append(
            places[frame].warning(
                f"no pose for longer than {max_gap_ns / 1e9:g} s: {shown} (the tracker lost "
                "the object, or its messages were dropped)",
                len(gaps),
                int(times[gaps[0]]),
            )
        )


FIXED_POSE_TOLERANCE_M = 0.02
"""How far (metres) a scene file's pose of a frame may lie from the log's own poses of it."""
FIXED_POSE_TOLERANCE_DEG = 10.0
"""How far (degrees) a scene file's orientation of a frame may turn from the log's."""


def check_fixed_poses(
    fixed: Mapping[str, Pose],
    tracked: Mapping[str, PoseTrack],
    places: Mapping[str, Place],
    warnings: list[IngestWarning],
) -> None:
    """A scene file's ``fixed`` pose of a frame the log also poses is not used (the log's frame
    is): warned when the two agree (within :data:`FIXED_POSE_TOLERANCE_M` and
    :data:`FIXED_POSE_TOLERANCE_DEG`, at the log's sample nearest to it), an IngestError naming
    both when they do not (one of them is wrong, and the results would silently follow the log).
    """
    for frame in sorted(set(fixed) & set(tracked)):
        track = tracked[frame]
        (x, y, z), q = fixed[frame]
        distance = np.linalg.norm(track.position - np.array([x, y, z]), axis=1)
        nearest = int(np.argmin(distance))  # a moving object may stand there only at times
        dot = min(1.0, abs(float(track.quaternion[nearest] @ np.array(q, dtype=np.float64))))
        off_m = float(distance[nearest])
        off_deg = float(np.degrees(2 * np.arccos(dot)))
        place = places[frame]
        if off_m <= FIXED_POSE_TOLERANCE_M and off_deg <= FIXED_POSE_TOLERANCE_DEG:
            warnings.append(
                place.warning(
                    f"the scene file's pose of {frame!r} is not used: the log poses the frame "
                    f"itself (they agree within {off_m * 1000:.0f} mm and {off_deg:.0f}°)"
                )
            )
            continue
        seen = track.position[nearest]
        raise place.error(
            f"the scene file places {frame!r} at ({x:.3f}, {y:.3f}, {z:.3f}) m, but the log "
            f"never poses that frame there (nearest: ({seen[0]:.3f}, {seen[1]:.3f}, "
            f"{seen[2]:.3f}) m, {off_m:.3f} m and {off_deg:.0f}° away), and the log's frame "
            "would be used",
            hint=f"if the log's frame is right, drop `pose` from {frame!r} in the scene file; "
            "if the scene's pose is, the log's frame is not that object (rename it, or the "
            "scene object); check that both are in the same world frame",
        )
