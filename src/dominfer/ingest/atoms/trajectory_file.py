"""Logical trajectories of demos to and from the symbolic trajectory files of other learners.

:func:`to_symbolic` exports an ingested demo (a :class:`LogicalTrajectory`) as a
:class:`~dominfer.logic.trajectory_file.SymbolicTrajectory`, which
:func:`~dominfer.logic.trajectory_file.write_trajectory` writes for other action-model learners;
:func:`from_symbolic` turns a trajectory file back into a :class:`LogicalTrajectory`, so it can be
used wherever a demo is. The file format has no clock and no provenance: what survives the round
trip are the actions, their pre- and post-images and the first and last states. Read back, step
``i`` spans ``[i·step_ns, (i+1)·step_ns)`` and is a labelled step of confidence 1.
"""

from __future__ import annotations

from collections.abc import Iterable

from dominfer.errors import IngestError, LogicError
from dominfer.ingest.atoms.trajectory import LogicalTrajectory, TrajectoryStep
from dominfer.log_format import SceneInfo
from dominfer.logic.action import State
from dominfer.logic.domain import Domain
from dominfer.logic.terms import Object
from dominfer.logic.trajectory_file import SymbolicTrajectory, infer_objects

SECOND_NS = 1_000_000_000
"""The default length of a step read back from a trajectory file."""


def scene_objects(scene: SceneInfo) -> tuple[Object, ...]:
    """The typed objects of a recorded scene, for the ``(:objects …)`` of an export."""
    return tuple(Object(o.name, o.type) for o in scene.objects)


def to_symbolic(
    trajectory: LogicalTrajectory,
    objects: Iterable[Object] | None = None,
    domain: Domain | None = None,
) -> SymbolicTrajectory:
    """The trajectory as alternating states and actions, with typed objects.

    The objects are ``objects`` (e.g. :func:`scene_objects`) or, when only ``domain`` is given,
    those named in the trajectory typed by the domain's signatures. Raises :class:`IngestError`
    when neither is given, when the states do not chain (a step's post-image must be the next
    step's pre-image, the initial state the first pre-image and the final state the last
    post-image: the file has one state between two actions), or when an object is undeclared.
    """
    where = f"trajectory of {trajectory.source}"
    states = _chain(trajectory, where)
    try:
        if objects is not None:
            objs = tuple(objects)
        elif domain is not None:
            objs = infer_objects(states, trajectory.actions, domain)
        else:
            raise IngestError(f"{where}: give the objects or a domain to type them")
        return SymbolicTrajectory(objs, states, trajectory.actions)
    except LogicError as exc:
        raise IngestError(f"{where}: {exc}") from exc


def _chain(trajectory: LogicalTrajectory, where: str) -> list[State]:
    states = [trajectory.initial_state]
    for i, step in enumerate(trajectory.steps):
        if step.pre != states[-1]:
            before = "the initial state" if i == 0 else f"the post-image of step {i - 1}"
            raise IngestError(
                f"{where}: the pre-image of step {i} ({step.action}) differs from {before} in "
                f"{_diff(states[-1], step.pre)}; a trajectory file has one state between actions"
            )
        states.append(step.post)
    if trajectory.final_state != states[-1]:
        raise IngestError(
            f"{where}: the final state differs from the last post-image in "
            f"{_diff(states[-1], trajectory.final_state)}"
        )
    return states


def _diff(a: State, b: State) -> str:
    parts = [f"-{x}" for x in sorted(a - b)] + [f"+{x}" for x in sorted(b - a)]
    return " ".join(parts)


def from_symbolic(
    trajectory: SymbolicTrajectory, source: str, step_ns: int = SECOND_NS
) -> LogicalTrajectory:
    """The logical trajectory of a trajectory file read from ``source``: one labelled step per
    action, step ``i`` over ``[i·step_ns, (i+1)·step_ns)``."""
    if isinstance(step_ns, bool) or not isinstance(step_ns, int) or step_ns <= 0:
        raise IngestError(f"step_ns must be a positive whole number of nanoseconds, got {step_ns}")
    steps = tuple(
        TrajectoryStep(step.action, i * step_ns, (i + 1) * step_ns, step.pre, step.post)
        for i, step in enumerate(trajectory.steps)
    )
    return LogicalTrajectory(source, steps, trajectory.initial_state, trajectory.final_state)
