"""Checks of a scene against the log it describes, made before any work, and why a log gave no
action.

A scene that does not fit its log would otherwise ingest to a trajectory without actions and
exit 0, and ``infer`` would then search for nothing. So :func:`~dominfer.ingest.ingest` stops
first, with an :class:`~dominfer.errors.IngestError` that names the fix, when:

- an object's **type** is not registered (:func:`check_types`, also when a scene file is read):
  the message lists the object types there are (``dominfer vocab`` too; a plugin adds more);
- an object has **no pose**: no frame of the log has its name and the scene file gives it no
  ``pose``; the message lists the log's frames and the nearest names;
- the **sizes** do not fit the log's distances: a movable larger than 2 m, or larger than the
  whole space its objects move in, a fixture larger than 20 m; a likely unit mistake is named
  (*sizes look like millimetres*); a log whose positions span more than 20 m is said to be in
  another unit than metres;

and warns (:func:`check_log` returns the warning, and the log carries it) when nothing can be
**rested on**: the scene has no table, nor any other fixture (what every ``on``, ``on_table``,
``in_…`` atom needs under the lowest object); the warning suggests a table entry at the height the
objects stand at. It is not an error by itself (a robot's bag drawn with ``dominfer viz`` needs
no table), but it is the first reason :func:`no_action_reasons` gives, so ``dominfer ingest``
and ``infer`` stop with it when no action is found.

(A scene file's ``pose`` of an object the log tracks is checked against the log's frame when
the log is read: :func:`~dominfer.ingest.read.pose_checks.check_fixed_poses`.)

:func:`no_action_reasons` says why a log that passed these checks gave no action: what never
moved, what never rested on anything, or that the moves matched no action.
"""

from __future__ import annotations

import difflib
import math
from collections.abc import Sequence

import numpy as np
import polars as pl

from dominfer.errors import IngestError
from dominfer.ingest.atoms.series import AtomSeries
from dominfer.ingest.tables import IngestedLog, IngestWarning
from dominfer.log_format import GRIPPER_FRAME, SceneObject
from dominfer.logic.registry import GENERIC_TYPES, registry

MAX_MOVABLE_M = 2.0
"""The largest extent (metres) a movable object may have: one the robot or a hand picks up."""
MAX_FIXTURE_M = 20.0
"""The largest extent (metres) of a fixture, a table or a workbench."""
MAX_SPAN_M = 20.0
"""The largest span (metres) of the positions of a tabletop log."""
MOVED_M = 0.02
"""An object that never gets this far (metres) from where it starts has not moved."""
_UNITS = (("millimetres", 1000.0), ("centimetres", 100.0))
SYNONYMS = {"cube": "block", "box": "block", "brick": "block", "disc": "disk", "ring": "disk"}
"""Words a newcomer writes for a type, and the type they mean (named in the error)."""
_SHOWN = 12  # names spelled out in one message


def known_object_types() -> tuple[str, ...]:
    """Every object type a scene may use: the registered ones and the generic roots."""
    return tuple(sorted({*registry().object_types, *(t.name for t in GENERIC_TYPES)}))


def check_types(objects: Sequence[SceneObject], source: object) -> None:
    """IngestError naming each object whose type nobody registered, with the known types and
    the nearest one."""
    known = known_object_types()
    wrong: dict[str, list[str]] = {}
    for o in objects:
        if o.type not in known:
            wrong.setdefault(o.type, []).append(o.name)
    if not wrong:
        return
    parts = []
    for type_, names in wrong.items():
        near = [SYNONYMS[type_]] if SYNONYMS.get(type_) in known else []
        near = near or difflib.get_close_matches(type_, known, n=1, cutoff=0.5)
        guess = f" (did you mean {near[0]!r}?)" if near else ""
        parts.append(f"{type_!r}{guess} of {_names(names)}")
    raise IngestError(
        f"unknown object type {'; '.join(parts)}",
        file=str(source),
        hint=f"known object types: {', '.join(known)} (`dominfer vocab` lists them with the "
        "plugin of each; a plugin registers more: load it with --plugin)",
    )


def check_log(log: IngestedLog) -> tuple[IngestWarning, ...]:
    """IngestError when the scene of ``log`` does not fit it; the warnings of what makes its
    trajectory empty (see the module docstring)."""
    check_types(log.scene.objects, log.source)
    _check_poses(log)
    _check_sizes(log)
    missing = support_missing(log)
    return () if missing is None else (IngestWarning(missing, str(log.source)),)


# --- poses ---------------------------------------------------------------------------------------


def _check_poses(log: IngestedLog) -> None:
    names = log.scene.names
    frames = log.frames
    missing = [n for n in names if n not in frames]
    if not missing:
        return
    others = [f for f in frames if f not in names and f != GRIPPER_FRAME]
    counts = dict(log.poses.group_by("frame").len().iter_rows())
    listed = ", ".join(
        f"{f} ({'static' if counts.get(f, 0) == 1 else 'moving'})" for f in others[:_SHOWN]
    )
    listed += " …" if len(others) > _SHOWN else ""
    guesses = []
    for name in missing:
        near = difflib.get_close_matches(name, others, n=1, cutoff=0.5)
        if near:
            guesses.append(f"{name!r} → {near[0]!r}?")
    guess = f" (nearest: {', '.join(guesses)})" if guesses else ""
    raise IngestError(
        f"no pose for object(s) {_names(missing)} of the scene: no frame of the log has "
        f"that name and the scene file gives none a pose. The log's other frames: "
        f"{listed or 'none'}{guess}",
        file=log.source,
        hint="name each object after its frame in the scene file (`name:`), or name a "
        "PoseStamped topic's object with --frame-name TOPIC=NAME (a PoseArray's objects: "
        "TOPIC=A,B,…); give a fixture nothing tracks (the table) its `pose` in the scene "
        "file; or leave the object out of the scene",
    )


# --- sizes ---------------------------------------------------------------------------------------


def _check_sizes(log: IngestedLog) -> None:
    objects = log.scene.objects
    movables = [o for o in objects if not o.fixture]
    positions = _positions(log, [o.name for o in movables])
    span = float(np.ptp(positions, axis=0).max()) if len(positions) else 0.0
    if span > MAX_SPAN_M:
        unit = _unit(span, fixture=True)
        said = f"they look like {unit}" if unit else "dominfer reads metres"
        raise IngestError(
            f"the objects' positions span {span:.4g} in the log's world frame: {said}",
            file=log.source,
            hint="a tracker must give positions in metres (ROS does); rescale the log, or "
            "check that the world frame is not a camera's image plane",
        )
    too_big = [o for o in movables if max(o.size) > MAX_MOVABLE_M]
    too_big += [o for o in objects if o.fixture and max(o.size) > MAX_FIXTURE_M]
    if span >= 0.05:  # the objects moved or stand apart: a movable larger than that is not one
        too_big += [o for o in movables if max(o.size) > 2 * span and o not in too_big]
    if not too_big:
        return
    worst = max(too_big, key=lambda o: max(o.size))
    largest = max(max(o.size) for o in objects)
    unit = _unit(max(worst.size), worst.fixture)
    where = f" (the movables stay within {span:.2f} m of each other in the log)" if span else ""
    size = " × ".join(f"{s:g}" for s in worst.size)
    if unit is not None:
        factor = dict(_UNITS)[unit]
        metres = ", ".join(f"{s / factor:g}" for s in worst.size)
        what = f"sizes look like {unit}: {worst.name!r} is {size} m{where}"
        hint = f"give sizes in metres: [{metres}] for {worst.name!r}"
    else:
        what = f"{worst.name!r} is {size} m, too large for a tabletop object{where}"
        hint = f"give sizes in metres (the largest in the scene is {largest:g})"
    raise IngestError(what, file=log.source, hint=hint)


def _unit(value: float, fixture: bool) -> str | None:
    """The unit (millimetres, centimetres) in which ``value``, read as metres, is the likeliest
    extent of a tabletop movable (about 5 cm) or fixture (about 1 m); None if in neither."""
    typical, limit = (1.0, MAX_FIXTURE_M) if fixture else (0.05, MAX_MOVABLE_M)
    plausible = [(u, value / f) for u, f in _UNITS if 0.003 <= value / f <= limit]
    if not plausible:
        return None
    return min(plausible, key=lambda item: abs(math.log(item[1] / typical)))[0]


def _positions(log: IngestedLog, names: Sequence[str]) -> np.ndarray:
    """(N, 3) every pose sample of the frames ``names``."""
    rows = log.poses.filter(pl.col("frame").is_in(list(names)))
    return rows.select("x", "y", "z").to_numpy()


# --- what to rest on -----------------------------------------------------------------------------


def support_missing(log: IngestedLog) -> str | None:
    """Why nothing of ``log``'s scene can rest on anything (no table nor any other fixture),
    with the table entry to add; None when something can be rested on."""
    types = registry().object_types
    objects = log.scene.objects
    if any(o.fixture or (o.type in types and types[o.type].fixture) for o in objects):
        return None
    movables = [o for o in objects if not o.fixture]
    first = log.poses.sort("t_ns").group_by("frame", maintain_order=True).first()
    at = {r["frame"]: (r["x"], r["y"], r["z"]) for r in first.iter_rows(named=True)}
    bottoms = [at[o.name][2] - o.size[2] / 2 for o in movables if o.name in at]
    suggestion = ""
    if bottoms:
        top = min(bottoms)
        xs = [at[o.name][0] for o in movables if o.name in at]
        ys = [at[o.name][1] for o in movables if o.name in at]
        cx, cy = (min(xs) + max(xs)) / 2, (min(ys) + max(ys)) / 2
        suggestion = (
            f"; the objects' bottoms start at z = {top:.3f} m, so a table under them is "
            f"`- {{name: table, type: table, size: [0.9, 1.2, 0.05], fixture: true, pose: "
            f"{{position: [{cx:.3f}, {cy:.3f}, {top - 0.025:.3f}]}}}}` (its real size and "
            "centre, the top at the objects' bottoms)"
        )
    return (
        "the scene has no table nor any other fixture: nothing can rest on anything, so no "
        "on_table, on or in_… atom can hold and no pick or place can be found; add the table "
        f"to the scene file, with its size and its pose{suggestion}"
    )


# --- no action -----------------------------------------------------------------------------------


def no_action_reasons(log: IngestedLog, series: AtomSeries) -> tuple[str, ...]:
    """Why ``log`` gave a trajectory without actions: what never moved, what never rested on
    anything; empty when every movable moved and rested (the moves then matched no action)."""
    movables = [o for o in log.scene.objects if not o.fixture]
    if not movables:
        return ("the scene has no movable object: every object is a fixture (`fixture: true`)",)
    missing = support_missing(log)
    reasons = [] if missing is None else [missing]
    still = []
    for o in movables:
        p = _positions(log, [o.name])
        if len(p) and float(np.linalg.norm(p - np.median(p[:5], axis=0), axis=1).max()) < MOVED_M:
            still.append(o.name)
    if len(still) == len(movables):
        reasons.append(
            f"nothing moved: {_names(still)} stay within {MOVED_M * 100:g} cm of where they start "
            "(a still scene? `dominfer problem from-log` takes still scenes)"
        )
    elif still:
        reasons.append(f"{_names(still)} never moved")
    rest = set(registry().rests_on)
    resting = np.zeros(len(movables), dtype=bool)
    index = {o.name: i for i, o in enumerate(movables)}
    for a, atom in enumerate(series.atoms):
        if atom.predicate in rest and atom.objects and atom.objects[0] in index:
            resting[index[atom.objects[0]]] |= bool(series.values[:, a].any())
    never = [o.name for o, r in zip(movables, resting, strict=True) if not r]
    if never:
        kinds = ", ".join(sorted(rest))
        one = len(never) == 1
        reasons.append(
            f"{_names(never)} never {'rests' if one else 'rest'} on anything: no atom of "
            f"{kinds} holds of {'it' if one else 'them'} at any time (is the table, or what "
            f"{'it stands' if one else 'they stand'} on, in the scene, its top where "
            f"{'its bottom is' if one else 'their bottoms are'}? are the sizes in metres, and "
            "is each pose its box centre, else the scene file's `origin` says where the frame "
            "sits?)"
        )
    return tuple(reasons)


def _names(names: Sequence[str]) -> str:
    shown = ", ".join(names[:_SHOWN])
    return shown + (f" … ({len(names)} in all)" if len(names) > _SHOWN else "")


__all__ = [
    "MAX_FIXTURE_M",
    "MAX_MOVABLE_M",
    "MAX_SPAN_M",
    "MOVED_M",
    "check_log",
    "check_types",
    "known_object_types",
    "no_action_reasons",
    "support_missing",
]
