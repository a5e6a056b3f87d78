"""The twelve tasks and their problem sampler.

What each task is (name, description, object range, basic or composed) is plain data in the task
catalogue (:mod:`dominfer.logic.task_catalogue`); here each gets its sampler and its reference
domain, registered with ``@register_task(name, oracle=...)``.

``sample_problem(task, n_objects, seed)`` lays out a task's fixtures, draws the poses of its movable
objects uniformly over the free workspace (no two footprints overlap, all within the arm's reach),
and states the goal as atoms of the vocabulary. The same seed gives the same problem. ``n_objects``
counts the movable objects (disks, cubes, food, pen and paper, plates); fixtures come on top.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from functools import cache
from importlib import resources
from math import hypot

import numpy as np

from dominfer.errors import SimError, UnknownNameError
from dominfer.logic.atoms import Atom
from dominfer.logic.domain import Domain
from dominfer.logic.geometry import Vec3
from dominfer.logic.object_models import (
    COLOR_NAMES,
    PALETTE,
    TABLE_CENTER,
    WORKSPACE_RADIUS,
    WORKSPACE_X,
    WORKSPACE_Y,
    Color,
    disk_size,
    model,
    support_height,
)
from dominfer.logic.pddl_io import domain_from_pddl
from dominfer.logic.task_catalogue import MAX_OBJECTS as MAX_OBJECTS
from dominfer.logic.task_catalogue import PAPER_MAX_OBJECTS as PAPER_MAX_OBJECTS
from dominfer.logic.task_catalogue import TaskInfo, add_task, task_info
from dominfer.logic.task_problem import ObjectSpec, TaskProblem

_ROOM_TEMPERATURE = 20.0


Sampler = Callable[["_Layout", int], frozenset[Atom]]


@dataclass(frozen=True)
class Task:
    """One of the tasks: its catalogue entry, how to sample its problems, which reference domain
    solves them."""

    info: TaskInfo
    oracle: str  # file name (without .pddl) of the hand-written reference domain
    sampler: Sampler = field(repr=False, compare=False)

    @property
    def name(self) -> str:
        """The task's name."""
        return self.info.name

    @property
    def description(self) -> str:
        """What the task asks for, in one sentence."""
        return self.info.description

    @property
    def composed(self) -> bool:
        """True for a composed task (never seen in training)."""
        return self.info.composed

    @property
    def min_objects(self) -> int:
        """The fewest movables a problem of the task has."""
        return self.info.min_objects

    @property
    def max_objects(self) -> int:
        """The most movables the task's fixtures allow (:class:`TaskInfo`)."""
        return self.info.max_objects

    def reference_domain(self) -> Domain:
        """The hand-written reference domain: drives the demonstrator, checks results in tests."""
        return reference_domain(self.oracle)


TASKS: dict[str, Task] = {}


def register_task(task_: str | TaskInfo, *, oracle: str) -> Callable[[Sampler], Sampler]:
    """Register the decorated function as the problem sampler of ``task_``: the name of a task of
    the catalogue (:mod:`dominfer.logic.task_catalogue`), or a new task's entry, which is added to
    the catalogue."""
    info = add_task(task_) if isinstance(task_, TaskInfo) else task_info(task_)

    def decorate(fn: Sampler) -> Sampler:
        if info.name in TASKS:
            raise SimError(f"task {info.name!r} is registered twice")
        TASKS[info.name] = Task(info, oracle, fn)
        return fn

    return decorate


def task(name: str) -> Task:
    """The task called ``name``."""
    try:
        return TASKS[name]
    except KeyError:
        raise UnknownNameError("task", name, TASKS) from None


@cache
def reference_domain(oracle: str) -> Domain:
    """The reference domain in ``sim/domains/<oracle>.pddl``."""
    path = resources.files("dominfer.sim") / "domains" / f"{oracle}.pddl"
    return domain_from_pddl(path.read_text(encoding="utf-8"), f"dominfer/sim/domains/{oracle}.pddl")


LAYOUT_ATTEMPTS = 20  # draws of a layout before a sampler gives up on a seed


def sample_problem(task_name: str, n_objects: int, seed: int) -> TaskProblem:
    """A problem of ``task_name`` with ``n_objects`` movable objects; same seed, same problem."""
    t = task(task_name)
    if not t.min_objects <= n_objects <= t.max_objects:
        raise SimError(
            f"task {task_name} takes {t.min_objects} to {t.max_objects} objects, got {n_objects}"
        )
    key = [seed, n_objects, _stable_hash(task_name)]
    for attempt in range(LAYOUT_ATTEMPTS):
        # a crowded draw that leaves no room for the last objects is drawn again, from a key
        # that still depends only on the seed; the first attempt keeps the original key
        layout = _Layout(np.random.default_rng(key if attempt == 0 else [*key, attempt]))
        layout.add_fixture("table", "table", TABLE_CENTER_XY, model("table").size)
        try:
            goal = t.sampler(layout, n_objects)
        except SimError:
            continue
        return TaskProblem(task_name, seed, n_objects, tuple(layout.objects), frozenset(goal))
    raise SimError(
        f"task {task_name}: no layout of {n_objects} objects fits the table in "
        f"{LAYOUT_ATTEMPTS} draws from seed {seed}"
    )


def _stable_hash(text: str) -> int:
    return sum((i + 1) * ord(c) for i, c in enumerate(text))


TABLE_CENTER_XY = (TABLE_CENTER[0], TABLE_CENTER[1])


# --- layout --------------------------------------------------------------------------------------


class _Layout:
    """Objects placed so far, and free-space sampling for the next ones."""

    _GAP = 0.035  # m kept free around every footprint, room for the gripper's fingers

    def __init__(self, rng: np.random.Generator) -> None:
        self.rng = rng
        self.objects: list[ObjectSpec] = []
        self._footprints: list[tuple[float, float, float, float]] = []  # x, y, half-x, half-y

    def add_fixture(self, name: str, type_: str, xy: tuple[float, float], size: Vec3) -> ObjectSpec:
        z = TABLE_CENTER[2] if type_ == "table" else size[2] / 2.0
        spec = ObjectSpec(name, type_, size, _fixture_color(type_, name), (xy[0], xy[1], z))
        self.objects.append(spec)
        if type_ != "table":
            self._footprints.append((xy[0], xy[1], size[0] / 2, size[1] / 2))
        return spec

    def _free(self, x: float, y: float, hx: float, hy: float) -> bool:
        if hypot(x, y) + max(hx, hy) > WORKSPACE_RADIUS:
            return False
        return all(
            abs(x - fx) >= hx + fhx + self._GAP or abs(y - fy) >= hy + fhy + self._GAP
            for fx, fy, fhx, fhy in self._footprints
        )

    def free_xy(self, size: Vec3) -> tuple[float, float]:
        """A uniformly drawn free spot on the table for a footprint of ``size``."""
        hx, hy = size[0] / 2, size[1] / 2
        for _ in range(5000):
            x = float(self.rng.uniform(WORKSPACE_X[0] + hx, WORKSPACE_X[1] - hx))
            y = float(self.rng.uniform(WORKSPACE_Y[0] + hy, WORKSPACE_Y[1] - hy))
            if self._free(x, y, hx, hy):
                return x, y
        raise SimError(f"no free spot on the table for a {size[0]:.2f}×{size[1]:.2f} m object")

    def add_on_table(
        self,
        name: str,
        type_: str,
        *,
        size: Vec3 | None = None,
        color: Color | None = None,
        properties: Mapping[str, float] | None = None,
    ) -> ObjectSpec:
        m = model(type_)
        size = size or m.size
        x, y = self.free_xy(size)
        return self._add(name, type_, size, color or m.color, (x, y, size[2] / 2), properties)

    def add_on(
        self,
        name: str,
        type_: str,
        below: ObjectSpec,
        *,
        size: Vec3 | None = None,
        color: Color | None = None,
        properties: Mapping[str, float] | None = None,
        offset: tuple[float, float] = (0.0, 0.0),
    ) -> ObjectSpec:
        """Put an object on top of (or, for a tray, inside) ``below``."""
        m = model(type_)
        size = size or m.size
        base = below.position[2] - below.size[2] / 2
        top = base + (support_height(below.type, below.size) if below.fixture else below.size[2])
        position = (below.position[0] + offset[0], below.position[1] + offset[1], top + size[2] / 2)
        return self._add(name, type_, size, color or m.color, position, properties, footprint=False)

    def _add(
        self,
        name: str,
        type_: str,
        size: Vec3,
        color: Color,
        position: Vec3,
        properties: Mapping[str, float] | None,
        *,
        footprint: bool = True,
    ) -> ObjectSpec:
        spec = ObjectSpec(name, type_, size, color, position, 0.0, properties or {})
        self.objects.append(spec)
        if footprint:
            self._footprints.append((position[0], position[1], size[0] / 2, size[1] / 2))
        return spec


def _fixture_color(type_: str, name: str) -> Color:
    for color in COLOR_NAMES:
        if name.endswith(color):
            r, g, b, _ = PALETTE[color]
            return (r, g, b, 0.6)
    return model(type_).color


def _grid_offsets(n: int, size: Vec3, spacing: float = 0.08) -> list[tuple[float, float]]:
    """Up to nine spots in a tray or on a plate: a 3×3 grid with ``spacing``."""
    cells = [(i, j) for i in (-1, 0, 1) for j in (-1, 0, 1)]
    cells.sort(key=lambda c: (abs(c[0]) + abs(c[1]), c))
    if n > len(cells) or spacing * 1.5 > size[0] / 2 + 0.01:
        raise SimError(f"{n} objects do not fit a {size[0]:.2f} m tray")
    return [(i * spacing, j * spacing) for i, j in cells[:n]]


def _food_props(dirty: bool = False) -> dict[str, float]:
    return {"temperature": _ROOM_TEMPERATURE, "dirt": 1.0 if dirty else 0.0}


def _blocks(layout: _Layout, n: int, **props: float) -> list[ObjectSpec]:
    colors = [COLOR_NAMES[i % len(COLOR_NAMES)] for i in range(n)]
    return [
        layout.add_on_table(f"block{i}", "block", color=PALETTE[c], properties=props or None)
        for i, c in enumerate(colors)
    ]


def _foods(layout: _Layout, n: int, *, dirty: bool) -> list[ObjectSpec]:
    return [
        layout.add_on_table(f"food{i}", "food", properties=_food_props(dirty)) for i in range(n)
    ]


def _each(predicate: str, objects: Iterable[ObjectSpec]) -> set[Atom]:
    return {Atom(predicate, (o.name,)) for o in objects}


SINK_XY = (0.45, -0.3)
STOVE_XY = (0.45, 0.3)
BIN_XY = (0.45, -0.3)


# --- the nine basic tasks ------------------------------------------------------------------------


@register_task("stacking", oracle="blocksworld")
def _stacking(layout: _Layout, n: int) -> frozenset[Atom]:
    blocks = _blocks(layout, n)
    order = [blocks[i] for i in layout.rng.permutation(n)]
    return frozenset(Atom("on", (a.name, b.name)) for a, b in itertools.pairwise(order))


@register_task("unstacking", oracle="blocksworld")
def _unstacking(layout: _Layout, n: int) -> frozenset[Atom]:
    n_towers = int(layout.rng.integers(1, max(1, n // 2) + 1))
    heights = np.ones(n_towers, dtype=int)
    for _ in range(n - n_towers):
        heights[layout.rng.integers(n_towers)] += 1
    if heights.max() < 2:  # pragma: no cover - n >= 2 and n_towers <= n // 2 rule this out
        raise SimError("unstacking needs a tower of two or more cubes")
    blocks: list[ObjectSpec] = []
    index = 0
    for height in heights:
        color = PALETTE[COLOR_NAMES[index % len(COLOR_NAMES)]]
        below = layout.add_on_table(f"block{index}", "block", color=color)
        blocks.append(below)
        index += 1
        for _ in range(height - 1):
            color = PALETTE[COLOR_NAMES[index % len(COLOR_NAMES)]]
            below = layout.add_on(f"block{index}", "block", below, color=color)
            blocks.append(below)
            index += 1
    return frozenset(_each("on_table", blocks))


@register_task("sorting", oracle="sorting")
def _sorting(layout: _Layout, n: int) -> frozenset[Atom]:
    colors = COLOR_NAMES[: 2 if n < 4 else 3]
    regions = {}
    for k, color in enumerate(colors):
        y = (k - (len(colors) - 1) / 2) * 0.25
        regions[color] = layout.add_fixture(
            f"region_{color}", "region", (0.58, y), (0.16, 0.16, 0.002)
        )
    goal = set()
    # As many cubes of each colour as the others, give or take one: four fit in a region.
    balanced = [colors[i % len(colors)] for i in layout.rng.permutation(n)]
    for i, color in enumerate(balanced):
        block = layout.add_on_table(f"block{i}", "block", color=PALETTE[color])
        goal.add(Atom("in_region", (block.name, regions[color].name)))
    return frozenset(goal)


@register_task("washing", oracle="washing")
def _washing(layout: _Layout, n: int) -> frozenset[Atom]:
    layout.add_fixture("sink", "sink", SINK_XY, model("sink").size)
    return frozenset(_each("cleaned", _foods(layout, n, dirty=True)))


@register_task("grilling", oracle="grilling")
def _grilling(layout: _Layout, n: int) -> frozenset[Atom]:
    layout.add_fixture("stove", "stove", STOVE_XY, model("stove").size)
    return frozenset(_each("cooked", _foods(layout, n, dirty=False)))


@register_task("cooking", oracle="cooking")
def _cooking(layout: _Layout, n: int) -> frozenset[Atom]:
    layout.add_fixture("sink", "sink", SINK_XY, model("sink").size)
    layout.add_fixture("stove", "stove", STOVE_XY, model("stove").size)
    foods = _foods(layout, n, dirty=True)
    return frozenset(_each("cleaned", foods) | _each("cooked", foods))


@register_task("table_cleaning", oracle="table_cleaning")
def _table_cleaning(layout: _Layout, n: int) -> frozenset[Atom]:
    layout.add_fixture("bin", "bin", BIN_XY, model("bin").size)
    n_food = n // 2
    items = _blocks(layout, n - n_food) + [
        layout.add_on_table(f"food{i}", "food", properties=_food_props()) for i in range(n_food)
    ]
    return frozenset(_each("in_bin", items))


@register_task("painting", oracle="painting")
def _painting(layout: _Layout, n: int) -> frozenset[Atom]:
    papers = [
        layout.add_on_table(f"paper{i}", "paper", properties={"ink": 0.0}) for i in range(n - 1)
    ]
    layout.add_on_table("pen", "pen")
    return frozenset(_each("drawn", papers))


@register_task("hanoi", oracle="hanoi")
def _hanoi(layout: _Layout, n: int) -> frozenset[Atom]:
    pegs = [
        layout.add_fixture(f"peg_{k}", "peg", (0.5, y), model("peg").size)
        for k, y in zip("abc", (-0.22, 0.0, 0.22), strict=True)
    ]
    below = pegs[0]
    disks = []
    for rank in reversed(range(n)):  # largest first, at the bottom
        color = PALETTE[COLOR_NAMES[rank % len(COLOR_NAMES)]]
        below = layout.add_on(f"disk{rank}", "disk", below, size=disk_size(rank, n), color=color)
        disks.append(below)
    disks.reverse()  # disks[0] is the smallest
    goal = {Atom("on", (disks[-1].name, pegs[-1].name))}
    goal |= {Atom("on", (a.name, b.name)) for a, b in itertools.pairwise(disks)}
    return frozenset(goal)


# --- the three composed tasks (never seen in training) -------------------------------------------


@register_task("unpack_and_cook", oracle="unpack_and_cook")
def _unpack_and_cook(layout: _Layout, n: int) -> frozenset[Atom]:
    bin_ = layout.add_fixture("bin", "bin", BIN_XY, model("bin").size)
    layout.add_fixture("stove", "stove", STOVE_XY, model("stove").size)
    foods = [
        layout.add_on(f"food{i}", "food", bin_, properties=_food_props(), offset=offset)
        for i, offset in enumerate(_grid_offsets(n, bin_.size))
    ]
    return frozenset(_each("cooked", foods))


@register_task("cook_and_plate", oracle="cook_and_plate")
def _cook_and_plate(layout: _Layout, n: int) -> frozenset[Atom]:
    layout.add_fixture("stove", "stove", STOVE_XY, model("stove").size)
    n_plates = n // 2
    plates = [layout.add_on_table(f"plate{i}", "plate") for i in range(n_plates)]
    foods = _foods(layout, n - n_plates, dirty=False)
    goal = _each("cooked", foods)
    goal |= {Atom("on", (f.name, p.name)) for f, p in zip(foods, plates, strict=False)}
    return frozenset(goal)


@register_task("labeling", oracle="labeling")
def _labeling(layout: _Layout, n: int) -> frozenset[Atom]:
    blocks = _blocks(layout, n - 1, label=0.0)
    layout.add_on_table("pen", "pen")
    return frozenset(_each("labeled", blocks))
