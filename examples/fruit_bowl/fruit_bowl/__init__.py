"""An example dominfer plugin: fruit into bowls, a task none of dominfer's twelve covers.

It registers what such a task is made of, through the same API dominfer's own tasks use:

- two object types: ``fruit`` (a movable: an apple-sized cylinder) and ``bowl`` (a fixture: an
  open tray);
- a predicate, ``in_bowl(o, b)``, with a vectorized classifier over the scene arrays: o's centre
  lies inside bowl b's box; it says o *rests* in b, so the segmentation of an unlabelled (human)
  demonstration sees where o rests;
- an action, ``put_in_bowl(o, b)``, with its typical effect (the held fruit is released, into the
  bowl) by which segmentation names it, and the skill that executes it in PyBullet, composed of
  dominfer's motion primitives;
- a task, ``fruit_bowl``: 2 to 6 fruits on the table, two bowls, each fruit to go into the bowl
  of its colour; with a reference domain (``fruit_bowl.pddl``) for scripted demonstrations and
  dataset labels. Inference never reads it.

Load it with ``dominfer --plugin examples/fruit_bowl/fruit_bowl …`` (the package folder, or its
``__init__.py``), or install it (``pip install examples/fruit_bowl``: its entry point in the
group ``dominfer.plugins`` makes every dominfer command load it).
"""

from __future__ import annotations

from pathlib import Path

from dominfer.plugins import (
    PALETTE,
    Atom,
    BoolArray,
    IndexArray,
    Layout,
    Motion,
    Plugin,
    SceneArrays,
    inside,
)

plugin = Plugin("fruit_bowl", version="1.0.0", description="Fruit into the bowl of its colour.")

# --- object types --------------------------------------------------------------------------------

plugin.object_type(
    "fruit", "movable", size=(0.045, 0.045, 0.05), shape="cylinder", color="orange", mass=0.08
)
plugin.object_type("bowl", "fixture", size=(0.22, 0.22, 0.06), shape="tray", color="grey")

# --- the predicate -------------------------------------------------------------------------------


@plugin.predicate(
    "in_bowl",
    parameters=[("o", "movable"), ("b", "bowl")],
    rests_on=True,
    z_tol=0.015,  # m, o's centre may be this far above the bowl's rim
    xy_margin=0.0,  # m, the bowl's footprint grows by this on every side
)
def in_bowl(scene: SceneArrays, args: IndexArray, *, z_tol: float, xy_margin: float) -> BoolArray:
    """o's centre lies inside the box of bowl b."""
    return inside(scene, args[:, 0], args[:, 1], z_tol, xy_margin)


# --- the action and its skill ---------------------------------------------------------------------

plugin.action(
    "put_in_bowl",
    [("o", "movable"), ("b", "bowl")],
    effect=["-holding(o)!", "+hand_empty()", "+in_bowl(o,b)!"],
    description="held o is released into bowl b",
)


@plugin.skill("put_in_bowl")
def put_in_bowl(m: Motion, o: str, b: str) -> None:
    """Put the held fruit down on a free spot inside bowl b."""
    m.place_in(o, b, kind="bowl")


# --- the task --------------------------------------------------------------------------------------

BOWLS = {"red": (0.42, -0.28), "green": (0.42, 0.28)}  # where each bowl stands, by colour


@plugin.task(
    "fruit_bowl",
    description="Put every fruit into the bowl of its colour.",
    min_objects=2,
    max_objects=6,
    reference_domain=Path(__file__).with_name("fruit_bowl.pddl"),
)
def sample(layout: Layout, n: int) -> set[Atom]:
    """Two bowls (red and green) and ``n`` fruits on the table, half of each colour."""
    bowls = {
        color: layout.add_fixture(f"bowl_{color}", "bowl", xy) for color, xy in BOWLS.items()
    }
    colors = list(BOWLS)
    order = layout.rng.permutation(n)
    goal = set()
    for i in range(n):
        color = colors[int(order[i]) % len(colors)]
        fruit = layout.add_on_table(f"fruit{i}", "fruit", color=PALETTE[color])
        goal.add(Atom("in_bowl", (fruit.name, bowls[color].name)))
    return goal
