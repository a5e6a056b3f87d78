"""dominfer's own twelve tasks, registered as the built-in plugin's: their samplers and reference
domains (``logic/domains/*.pddl``: hand-written, for the scripted demonstrator, dataset labels and
tests; inference never reads them).

Nine basic tasks (stacking, unstacking, sorting, washing, grilling, cooking, table cleaning,
painting, Towers of Hanoi) and three composed of them, never seen in training (unpack and cook,
cook and plate, labeling). Painting and labeling hold a pen, which a tracker of objects does not
see in a hand: no human demonstration is generated for them.
"""

from __future__ import annotations

import itertools
from collections.abc import Iterable
from pathlib import Path

import numpy as np

from dominfer.logic.atoms import Atom
from dominfer.logic.layout import Layout, LayoutError, grid_offsets
from dominfer.logic.object_models import COLOR_NAMES, PALETTE, disk_size
from dominfer.logic.registry import DOMINFER
from dominfer.logic.task_problem import ObjectSpec

_DOMAINS = Path(__file__).resolve().parent / "domains"
_ROOM_TEMPERATURE = 20.0


def _food_props(dirty: bool = False) -> dict[str, float]:
    return {"temperature": _ROOM_TEMPERATURE, "dirt": 1.0 if dirty else 0.0}


def _blocks(layout: Layout, n: int, **props: float) -> list[ObjectSpec]:
    colors = [COLOR_NAMES[i % len(COLOR_NAMES)] for i in range(n)]
    return [
        layout.add_on_table(f"block{i}", "block", color=PALETTE[c], properties=props or None)
        for i, c in enumerate(colors)
    ]


def _foods(layout: Layout, n: int, *, dirty: bool) -> list[ObjectSpec]:
    return [
        layout.add_on_table(f"food{i}", "food", properties=_food_props(dirty)) for i in range(n)
    ]


def _each(predicate: str, objects: Iterable[ObjectSpec]) -> set[Atom]:
    return {Atom(predicate, (o.name,)) for o in objects}


SINK_XY = (0.45, -0.3)
STOVE_XY = (0.45, 0.3)
BIN_XY = (0.45, -0.3)


# --- the nine basic tasks ------------------------------------------------------------------------


@DOMINFER.task(
    "stacking",
    description="Stack all cubes into one tower, in a given order.",
    max_objects=12,
    reference_domain=_DOMAINS / "blocksworld.pddl",
)
def _stacking(layout: Layout, n: int) -> frozenset[Atom]:
    blocks = _blocks(layout, n)
    order = [blocks[i] for i in layout.rng.permutation(n)]
    return frozenset(Atom("on", (a.name, b.name)) for a, b in itertools.pairwise(order))


@DOMINFER.task(
    "unstacking",
    description="Take towers of cubes apart onto the table.",
    max_objects=15,
    reference_domain=_DOMAINS / "blocksworld.pddl",
)
def _unstacking(layout: Layout, n: int) -> frozenset[Atom]:
    n_towers = int(layout.rng.integers(1, max(1, n // 2) + 1))
    heights = np.ones(n_towers, dtype=int)
    for _ in range(n - n_towers):
        heights[layout.rng.integers(n_towers)] += 1
    if heights.max() < 2:  # pragma: no cover - n >= 2 and n_towers <= n // 2 rule this out
        raise LayoutError("unstacking needs a tower of two or more cubes")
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


@DOMINFER.task(
    "sorting",
    description="Carry each cube into the region of its colour.",
    max_objects=12,
    reference_domain=_DOMAINS / "sorting.pddl",
)
def _sorting(layout: Layout, n: int) -> frozenset[Atom]:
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


@DOMINFER.task(
    "washing",
    description="Wash every food item in the sink.",
    max_objects=9,
    reference_domain=_DOMAINS / "washing.pddl",
)
def _washing(layout: Layout, n: int) -> frozenset[Atom]:
    layout.add_fixture("sink", "sink", SINK_XY, layout.size_of("sink"))
    return frozenset(_each("cleaned", _foods(layout, n, dirty=True)))


@DOMINFER.task(
    "grilling",
    description="Cook every food item on the stove.",
    max_objects=9,
    reference_domain=_DOMAINS / "grilling.pddl",
)
def _grilling(layout: Layout, n: int) -> frozenset[Atom]:
    layout.add_fixture("stove", "stove", STOVE_XY, layout.size_of("stove"))
    return frozenset(_each("cooked", _foods(layout, n, dirty=False)))


@DOMINFER.task(
    "cooking",
    description="Wash every food item, then cook it.",
    max_objects=9,
    reference_domain=_DOMAINS / "cooking.pddl",
)
def _cooking(layout: Layout, n: int) -> frozenset[Atom]:
    layout.add_fixture("sink", "sink", SINK_XY, layout.size_of("sink"))
    layout.add_fixture("stove", "stove", STOVE_XY, layout.size_of("stove"))
    foods = _foods(layout, n, dirty=True)
    return frozenset(_each("cleaned", foods) | _each("cooked", foods))


@DOMINFER.task(
    "table_cleaning",
    description="Put everything on the table into the bin.",
    max_objects=9,
    reference_domain=_DOMAINS / "table_cleaning.pddl",
)
def _table_cleaning(layout: Layout, n: int) -> frozenset[Atom]:
    layout.add_fixture("bin", "bin", BIN_XY, layout.size_of("bin"))
    n_food = n // 2
    items = _blocks(layout, n - n_food) + [
        layout.add_on_table(f"food{i}", "food", properties=_food_props()) for i in range(n_food)
    ]
    return frozenset(_each("in_bin", items))


@DOMINFER.task(
    "painting",
    description="Hold the pen and draw on every sheet of paper.",
    max_objects=12,
    reference_domain=_DOMAINS / "painting.pddl",
    human_demo=False,
)
def _painting(layout: Layout, n: int) -> frozenset[Atom]:
    papers = [
        layout.add_on_table(f"paper{i}", "paper", properties={"ink": 0.0}) for i in range(n - 1)
    ]
    layout.add_on_table("pen", "pen")
    return frozenset(_each("drawn", papers))


@DOMINFER.task(
    "hanoi",
    description="Move the tower of disks to the last peg (Towers of Hanoi).",
    max_objects=15,
    reference_domain=_DOMAINS / "hanoi.pddl",
)
def _hanoi(layout: Layout, n: int) -> frozenset[Atom]:
    pegs = [
        layout.add_fixture(f"peg_{k}", "peg", (0.5, y), layout.size_of("peg"))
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


@DOMINFER.task(
    "unpack_and_cook",
    description="Take the food out of the bin and cook it.",
    max_objects=9,
    composed=True,
    reference_domain=_DOMAINS / "unpack_and_cook.pddl",
)
def _unpack_and_cook(layout: Layout, n: int) -> frozenset[Atom]:
    bin_ = layout.add_fixture("bin", "bin", BIN_XY, layout.size_of("bin"))
    layout.add_fixture("stove", "stove", STOVE_XY, layout.size_of("stove"))
    foods = [
        layout.add_on(f"food{i}", "food", bin_, properties=_food_props(), offset=offset)
        for i, offset in enumerate(grid_offsets(n, bin_.size))
    ]
    return frozenset(_each("cooked", foods))


@DOMINFER.task(
    "cook_and_plate",
    description="Cook the food, then serve each item on its plate.",
    max_objects=14,
    composed=True,
    reference_domain=_DOMAINS / "cook_and_plate.pddl",
)
def _cook_and_plate(layout: Layout, n: int) -> frozenset[Atom]:
    layout.add_fixture("stove", "stove", STOVE_XY, layout.size_of("stove"))
    n_plates = n // 2
    plates = [layout.add_on_table(f"plate{i}", "plate") for i in range(n_plates)]
    foods = _foods(layout, n - n_plates, dirty=False)
    goal = _each("cooked", foods)
    goal |= {Atom("on", (f.name, p.name)) for f, p in zip(foods, plates, strict=False)}
    return frozenset(goal)


@DOMINFER.task(
    "labeling",
    description="Hold the pen and label every cube.",
    max_objects=15,
    composed=True,
    reference_domain=_DOMAINS / "labeling.pddl",
    human_demo=False,
)
def _labeling(layout: Layout, n: int) -> frozenset[Atom]:
    blocks = _blocks(layout, n - 1, label=0.0)
    layout.add_on_table("pen", "pen")
    return frozenset(_each("labeled", blocks))
