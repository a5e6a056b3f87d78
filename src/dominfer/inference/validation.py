"""Validation problems Q_v: drawn from the simulator's sampler, or read from problem files.

A problem file is JSON that states a problem without the sampler::

    {
      "task": "stacking",                      # optional: a name for reports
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
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

from dominfer.atomic import atomic_write_text
from dominfer.errors import DominferError, InferenceError
from dominfer.logic.atoms import Atom
from dominfer.sim.objects import TABLE_CENTER, model
from dominfer.sim.tasks import ObjectSpec, TaskProblem, sample_problem


def sample_validation(
    task: str, count: int, objects: Sequence[int] = (3,), seed: int = 1000
) -> tuple[TaskProblem, ...]:
    """``count`` problems of ``task``, cycling through the object numbers, seeds from ``seed``.

    The seeds differ from those of demonstrations recorded with small seeds, so the validation
    problems are not the demonstrated ones.
    """
    if count < 1 or not objects:
        raise InferenceError("need at least one validation problem and one object number")
    return tuple(sample_problem(task, objects[i % len(objects)], seed + i) for i in range(count))


def _object(raw: Any, where: str) -> ObjectSpec:
    if not isinstance(raw, dict) or "name" not in raw or "type" not in raw:
        raise InferenceError(f"{where}: an object needs at least 'name' and 'type'")
    m = model(str(raw["type"]))
    try:
        size = tuple(float(v) for v in raw.get("size", m.size))
        position = tuple(float(v) for v in raw["position"])
        color = tuple(float(v) for v in raw.get("color", m.color))
        yaw = float(raw.get("yaw", 0.0))
        properties = {str(k): float(v) for k, v in raw.get("properties", {}).items()}
    except (KeyError, TypeError, ValueError) as exc:
        raise InferenceError(f"{where}: {exc!r} in object {raw.get('name')!r}") from None
    if len(size) != 3 or len(position) != 3 or len(color) != 4:
        raise InferenceError(f"{where}: size and position take 3 numbers, color 4")
    return ObjectSpec(
        str(raw["name"]),
        str(raw["type"]),
        (size[0], size[1], size[2]),
        (color[0], color[1], color[2], color[3]),
        (position[0], position[1], position[2]),
        yaw,
        properties,
    )


def problem_from_json(text: str, source: str = "<problem>") -> TaskProblem:
    """A validation problem from the JSON format above."""
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise InferenceError(f"{source}:{exc.lineno}: not JSON: {exc.msg}") from None
    if not isinstance(data, dict) or not isinstance(data.get("objects"), list):
        raise InferenceError(f"{source}: expected an object with an 'objects' list and a 'goal'")
    try:
        objects = [_object(o, f"{source}: objects[{i}]") for i, o in enumerate(data["objects"])]
        if not any(o.type == "table" for o in objects):
            t = model("table")
            objects.insert(0, ObjectSpec("table", "table", t.size, t.color, TABLE_CENTER))
        goal = frozenset(Atom.parse(str(g)) for g in data.get("goal", []))
    except DominferError as exc:
        raise InferenceError(f"{source}: {exc}") from None
    names = {o.name for o in objects}
    for atom in goal:
        unknown = [o for o in atom.objects if o not in names]
        if unknown:
            raise InferenceError(f"{source}: goal {atom} names unknown objects {unknown}")
    if not goal:
        raise InferenceError(f"{source}: the problem has no goal")
    movables = sum(not o.fixture for o in objects)
    return TaskProblem(str(data.get("task", "custom")), 0, movables, tuple(objects), goal)


def problem_to_json(problem: TaskProblem) -> str:
    """The problem in the JSON format above."""
    return json.dumps(
        {
            "task": problem.task,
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
                for o in problem.objects
            ],
            "goal": sorted(str(a) for a in problem.goal),
        },
        indent=2,
    )


def read_problems(paths: Iterable[str | Path]) -> tuple[TaskProblem, ...]:
    """Validation problems from JSON files."""
    out = []
    for path in paths:
        try:
            text = Path(path).read_text(encoding="utf-8")
        except OSError as exc:
            raise InferenceError(f"{path}: cannot read the problem file: {exc.strerror}") from None
        out.append(problem_from_json(text, str(path)))
    return tuple(out)


def write_problem(path: str | Path, problem: TaskProblem) -> None:
    """Write a validation problem file, atomically."""
    atomic_write_text(path, problem_to_json(problem) + "\n")
