"""A TAMP problem as plain data: the objects' initial state and a goal, and its JSON file format.

The sampler (:mod:`dominfer.logic.tasks`) draws these, the simulator builds worlds from them, the
validation of an inferred domain runs on them and reports carry them; none of that needs a
simulator to name one, so the type lives here, beside its one reader and one writer.

A problem file is JSON::

    {
      "format": "dominfer.problem/1",          # optional when read
      "task": "stacking",                      # optional: a name for reports
      "seed": 1000,                            # optional
      "objects": [
        {"name": "a", "type": "block", "size": [0.04, 0.04, 0.04],
         "position": [0.45, 0.1, 0.02], "yaw": 0.0, "properties": {}},
        ...
      ],
      "goal": ["on(a,b)", "on(b,c)"]
    }

``size`` and ``color`` default to the type's model, ``yaw`` to 0, ``properties`` to none; the table
is added when the file has none. Positions are box centres in the world frame, metres.
"""

from __future__ import annotations

import json
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Any

import numpy as np

from dominfer.atomic import atomic_write_text
from dominfer.errors import DominferError, LogicError, UnknownNameError
from dominfer.logic.action import State
from dominfer.logic.atoms import Atom
from dominfer.logic.domain import Domain
from dominfer.logic.geometry import Vec3
from dominfer.logic.object_models import TABLE_CENTER, Color, model
from dominfer.logic.problem import Problem
from dominfer.logic.scene import SceneArrays
from dominfer.logic.terms import Object
from dominfer.logic.vocabulary import Vocabulary, true_atoms

PROBLEM_FORMAT = "dominfer.problem/1"
GRIPPER_HOME: Vec3 = (0.3, 0.0, 0.45)  # the gripper's position before a problem starts
GRIPPER_OPEN = 0.08  # m between the fingers


@dataclass(frozen=True)
class ObjectSpec:
    """One object of a problem in its initial state."""

    name: str
    type: str
    size: Vec3
    color: Color
    position: Vec3  # box centre, world frame
    yaw: float = 0.0  # rad about world z
    properties: Mapping[str, float] = field(default_factory=dict)

    def __post_init__(self) -> None:
        model(self.type)  # raises on an unknown type
        object.__setattr__(self, "properties", MappingProxyType(dict(self.properties)))

    @property
    def fixture(self) -> bool:
        """True for objects that stay where they are (table, regions, sink, stove, bin, pegs):
        their type is registered as a fixture."""
        from dominfer.logic.registry import registry

        return registry().object_type(self.type).fixture

    @property
    def quaternion(self) -> tuple[float, float, float, float]:
        """Orientation (x, y, z, w) from the yaw."""
        half = self.yaw / 2.0
        return (0.0, 0.0, float(np.sin(half)), float(np.cos(half)))


@dataclass(frozen=True)
class TaskProblem:
    """A problem: the objects' initial state and a goal of vocabulary atoms."""

    task: str
    seed: int
    n_objects: int
    objects: tuple[ObjectSpec, ...]
    goal: frozenset[Atom]

    @property
    def name(self) -> str:
        """``task-objects-seed``: how reports and logs name the problem."""
        return f"{self.task}-{self.n_objects}-{self.seed}"

    def object(self, name: str) -> ObjectSpec:
        """The object called ``name``."""
        for o in self.objects:
            if o.name == name:
                return o
        raise UnknownNameError("object", name, (o.name for o in self.objects))

    @property
    def movables(self) -> tuple[ObjectSpec, ...]:
        """The objects the robot can move."""
        return tuple(o for o in self.objects if not o.fixture)

    def scene(self) -> SceneArrays:
        """The initial state as classifier input (one time step, gripper open at home)."""
        return SceneArrays.from_objects(
            {
                o.name: {
                    "type": o.type,
                    "size": o.size,
                    "position": o.position,
                    "quaternion": o.quaternion,
                    "properties": dict(o.properties),
                }
                for o in self.objects
            },
            gripper_position=GRIPPER_HOME,
            gripper_width=GRIPPER_OPEN,
        )

    def initial_state(self, vocabulary: Vocabulary) -> State:
        """Every atom of the vocabulary that the classifiers find true in the initial state."""
        return true_atoms(vocabulary.evaluate(self.scene()), 0)

    def problem(
        self, domain: Domain, vocabulary: Vocabulary, state: State | None = None
    ) -> Problem:
        """The PDDL problem of this sample for ``domain``: init is ``state`` (by default the
        initial state grounded by the classifiers) restricted to the domain's predicates."""
        atoms = self.initial_state(vocabulary) if state is None else state
        keep = domain.predicate_names
        return Problem(
            self.name,
            domain.name,
            (Object(o.name, o.type) for o in self.objects),
            (a for a in atoms if a.predicate in keep),
            self.goal,
        )

    # --- the file format --------------------------------------------------------------------

    def to_json(self) -> str:
        """The problem in the JSON format above."""
        return json.dumps(
            {
                "format": PROBLEM_FORMAT,
                "task": self.task,
                "seed": self.seed,
                "objects": [
                    {
                        "name": o.name,
                        "type": o.type,
                        "size": list(o.size),
                        "color": list(o.color),
                        "position": list(o.position),
                        "yaw": o.yaw,
                        "properties": dict(o.properties),
                    }
                    for o in self.objects
                ],
                "goal": sorted(str(a) for a in self.goal),
            },
            indent=2,
        )

    @classmethod
    def from_json(cls, text: str, source: str = "<problem>") -> TaskProblem:
        """A problem from the JSON format above; errors name ``source``."""
        try:
            data = json.loads(text)
        except json.JSONDecodeError as exc:
            raise LogicError(f"not JSON: {exc.msg}", where=f"{source}:{exc.lineno}") from None
        except RecursionError:
            raise LogicError("JSON nested too deeply", where=source) from None
        return cls.from_value(data, source)

    @classmethod
    def from_value(cls, data: Any, source: str = "<problem>") -> TaskProblem:
        """A problem from the parsed JSON value of the format above."""
        if not isinstance(data, dict) or not isinstance(data.get("objects"), list):
            raise LogicError("expected an object with an 'objects' list and a 'goal'", source)
        fmt = data.get("format", PROBLEM_FORMAT)
        if fmt != PROBLEM_FORMAT:
            raise LogicError(
                f"unknown problem format {fmt!r}", source, f"expected {PROBLEM_FORMAT}"
            )
        try:
            objects = [_object(o, f"{source}: objects[{i}]") for i, o in enumerate(data["objects"])]
            if not any(o.type == "table" for o in objects):
                t = model("table")
                objects.insert(0, ObjectSpec("table", "table", t.size, t.color, TABLE_CENTER))
            goal = frozenset(Atom.parse(str(g)) for g in data.get("goal", []))
            seed = int(data.get("seed", 0))
        except (TypeError, ValueError) as exc:
            raise LogicError(f"{exc}", source) from None
        except DominferError as exc:
            raise LogicError(f"{exc}", source) from None
        names = {o.name for o in objects}
        for atom in goal:
            unknown = [o for o in atom.objects if o not in names]
            if unknown:
                raise LogicError(f"goal {atom} names unknown objects {unknown}", source)
        if not goal:
            raise LogicError("the problem has no goal", source)
        movables = sum(not o.fixture for o in objects)
        return cls(str(data.get("task", "custom")), seed, movables, tuple(objects), goal)


def _object(raw: Any, where: str) -> ObjectSpec:
    if not isinstance(raw, dict) or "name" not in raw or "type" not in raw:
        raise LogicError("an object needs at least 'name' and 'type'", where)
    m = model(str(raw["type"]))
    try:
        size = tuple(float(v) for v in raw.get("size", m.size))
        position = tuple(float(v) for v in raw["position"])
        color = tuple(float(v) for v in raw.get("color", m.color))
        yaw = float(raw.get("yaw", 0.0))
        properties = {str(k): float(v) for k, v in raw.get("properties", {}).items()}
    except (KeyError, TypeError, ValueError, AttributeError) as exc:
        raise LogicError(f"{exc!r} in object {raw.get('name')!r}", where) from None
    if len(size) != 3 or len(position) != 3 or len(color) != 4:
        raise LogicError("size and position take 3 numbers, color 4", where)
    return ObjectSpec(
        str(raw["name"]),
        str(raw["type"]),
        (size[0], size[1], size[2]),
        (color[0], color[1], color[2], color[3]),
        (position[0], position[1], position[2]),
        yaw,
        properties,
    )


def read_task_problems(paths: Iterable[str | Path]) -> tuple[TaskProblem, ...]:
    """Problems from JSON files."""
    out = []
    for path in paths:
        try:
            text = Path(path).read_text(encoding="utf-8")
        except OSError as exc:
            raise LogicError(f"cannot read the problem file: {exc.strerror}", str(path)) from None
        out.append(TaskProblem.from_json(text, str(path)))
    return tuple(out)


def write_task_problem(path: str | Path, problem: TaskProblem) -> None:
    """Write a problem file, atomically."""
    atomic_write_text(path, problem.to_json() + "\n")
