"""The plugin API: a user's own object types, predicates, actions, skills and tasks.

dominfer's own twelve tasks are registered through exactly this API (the built-in plugin
``dominfer``); a plugin is a Python module that does the same for a task of its own::

    from dominfer.plugins import Atom, Layout, Motion, Plugin, SceneArrays, inside

    plugin = Plugin("fruit", version="1.0.0")
    plugin.object_type("apple", "movable", size=(0.05, 0.05, 0.05), shape="cylinder", color="red")
    plugin.object_type("bowl", "fixture", size=(0.18, 0.18, 0.06), shape="tray", color="blue")

    @plugin.predicate("in_bowl", parameters=[("o", "movable"), ("b", "bowl")], rests_on=True,
                      z_tol=0.015, xy_margin=0.0)
    def in_bowl(scene: SceneArrays, args, *, z_tol: float, xy_margin: float):
        \"\"\"o's centre is inside bowl b.\"\"\"
        return inside(scene, args[:, 0], args[:, 1], z_tol, xy_margin)

    plugin.action("put_in_bowl", [("o", "movable"), ("b", "bowl")],
                  effect=["-holding(o)!", "+hand_empty()", "+in_bowl(o,b)!"])

    @plugin.skill("put_in_bowl")
    def put_in_bowl(m: Motion, o: str, b: str) -> None:
        m.place_in(o, b, kind="bowl")

    @plugin.task("fruit_in_bowl", description="Put every apple in the bowl.", max_objects=6,
                 reference_domain="fruit.pddl")
    def sample(layout: Layout, n: int):
        bowl = layout.add_fixture("bowl", "bowl", (0.45, 0.25))
        apples = [layout.add_on_table(f"apple{i}", "apple") for i in range(n)]
        return {Atom("in_bowl", (a.name, bowl.name)) for a in apples}

What each part is:

- **object types** (:meth:`Plugin.object_type`): a name under a parent (``movable``, ``fixture``,
  ``support`` or a registered type), the box the classifiers measure, how the simulator builds it
  (box, cylinder, tray, peg or a mesh file), its colour and mass, fixture or movable;
  **properties** (:meth:`Plugin.property`): continuous values an object carries (``/properties``);
- **predicates** (:meth:`Plugin.predicate`): a vectorized classifier
  ``fn(scene, args, **tolerances) -> (T, G) bool`` over :class:`SceneArrays` (T steps, N objects;
  ``args`` the (G, arity) indices of the groundings), the same contract the built-in ones meet;
  :func:`rests_on`, :func:`inside` and friends are the built-in ones' geometry. A plugin's
  classifiers are tried on a small scene when it loads;
- **actions** (:meth:`Plugin.action`): a typed signature (its preconditions and effects are
  learned) and the typical effect by which segmentation recognises it in an unlabelled demo;
- **skills** (:meth:`Plugin.skill`): ``fn(motion, *objects)`` composed from the motion
  primitives of :class:`Motion` (``pick``, ``place_in``, ``place_on``, ``process``, ``move_to``…),
  failing with ``motion.fail(SkillFailure.…, message)``;
- **tasks** (:meth:`Plugin.task`): a problem sampler over a :class:`Layout` (returns the goal
  atoms; a crowded table raises :class:`LayoutError` and the problem is drawn again) and,
  optionally, a reference domain (PDDL) for scripted demonstrations and dataset labels.

Loading: ``dominfer --plugin FILE.py|MODULE …`` (repeatable, on every command), the environment
variable ``DOMINFER_PLUGINS`` (separated by ``os.pathsep``), an installed package's entry point in
the group ``dominfer.plugins``, or :func:`load_plugins` in Python. The vocabulary's fingerprint
covers the plugins, and every file dominfer writes records the plugins that made it.
"""

from __future__ import annotations

from dominfer.errors import PluginError
from dominfer.logic.atoms import Atom
from dominfer.logic.classifiers import BoolArray
from dominfer.logic.classifiers_geometric import inside, inside_any, rests_on, rests_on_any
from dominfer.logic.geometry import FloatArray
from dominfer.logic.layout import Layout, LayoutError, grid_offsets
from dominfer.logic.object_models import COLOR_NAMES, PALETTE
from dominfer.logic.plugin_loading import ENTRY_POINT_GROUP, ENV_VAR, load_plugins
from dominfer.logic.registry import GENERIC_TYPES, ObjectType, Plugin, PluginInfo, registry
from dominfer.logic.scene import IndexArray, SceneArrays
from dominfer.logic.skill_api import Motion, SkillFailure
from dominfer.logic.task_problem import ObjectSpec

__all__ = [
    "COLOR_NAMES",
    "ENTRY_POINT_GROUP",
    "ENV_VAR",
    "GENERIC_TYPES",
    "PALETTE",
    "Atom",
    "BoolArray",
    "FloatArray",
    "IndexArray",
    "Layout",
    "LayoutError",
    "Motion",
    "ObjectSpec",
    "ObjectType",
    "Plugin",
    "PluginError",
    "PluginInfo",
    "SceneArrays",
    "SkillFailure",
    "grid_offsets",
    "inside",
    "inside_any",
    "load_plugins",
    "registry",
    "rests_on",
    "rests_on_any",
]
