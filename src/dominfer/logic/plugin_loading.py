"""Finding and loading plugins: installed packages, files and modules named by the user.

A plugin is a Python module that creates a :class:`~dominfer.logic.registry.Plugin` and registers
through it when it is imported. Three ways load one, in this order:

1. an installed package that declares an entry point in the group ``dominfer.plugins`` (its value
   names the module, ``my_package.dominfer_plugin``), loaded wherever dominfer runs;
2. the environment variable ``DOMINFER_PLUGINS``: files or module names separated by ``:``
   (``;`` on Windows);
3. ``dominfer --plugin PATH|MODULE`` (repeatable), or :func:`load_plugins` in Python.

A plugin file is imported under a module name made from its resolved path, so a process started
later (a worker of a pool) that loads the same file gets the same module, and what the plugin
defines pickles. :func:`load_plugins` also adds what it loaded to ``DOMINFER_PLUGINS`` for such
child processes. Each loaded plugin's predicates are tried on a small scene at once, so that a
classifier that breaks its contract is reported when the plugin loads, not in the middle of a run.
"""

from __future__ import annotations

import hashlib
import importlib
import importlib.metadata
import importlib.util
import os
import sys
import traceback
from collections.abc import Iterable, Sequence
from pathlib import Path

import numpy as np

from dominfer.errors import DominferError, PluginError
from dominfer.logic.registry import BUILTIN, PluginInfo, registry

ENTRY_POINT_GROUP = "dominfer.plugins"
"""The entry-point group installed plugins declare."""
ENV_VAR = "DOMINFER_PLUGINS"
"""The environment variable of plugin files and modules to load, separated by ``os.pathsep``."""

_LOADED: dict[str, tuple[str, ...]] = {}  # spec (resolved) → the plugins it registered
_CHECKED: set[str] = set()


def load_configured_plugins() -> tuple[PluginInfo, ...]:
    """Load the installed plugins (entry points) and those ``DOMINFER_PLUGINS`` names."""
    found = [_entry_point_spec(ep) for ep in _entry_points()]
    found += [s for s in os.environ.get(ENV_VAR, "").split(os.pathsep) if s.strip()]
    return _load_all(found, remember=False)


def load_plugins(specs: Iterable[str | Path]) -> tuple[PluginInfo, ...]:
    """Load the plugins of ``specs`` (files ``*.py`` or importable module names) and remember
    them in ``DOMINFER_PLUGINS`` for child processes; the plugins they registered."""
    registry()  # dominfer's own plugin and the configured ones first
    return _load_all([str(s) for s in specs], remember=True)


def _load_all(specs: Sequence[str], *, remember: bool) -> tuple[PluginInfo, ...]:
    names: list[str] = []
    for spec in specs:
        for name in _load(spec.strip()):
            if name not in names:
                names.append(name)
        if remember:
            _remember(spec.strip())
    reg = registry()
    for name in names:
        check_plugin(name)
    return tuple(reg.plugins[n] for n in names)


def _entry_points() -> list[importlib.metadata.EntryPoint]:
    return sorted(importlib.metadata.entry_points(group=ENTRY_POINT_GROUP), key=lambda e: e.name)


def _entry_point_spec(ep: importlib.metadata.EntryPoint) -> str:
    return ep.value.split(":")[0].strip()


def _remember(spec: str) -> None:
    key = _key(spec)
    current = [s for s in os.environ.get(ENV_VAR, "").split(os.pathsep) if s]
    if _module_of(key)[0] not in (_module_of(s)[0] for s in current):
        os.environ[ENV_VAR] = os.pathsep.join([*current, key])


def _key(spec: str) -> str:
    """A file's resolved path, or a module's name."""
    if _is_file_spec(spec):
        return str(Path(spec).expanduser().resolve())
    return spec


def _is_file_spec(spec: str) -> bool:
    return spec.endswith(".py") or os.sep in spec or "/" in spec or Path(spec).is_dir()


def module_name_of(path: Path) -> str:
    """The module name a plugin file is imported under: the same for the same resolved path."""
    digest = hashlib.sha256(str(path).encode("utf-8")).hexdigest()[:12]
    stem = "".join(c if c.isalnum() else "_" for c in path.stem)
    return f"dominfer_plugin_{stem}_{digest}"


def _load(spec: str) -> tuple[str, ...]:
    """Import the plugin of ``spec``; the names of the plugins it registered."""
    module, path = _module_of(spec)
    if module in _LOADED:
        return _LOADED[module]
    before = set(registry().plugins)
    _import(module, path, spec)
    added = tuple(n for n in registry().plugins if n not in before)
    if not added:
        owner = _registered_by(module)
        if owner is None:
            raise PluginError(
                "it defines no dominfer plugin",
                file=spec,
                hint="create one with plugin = dominfer.plugins.Plugin(NAME, version=...) and "
                "register through it",
            )
        added = owner
    _LOADED[module] = added
    return added


def _module_of(spec: str) -> tuple[str, Path | None]:
    """The module a spec imports, and its file (None for an importable module's name)."""
    if not _is_file_spec(spec):
        return spec, None
    path = Path(spec).expanduser().resolve()
    if path.is_dir() and (path / "__init__.py").is_file():
        path = path / "__init__.py"  # a package's folder
    if not path.is_file():
        raise PluginError(
            f"plugin file {path} does not exist",
            file=path,
            hint="give --plugin the path of a .py file, of a package's folder, or the name "
            "of an installed module",
        )
    return module_name_of(path), path


def _registered_by(module: str) -> tuple[str, ...] | None:
    """The plugins whose registering module is ``module`` (one imported before it was asked)."""
    found = tuple(
        p.name for p in registry().plugins.values() if p.source == module and p.name != BUILTIN
    )
    return found or None


def _import(module: str, path: Path | None, spec: str) -> None:
    if module in sys.modules:
        return
    try:
        if path is None:
            importlib.import_module(module)
            return
        package = [str(path.parent)] if path.name == "__init__.py" else None
        loader_spec = importlib.util.spec_from_file_location(
            module, path, submodule_search_locations=package
        )
        if loader_spec is None or loader_spec.loader is None:
            raise PluginError(f"cannot import {path} as a Python module", file=path)
        loaded = importlib.util.module_from_spec(loader_spec)
        sys.modules[module] = loaded
        try:
            loader_spec.loader.exec_module(loaded)
        except BaseException:
            del sys.modules[module]
            raise
    except DominferError:
        raise
    except ModuleNotFoundError as exc:
        if path is None and exc.name is not None and module.startswith(exc.name):
            raise PluginError(
                f"no module named {module!r}",
                hint="install the plugin's package, or give --plugin the path of its .py file",
            ) from None
        raise _failed(spec, exc) from None
    except Exception as exc:
        raise _failed(spec, exc) from None


def _failed(spec: str, exc: BaseException) -> PluginError:
    """The error of a plugin whose import raised ``exc``: what, and the line it came from."""
    # walk_tb, not extract_tb: libraries set sys.tracebacklimit, which extract_tb obeys
    frames = list(traceback.walk_tb(exc.__traceback__))
    last = frames[-1] if frames else None
    where = f" (line {last[1]} of {last[0].f_code.co_filename})" if last is not None else ""
    return PluginError(
        f"importing it raised {type(exc).__name__}: {exc}{where}",
        file=spec,
        hint="fix the plugin, or leave it out",
    )


# --- checks of a loaded plugin -----------------------------------------------------------------


def check_plugin(name: str) -> None:
    """Try each predicate of plugin ``name`` on a small scene of fitting objects: its classifier
    must return a (T, G) bool array and raise nothing."""
    if name in _CHECKED or name == BUILTIN:
        return
    reg = registry()
    from dominfer.logic.scene import SceneArrays

    for pred, spec in reg.predicates.items():
        if reg.plugin_of("predicate", pred) != name:
            continue
        objects: list[tuple[str, str]] = []
        for k, t in enumerate(spec.predicate.types):
            concrete = _concrete_type(t)
            objects += [(f"probe{k}_{i}", concrete) for i in range(2)]
        n = len(objects)
        rng = np.random.default_rng(0)
        steps = 3
        scene = SceneArrays(
            names=tuple(o for o, _ in objects),
            types=tuple(t for _, t in objects),
            sizes=np.array([reg.object_type(t).model.size for _, t in objects]).reshape(n, 3),
            positions=rng.uniform(0.2, 0.6, (steps, n, 3)),
            quaternions=np.tile([0.0, 0.0, 0.0, 1.0], (steps, n, 1)),
            gripper_position=np.tile([0.4, 0.0, 0.3], (steps, 1)),
            gripper_quaternion=np.tile([1.0, 0.0, 0.0, 0.0], (steps, 1)),
            gripper_width=np.full(steps, 0.08),
            properties={p: np.full((steps, n), 0.5) for p in reg.properties},
        )
        arity = spec.predicate.arity
        rows = [[2 * k + i for k in range(arity)] for i in range(2)] if arity else [[]]
        args = np.array(rows, dtype=np.intp).reshape(len(rows), arity)
        try:
            values = np.asarray(spec.classifier(scene, args, **spec.params))
        except Exception as exc:
            raise PluginError(
                f"the classifier of predicate {pred!r} raised {type(exc).__name__}: {exc} "
                "on a scene of fitting objects",
                plugin=name,
            ) from None
        expected = (scene.num_steps, len(args))
        if values.shape != expected or values.dtype != np.bool_:
            raise PluginError(
                f"the classifier of predicate {pred!r} breaks the classifier contract: it "
                f"returned {values.dtype} {values.shape}, expected bool {expected}",
                plugin=name,
                hint="return a numpy bool array of shape (T, G): one row per time step, one "
                "column per grounding in args",
            )
    _CHECKED.add(name)


def _concrete_type(type_name: str) -> str:
    """A registered object type that is ``type_name`` or descends from it."""
    reg = registry()
    for t in reg.object_types:
        if reg.types.is_subtype(t, type_name):
            return t
    raise PluginError(f"no object type descends from {type_name!r}")


def plugin_name(spec: str | Path) -> tuple[str, ...]:
    """The plugins a loaded ``spec`` registered (empty if it was not loaded)."""
    return _LOADED.get(_module_of(str(spec))[0], ())


# --- which plugins made a file ------------------------------------------------------------------


def plugins_for(task: str | None, types: Iterable[str]) -> tuple[tuple[str, str], ...]:
    """(name, version) of the plugins (not dominfer's own) that registered ``task`` and the
    object ``types``: what a recording of such a problem was made with."""
    reg = registry()
    owners = {reg.plugin_of("type", t) for t in types}
    if task is not None:
        owners.add(reg.plugin_of("task", task))
    return reg.plugin_versions(owners)


def plugins_text(plugins: Iterable[tuple[str, str]]) -> str:
    """``name=version,…``, the form a log's scene records its plugins in."""
    return ",".join(f"{name}={version}" for name, version in sorted(plugins))


def parse_plugins_text(text: str) -> tuple[tuple[str, str], ...]:
    """The (name, version) pairs of :func:`plugins_text`'s form; PluginError if it is not."""
    pairs = []
    for part in (p.strip() for p in text.split(",")):
        if not part:
            continue
        name, sep, version = part.partition("=")
        if not sep or not name or not version:
            raise PluginError(f"{text!r} does not list plugins as name=version,…")
        pairs.append((name, version))
    return tuple(sorted(pairs))


def require_plugins(plugins: Iterable[tuple[str, str]], what: str | Path) -> None:
    """A :class:`PluginError` naming the plugins of ``plugins`` that are not loaded (or are
    loaded at another version), which ``what`` (a file) was made with."""
    reg = registry()
    missing = [f"{n} {v}" for n, v in plugins if n not in reg.plugins]
    other = [
        f"{n} {v} (loaded: {reg.plugins[n].version})"
        for n, v in plugins
        if n in reg.plugins and reg.plugins[n].version != v
    ]
    if missing:
        verb = "is" if len(missing) == 1 else "are"
        raise PluginError(
            f"made with plugin(s) {', '.join(missing)}, which {verb} not loaded",
            file=what,
            hint="load it with --plugin FILE.py|MODULE (or DOMINFER_PLUGINS), or install the "
            "plugin's package",
        )
    if other:
        raise PluginError(
            f"made with plugin version(s) {', '.join(other)}",
            file=what,
            hint="load the version it was made with",
        )
