"""What a policy decides from: the scene's objects, their state now, and the goal.

A :class:`Decision` is plain data, the same whether it was read off a demonstration in a dataset
(:mod:`dominfer.models.bc.pairs`) or observed in a simulated world while a policy runs
(:mod:`dominfer.rollout.policy_run`): the objects in node order, the logical state as the
vocabulary's classifiers see it, each object's continuous state (box centre, orientation, size,
properties) and the goal atoms.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

from dominfer.errors import LogicError
from dominfer.logic.atoms import Atom
from dominfer.logic.geometry import Vec3


def property_names() -> tuple[str, ...]:
    """The continuous properties an object's state may hold, sorted: dominfer's (temperature,
    dirt, ink, label) and the loaded plugins'."""
    from dominfer.logic.registry import registry

    return tuple(sorted(registry().properties))


@dataclass(frozen=True)
class ContinuousObject:
    """One object's continuous state: box centre, orientation (x, y, z, w), size, properties."""

    position: Vec3
    quaternion: tuple[float, float, float, float]
    size: Vec3
    properties: Mapping[str, float] = field(default_factory=dict)

    def __post_init__(self) -> None:
        values = (*self.position, *self.quaternion, *self.size, *self.properties.values())
        if not all(math.isfinite(v) for v in values):
            raise LogicError(f"object state has a NaN or infinite value: {self}")
        known = property_names()
        unknown = sorted(set(self.properties) - set(known))
        if unknown:
            raise LogicError(
                f"unknown object properties {unknown}", hint=f"known: {', '.join(known)}"
            )
        object.__setattr__(self, "properties", MappingProxyType(dict(self.properties)))


ContinuousState = Mapping[str, ContinuousObject]
"""Object name → its continuous state."""


@dataclass(frozen=True)
class Decision:
    """One decision point: the scene's objects and their state now, and the goal."""

    objects: tuple[tuple[str, str], ...]  # (name, type), the node order
    state: frozenset[Atom]  # the logical state now, as the classifiers see it
    continuous: ContinuousState  # object name → continuous state (every object)
    goal: frozenset[Atom]


def continuous_state(
    objects: Iterable[tuple[str, Vec3]],
    poses: Mapping[str, tuple[Any, Any]],
    properties: Mapping[str, Mapping[str, float]],
) -> dict[str, ContinuousObject]:
    """Continuous state from poses (name → (position, quaternion)) and properties (name →
    property → value; those not in :func:`property_names` are left out); ``objects`` gives each
    object's name and size."""
    known = property_names()
    out = {}
    for name, size in objects:
        position, quaternion = poses[name]
        out[name] = ContinuousObject(
            tuple(float(v) for v in position),  # type: ignore[arg-type]
            tuple(float(v) for v in quaternion),  # type: ignore[arg-type]
            size,
            {k: float(v) for k, v in properties.get(name, {}).items() if k in known},
        )
    return out
