"""The one registry of everything a task is made of, and :class:`Plugin`, the way into it.

Object types (with the model the simulator builds and the classifiers measure), continuous
properties, predicates (with their vectorized classifiers), action signatures (with the typical
effect by which segmentation names them), the skill that executes each action, and tasks (a
problem sampler and, optionally, a reference domain) are registered through a :class:`Plugin`.
dominfer's own twelve tasks are the built-in plugin ``dominfer`` and go through the same
methods as a user's; :mod:`dominfer.plugins` is the public surface a plugin author imports.

:func:`registry` gives the registry with the built-in plugin registered and the user's plugins
loaded (see :mod:`dominfer.logic.plugin_loading`). Nothing here imports the simulator: a skill is
stored as a function and called by :mod:`dominfer.sim.skills` with the motion primitives.
Registration happens at import time of a plugin module; after that the registry is only read.
"""

from __future__ import annotations

import functools
import importlib
import inspect
import re
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, TypeVar

from dominfer import __version__
from dominfer.errors import LogicError, PluginError, UnknownNameError
from dominfer.logic.action import Action
from dominfer.logic.atoms import Atom, Predicate
from dominfer.logic.classifiers import Classifier, PredicateSpec
from dominfer.logic.effects import ActionEffect, parse_effect
from dominfer.logic.geometry import Vec3
from dominfer.logic.object_models import PALETTE, Color, ObjectModel, Shape
from dominfer.logic.task_catalogue import TaskInfo
from dominfer.logic.terms import ROOT_TYPE, Parameter, Type, TypeHierarchy, check_name

if TYPE_CHECKING:
    from dominfer.logic.domain import Domain
    from dominfer.logic.layout import Layout

BUILTIN = "dominfer"
"""The name of dominfer's own plugin: its twelve tasks and everything they use."""

GENERIC_TYPES = (
    # A support is what a movable can be stacked on: another movable, or the base of a peg.
    Type("support", ROOT_TYPE),
    Type("movable", "support"),
    Type("fixture", ROOT_TYPE),
)
"""The roots every object type descends from: ``movable`` (the robot picks it up; a movable
supports what is stacked on it), ``fixture`` (stays where it is) and ``support``."""

Sampler = Callable[["Layout", int], Iterable[Atom]]
"""``sampler(layout, n_objects) -> goal atoms``: lays a problem's objects out on ``layout``."""
Skill = Callable[..., None]
"""``skill(motion, *objects)``: plans the action with the motion primitives (``dominfer.plugins``);
fails with ``motion.fail(SkillFailure.…, message)``."""

_F = TypeVar("_F", bound=Callable[..., Any])


@dataclass(frozen=True)
class PluginInfo:
    """A registered plugin: its name, version, where it was loaded from, and what it added."""

    name: str
    version: str
    source: str  # the module or file it was loaded from
    description: str = ""

    @property
    def builtin(self) -> bool:
        """True for dominfer's own plugin."""
        return self.name == BUILTIN


@dataclass(frozen=True)
class ObjectType:
    """An object type: its place in the hierarchy, the model the simulator builds, and whether
    it stays where it is (a fixture) or can be moved."""

    name: str
    parent: str
    model: ObjectModel
    fixture: bool
    plugin: str
    description: str = ""


@dataclass(frozen=True)
class TaskEntry:
    """A task: what it is (:class:`TaskInfo`), how its problems are laid out, and its reference
    domain (PDDL text, for scripted demonstrations and dataset labels; None when it has none)."""

    info: TaskInfo
    sampler: Sampler = field(repr=False, compare=False)
    reference_pddl: str | None = field(default=None, repr=False)
    reference_source: str = ""  # where the reference domain was read from, for messages
    plugin: str = BUILTIN
    human_demo: bool = True  # whether a human demonstration of it can be generated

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
        """The most movables the task's fixtures allow."""
        return self.info.max_objects

    def reference_domain(self) -> Domain:
        """The hand-written reference domain: drives the demonstrator, labels datasets, checks
        results in tests; a :class:`PluginError` for a task registered without one."""
        if self.reference_pddl is None:
            raise PluginError(
                f"task {self.name!r} has no reference domain",
                plugin=self.plugin,
                hint="scripted demonstrations and dataset labels need one: register the task "
                "with reference_domain=PDDL_FILE; inference and evaluation of an inferred "
                "domain do not",
            )
        parsed = _parse_domain(self.reference_pddl, self.reference_source)
        # the domain may declare only the types it names: problems hold the others too
        return _with_types(parsed, registry().types)


@functools.lru_cache(maxsize=64)
def _parse_domain(text: str, source: str) -> Domain:
    from dominfer.logic.pddl_io import domain_from_pddl

    return domain_from_pddl(text, source)


@functools.lru_cache(maxsize=64)
def _with_types(domain: Domain, types: TypeHierarchy) -> Domain:
    from dominfer.logic.domain import Domain

    if domain.types == types:
        return domain
    for t in domain.types.types:
        if (
            t.name not in types
            or types.ancestors(t.name)[1:2] != domain.types.ancestors(t.name)[1:2]
        ):
            raise PluginError(
                f"the reference domain of {domain.name!r} declares type {t.name!r} with another "
                "parent than the registered type",
                hint="declare the types as the plugins register them",
            )
    return Domain(domain.name, types, domain.predicates, domain.actions)


@dataclass
class Registry:
    """Everything registered so far, by kind and name; read through :func:`registry`."""

    plugins: dict[str, PluginInfo] = field(default_factory=dict)
    object_types: dict[str, ObjectType] = field(default_factory=dict)
    properties: dict[str, str] = field(default_factory=dict)
    predicates: dict[str, PredicateSpec] = field(default_factory=dict)
    rests_on: list[str] = field(default_factory=list)  # predicates saying a rests on/in b
    actions: dict[str, Action] = field(default_factory=dict)
    effects: dict[str, ActionEffect] = field(default_factory=dict)
    skills: dict[str, Skill] = field(default_factory=dict)
    tasks: dict[str, TaskEntry] = field(default_factory=dict)
    owner: dict[tuple[str, str], str] = field(default_factory=dict)  # (kind, name) → plugin
    generation: int = 0  # bumped by every registration, for caches of derived values
    _hierarchy: tuple[int, TypeHierarchy] | None = None

    # --- derived views --------------------------------------------------------------------------

    @property
    def types(self) -> TypeHierarchy:
        """The type hierarchy: the generic roots and every registered object type."""
        if self._hierarchy is None or self._hierarchy[0] != self.generation:
            hierarchy = TypeHierarchy(
                (*GENERIC_TYPES, *(Type(t.name, t.parent) for t in self.object_types.values()))
            )
            self._hierarchy = (self.generation, hierarchy)
        return self._hierarchy[1]

    def object_type(self, name: str) -> ObjectType:
        """The registered object type ``name``; an unknown name lists the known ones."""
        try:
            return self.object_types[name]
        except KeyError:
            raise UnknownNameError("object type", name, self.object_types) from None

    def task(self, name: str) -> TaskEntry:
        """The registered task ``name``; an unknown name lists the known ones."""
        try:
            return self.tasks[name]
        except KeyError:
            raise UnknownNameError("task", name, self.tasks) from None

    def plugin_of(self, kind: str, name: str) -> str:
        """The plugin that registered ``kind`` ``name`` (``type``, ``predicate``, ``action``…)."""
        return self.owner.get((kind, name), BUILTIN)

    def plugin_versions(self, names: Iterable[str] | None = None) -> tuple[tuple[str, str], ...]:
        """(name, version) of the plugins other than dominfer's own, sorted; of ``names`` only
        when given."""
        wanted = None if names is None else set(names)
        return tuple(
            sorted(
                (p.name, p.version)
                for p in self.plugins.values()
                if not p.builtin and (wanted is None or p.name in wanted)
            )
        )

    def snapshot(self) -> Registry:
        """A copy of what is registered now, for :meth:`restore` (tests that load plugins)."""
        return Registry(
            dict(self.plugins),
            dict(self.object_types),
            dict(self.properties),
            dict(self.predicates),
            list(self.rests_on),
            dict(self.actions),
            dict(self.effects),
            dict(self.skills),
            dict(self.tasks),
            dict(self.owner),
            self.generation,
        )

    def restore(self, saved: Registry) -> None:
        """Put back what :meth:`snapshot` saved (a later generation, so caches recompute)."""
        generation = max(self.generation, saved.generation) + 1
        for name in ("plugins", "object_types", "properties", "predicates", "actions",
                     "effects", "skills", "tasks", "owner"):  # fmt: skip
            setattr(self, name, type(getattr(saved, name))(getattr(saved, name)))
        self.rests_on = list(saved.rests_on)
        self.generation = generation

    # --- registration (through Plugin) ----------------------------------------------------------

    def _free(self, plugin: PluginInfo, kind: str, name: str, known: Mapping[str, object]) -> None:
        """A PluginError unless ``name`` is free among the ``kind`` registrations ``known``."""
        if name in known:
            first = self.plugin_of(kind, name)
            raise PluginError(
                f"{kind} {name!r} is registered twice: by plugin {first!r} and by {plugin.name!r}",
                plugin=plugin.name,
                hint=f"rename the {kind} in one of them",
            )

    def _claim(self, plugin: PluginInfo, kind: str, name: str, known: Mapping[str, object]) -> None:
        """Record that ``plugin`` registers ``kind`` ``name`` (checked free)."""
        self._free(plugin, kind, name, known)
        self.owner[(kind, name)] = plugin.name
        self.generation += 1

    def _check_type(self, plugin: PluginInfo, type_name: str, where: str) -> None:
        if type_name not in self.types:
            raise PluginError(
                f"{where} names type {type_name!r}, which does not exist "
                f"(known: {', '.join(sorted(self.types.names))})",
                plugin=plugin.name,
                hint="register the type first, or use one of the known types",
            )


_REGISTRY = Registry()
_BUILTINS_LOADED = False
_PLUGINS_LOADED = False


def registry() -> Registry:
    """The registry, with dominfer's own plugin registered and the user's plugins loaded."""
    global _PLUGINS_LOADED
    _builtins()
    if not _PLUGINS_LOADED:
        _PLUGINS_LOADED = True
        from dominfer.logic.plugin_loading import load_configured_plugins

        load_configured_plugins()
    return _REGISTRY


def _builtins() -> Registry:
    """The registry with dominfer's own plugin registered (its modules register as they are
    imported, and read the registry while they do)."""
    global _BUILTINS_LOADED
    if not _BUILTINS_LOADED:
        _BUILTINS_LOADED = True
        for module in _BUILTIN_MODULES:
            importlib.import_module(module)
    return _REGISTRY


_BUILTIN_MODULES = (
    "dominfer.logic.builtin_types",
    "dominfer.logic.classifiers_geometric",
    "dominfer.logic.classifiers_physical",
    "dominfer.logic.builtin_actions",
    "dominfer.logic.builtin_tasks",
)
"""The modules of dominfer's own plugin, imported by :func:`registry` (its skills are in
:mod:`dominfer.sim.skills`, imported with the simulator)."""


# --- the plugin API -----------------------------------------------------------------------------

_VERSION = re.compile(r"^[0-9A-Za-z][0-9A-Za-z.+_-]*$")
_SHAPES = {s.value: s for s in Shape}


class Plugin:
    """A named, versioned set of registrations: object types, properties, predicates, actions,
    skills and tasks. Create one per plugin module and register through its methods::

        plugin = Plugin("fruit", version="1.0.0")
        plugin.object_type("bowl", parent="fixture", size=(0.2, 0.2, 0.06), shape="tray")

        @plugin.predicate("in_bowl", parameters=[("o", "movable")], margin=0.01)
        def in_bowl(scene, args, *, margin): ...

    A second :class:`Plugin` of the same name is the same plugin (a module imported twice);
    a name registered twice, by this plugin or another, is a :class:`PluginError`.
    """

    def __init__(self, name: str, version: str = "0", *, description: str = "") -> None:
        try:
            check_name(name, "plugin")
        except LogicError as exc:
            raise PluginError(str(exc), plugin=name) from None
        if not _VERSION.match(version):
            raise PluginError(f"version {version!r} is not a version string", plugin=name)
        known = _REGISTRY.plugins.get(name)
        if known is not None and known.version != version:
            raise PluginError(
                f"plugin {name!r} is loaded twice, as version {known.version} "
                f"({known.source}) and as {version}",
                plugin=name,
                hint="load one copy of the plugin",
            )
        frame = inspect.stack()[1]
        source = str(frame.frame.f_globals.get("__name__") or frame.filename)
        self.info = known or PluginInfo(name, version, source, description)
        _REGISTRY.plugins.setdefault(name, self.info)

    @property
    def _registry(self) -> Registry:
        return _builtins()

    @property
    def name(self) -> str:
        """The plugin's name."""
        return self.info.name

    # --- object types and properties ----------------------------------------------------------

    def object_type(
        self,
        name: str,
        parent: str,
        *,
        size: Vec3,
        shape: str = "box",
        color: Color | str = "grey",
        mass: float | None = None,
        fixture: bool | None = None,
        mesh: str | Path | None = None,
        description: str = "",
    ) -> ObjectType:
        """Register object type ``name`` under ``parent`` (``movable``, ``fixture``, ``support``
        or a registered type). ``size`` is the full box (x, y, z) in metres that the classifiers
        see; ``shape`` how the simulator builds it (box, cylinder, tray, peg, or mesh with
        ``mesh`` a mesh file in the object's frame, metres); ``fixture`` whether it stays put
        (default: whether it descends from ``fixture``); ``mass`` in kg (default 0.1 for a
        movable, 0 for a fixture)."""
        reg = self._registry
        reg._free(self.info, "type", name, reg.object_types)
        try:
            check_name(name, "type")
        except LogicError as exc:
            raise PluginError(str(exc), plugin=self.name) from None
        reg._check_type(self.info, parent, f"type {name!r}")
        static = reg.types.is_subtype(parent, "fixture") if fixture is None else fixture
        built = _shape(self.name, name, shape, mesh)
        model = ObjectModel(
            name,
            _size(self.name, name, size),
            built,
            _color(self.name, name, color),
            (0.0 if static else 0.1) if mass is None else float(mass),
            None if mesh is None else str(Path(mesh).resolve()),
        )
        if static and model.mass != 0.0:
            raise PluginError(f"fixture type {name!r} has mass {mass}: fixtures have none",
                              plugin=self.name)  # fmt: skip
        reg._claim(self.info, "type", name, reg.object_types)
        entry = ObjectType(name, parent, model, static, self.name, description)
        reg.object_types[name] = entry
        return entry

    def property(self, name: str, unit: str) -> None:
        """Register a continuous object property (``/properties`` in logs) and its unit."""
        try:
            check_name(name, "property")
        except LogicError as exc:
            raise PluginError(str(exc), plugin=self.name) from None
        self._registry._claim(self.info, "property", name, self._registry.properties)
        self._registry.properties[name] = unit

    # --- predicates ----------------------------------------------------------------------------

    def predicate(
        self,
        name: str,
        *,
        parameters: Sequence[tuple[str, str]],
        rests_on: bool = False,
        description: str | None = None,
        **params: float,
    ) -> Callable[[_F], _F]:
        """Register the decorated function as the classifier of predicate ``name``.

        The classifier is ``fn(scene, args, **params) -> (T, G) bool`` (see
        :mod:`dominfer.logic.classifiers`): ``scene`` a :class:`SceneArrays` of T steps and N
        objects, ``args`` the (G, arity) object indices of the groundings, ``params`` its
        keyword-only tolerances with their default values given here. ``parameters`` are the
        predicate's typed parameters ``(name, type)``; ``rests_on`` marks a predicate saying its
        first argument rests on or in something (segmentation reads rests from them). The
        description is ``description`` or the first line of the function's docstring.
        """

        def decorate(fn: _F) -> _F:
            self.add_predicate(
                name,
                fn,
                parameters=parameters,
                rests_on=rests_on,
                description=description,
                **params,
            )
            return fn

        return decorate

    def add_predicate(
        self,
        name: str,
        classifier: Classifier,
        *,
        parameters: Sequence[tuple[str, str]],
        rests_on: bool = False,
        description: str | None = None,
        **params: float,
    ) -> PredicateSpec:
        """:meth:`predicate` without the decorator; the registered spec."""
        reg = self._registry
        reg._free(self.info, "predicate", name, reg.predicates)
        where = f"predicate {name!r}"
        try:
            predicate = Predicate(name, tuple(Parameter(p, t) for p, t in parameters))
        except LogicError as exc:
            raise PluginError(str(exc), plugin=self.name) from None
        for t in predicate.types:
            reg._check_type(self.info, t, where)
        if not callable(classifier):
            raise PluginError(f"the classifier of {where} is not a function", plugin=self.name)
        keywords = sorted(
            p.name
            for p in inspect.signature(classifier).parameters.values()
            if p.kind is inspect.Parameter.KEYWORD_ONLY
        )
        if keywords != sorted(params):
            raise PluginError(
                f"classifier {classifier.__qualname__} of {where} takes keyword parameters "
                f"{keywords}, but is registered with {sorted(params)}",
                plugin=self.name,
                hint="give every keyword-only parameter a default value in the registration",
            )
        text = description or (inspect.getdoc(classifier) or "").splitlines()[:1]
        if not text:
            raise PluginError(
                f"{where} has no description",
                plugin=self.name,
                hint="give the classifier a docstring or pass description=",
            )
        try:
            spec = PredicateSpec(
                predicate, classifier, params, text if isinstance(text, str) else text[0]
            )
        except LogicError as exc:
            raise PluginError(str(exc), plugin=self.name) from None
        reg._claim(self.info, "predicate", name, reg.predicates)
        reg.predicates[name] = spec
        if rests_on:
            if predicate.arity < 1 or not reg.types.is_subtype(predicate.types[0], "movable"):
                raise PluginError(
                    f"{where} is marked rests_on, so its first argument must be a movable",
                    plugin=self.name,
                )
            reg.rests_on.append(name)
        return spec

    # --- actions and skills ---------------------------------------------------------------------

    def action(
        self,
        name: str,
        parameters: Sequence[tuple[str, str]] = (),
        *,
        effect: Sequence[str] = (),
        event: str = "holding",
        requires: Sequence[str] = (),
        description: str = "",
    ) -> Action:
        """Register the signature of action ``name``, its typed parameters ``(name, type)``.

        Its preconditions and effects are learned, never given. ``effect`` is the action's
        *typical* effect, by which segmentation names an unlabelled demonstration's steps:
        changes written ``+in_bowl(o)!`` (appears) or ``-holding(o)!`` (disappears), ``a|b`` for
        alternatives, a trailing ``!`` for a key change that must be seen; ``event`` the
        predicate whose switch marks the moment it happens, ``requires`` atoms that hold before
        it. Without ``effect`` segmentation never names it (labelled demos still can).
        """
        reg = self._registry
        reg._free(self.info, "action", name, reg.actions)
        try:
            action = Action(name, tuple(Parameter(p, t) for p, t in parameters))
        except LogicError as exc:
            raise PluginError(str(exc), plugin=self.name) from None
        for param in action.parameters:
            reg._check_type(self.info, param.type, f"action {name!r}")
        typical = None
        if effect:
            try:
                typical = parse_effect(
                    name,
                    tuple(p.name for p in action.parameters),
                    effect,
                    event=event,
                    requires=requires,
                    description=description,
                )
            except LogicError as exc:
                raise PluginError(str(exc), plugin=self.name) from None
        reg._claim(self.info, "action", name, reg.actions)
        reg.actions[name] = action
        if typical is not None:
            reg.effects[name] = typical
        return action

    def skill(self, action: str) -> Callable[[_F], _F]:
        """Register the decorated function as the skill that executes ``action`` in the
        simulator: ``fn(motion, *objects)``, composed from the motion primitives of
        ``motion`` (:class:`dominfer.plugins.Motion`), failing with
        ``motion.fail(SkillFailure.…, message)``."""

        def decorate(fn: _F) -> _F:
            reg = self._registry
            if action not in reg.actions:
                raise PluginError(
                    f"a skill for action {action!r}, which is not registered",
                    plugin=self.name,
                    hint="register the action's signature first (plugin.action)",
                )
            arity = len(reg.actions[action].parameters)
            try:
                inspect.signature(fn).bind(None, *range(arity))
            except TypeError:
                raise PluginError(
                    f"skill {fn.__qualname__} of action {action!r} cannot take the motion and "
                    f"{arity} object(s)",
                    plugin=self.name,
                ) from None
            reg._claim(self.info, "skill", action, reg.skills)
            reg.skills[action] = fn
            return fn

        return decorate

    # --- tasks ----------------------------------------------------------------------------------

    def task(
        self,
        name: str,
        *,
        description: str,
        min_objects: int = 2,
        max_objects: int = 9,
        composed: bool = False,
        reference_domain: str | Path | None = None,
        human_demo: bool = True,
    ) -> Callable[[_F], _F]:
        """Register the decorated function as the problem sampler of task ``name``:
        ``fn(layout, n_objects) -> goal atoms``, placing ``n_objects`` movable objects (and any
        fixtures) with :class:`dominfer.plugins.Layout`'s methods. ``reference_domain`` (a PDDL
        file, or PDDL text) is the hand-written domain that scripted demonstrations and dataset
        labels use; inference never reads it. ``composed`` tasks are left out of training."""

        def decorate(fn: _F) -> _F:
            self.add_task(
                TaskInfo(name, description, composed, min_objects, max_objects),
                fn,
                reference_domain,
                human_demo=human_demo,
            )
            return fn

        return decorate

    def add_task(
        self,
        info: TaskInfo,
        sampler: Sampler,
        reference_domain: str | Path | None = None,
        *,
        human_demo: bool = True,
    ) -> TaskEntry:
        """:meth:`task` without the decorator; the registered entry."""
        reg = self._registry
        reg._free(self.info, "task", info.name, reg.tasks)
        pddl, source = None, ""
        if isinstance(reference_domain, Path) or (
            isinstance(reference_domain, str) and "(" not in reference_domain
        ):
            path = Path(reference_domain)
            try:
                pddl, source = path.read_text(encoding="utf-8"), str(path)
            except OSError as exc:
                raise PluginError(
                    f"task {info.name!r}: cannot read its reference domain {path} ({exc})",
                    plugin=self.name,
                ) from None
        elif reference_domain is not None:
            pddl, source = reference_domain, f"plugin {self.name}: task {info.name}"
        reg._claim(self.info, "task", info.name, reg.tasks)
        entry = TaskEntry(info, sampler, pddl, source, self.name, human_demo)
        reg.tasks[info.name] = entry
        return entry


DOMINFER = Plugin(BUILTIN, __version__, description="dominfer's own twelve tasks")
"""dominfer's own plugin: every built-in type, predicate, action, skill and task is its."""


def _size(plugin: str, name: str, size: Sequence[float]) -> Vec3:
    try:
        x, y, z = (float(v) for v in size)
    except (TypeError, ValueError):
        raise PluginError(f"type {name!r}: size {size!r} is not (x, y, z)", plugin=plugin) from None
    if not all(0.0 < v < 5.0 for v in (x, y, z)):
        raise PluginError(
            f"type {name!r}: size {size!r} must be positive metres (less than 5)", plugin=plugin
        )
    return (x, y, z)


def _shape(plugin: str, name: str, shape: str, mesh: str | Path | None) -> Shape:
    if shape not in _SHAPES:
        raise PluginError(
            f"type {name!r}: unknown shape {shape!r} (known: {', '.join(_SHAPES)})", plugin=plugin
        )
    built = _SHAPES[shape]
    if (built is Shape.MESH) != (mesh is not None):
        raise PluginError(
            f"type {name!r}: a mesh file goes with shape 'mesh', and only with it", plugin=plugin
        )
    if mesh is not None and not Path(mesh).is_file():
        raise PluginError(f"type {name!r}: mesh file {mesh} does not exist", plugin=plugin)
    return built


def _color(plugin: str, name: str, color: Color | str) -> Color:
    if isinstance(color, str):
        if color == "grey":
            return (0.6, 0.6, 0.6, 1.0)
        try:
            return PALETTE[color]
        except KeyError:
            raise PluginError(
                f"type {name!r}: unknown colour {color!r} (known: grey, {', '.join(PALETTE)})",
                plugin=plugin,
            ) from None
    try:
        r, g, b, a = (float(c) for c in color)
    except (TypeError, ValueError):
        raise PluginError(f"type {name!r}: colour {color!r} is not RGBA", plugin=plugin) from None
    if not all(0.0 <= c <= 1.0 for c in (r, g, b, a)):
        raise PluginError(f"type {name!r}: colour {color!r} must lie in 0..1", plugin=plugin)
    return (r, g, b, a)


__all__ = [
    "BUILTIN",
    "DOMINFER",
    "GENERIC_TYPES",
    "ObjectType",
    "Plugin",
    "PluginInfo",
    "Registry",
    "Sampler",
    "Skill",
    "TaskEntry",
    "registry",
]
