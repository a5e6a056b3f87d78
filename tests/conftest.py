"""Factories shared by the whole suite."""

from __future__ import annotations

import os
from collections.abc import Iterator
from pathlib import Path

import pytest

from dominfer.logic import (
    Action,
    Atom,
    Domain,
    LiftedAtom,
    Object,
    Parameter,
    Predicate,
    Problem,
    Type,
)


def lifted(text: str) -> LiftedAtom:
    """``on ?x ?y`` → LiftedAtom("on", ("x", "y"))."""
    name, *args = text.split()
    return LiftedAtom(name, tuple(a.lstrip("?") for a in args))


def gripper_domain() -> Domain:
    """A small typed domain with negative preconditions: a robot moving balls between rooms."""
    types = [Type("room"), Type("ball"), Type("heavy_ball", "ball")]
    preds = [
        Predicate("at_robot", (Parameter("r", "room"),)),
        Predicate("at", (Parameter("b", "ball"), Parameter("r", "room"))),
        Predicate("carrying", (Parameter("b", "ball"),)),
        Predicate("free"),
        Predicate("connected", (Parameter("r1", "room"), Parameter("r2", "room"))),
    ]
    acts = [
        Action(
            "move",
            (Parameter("from", "room"), Parameter("to", "room")),
            {lifted("at_robot ?from"), lifted("connected ?from ?to")},
            {lifted("at_robot ?to")},
            {lifted("at_robot ?to")},
            {lifted("at_robot ?from")},
        ),
        Action(
            "pick",
            (Parameter("b", "ball"), Parameter("r", "room")),
            {lifted("at ?b ?r"), lifted("at_robot ?r"), lifted("free")},
            set(),
            {lifted("carrying ?b")},
            {lifted("at ?b ?r"), lifted("free")},
        ),
        Action(
            "drop",
            (Parameter("b", "ball"), Parameter("r", "room")),
            {lifted("carrying ?b"), lifted("at_robot ?r")},
            {lifted("free")},
            {lifted("at ?b ?r"), lifted("free")},
            {lifted("carrying ?b")},
        ),
    ]
    return Domain("gripper", types, preds, acts)


def gripper_problem(n_balls: int = 2) -> Problem:
    """All balls start in room a and must end in room b."""
    balls = [Object(f"ball{i}", "heavy_ball" if i % 2 else "ball") for i in range(n_balls)]
    rooms = [Object("a", "room"), Object("b", "room")]
    init = {
        Atom("at_robot", ("a",)),
        Atom("free"),
        Atom("connected", ("a", "b")),
        Atom("connected", ("b", "a")),
    } | {Atom("at", (b.name, "a")) for b in balls}
    goal = {Atom("at", (b.name, "b")) for b in balls}
    return Problem(f"gripper-{n_balls}", "gripper", [*balls, *rooms], init, goal)


@pytest.fixture
def domain() -> Domain:
    return gripper_domain()


@pytest.fixture
def problem() -> Problem:
    return gripper_problem()


@pytest.fixture(autouse=True, scope="session")
def _no_home_writes(tmp_path_factory: pytest.TempPathFactory) -> Iterator[None]:
    """Point XDG folders at a temporary directory so no tool writes into the home folder."""
    base: Path = tmp_path_factory.mktemp("xdg")
    old = {k: os.environ.get(k) for k in ("XDG_CONFIG_HOME", "XDG_DATA_HOME", "XDG_CACHE_HOME")}
    for key in old:
        os.environ[key] = str(base / key.lower())
    yield
    for key, value in old.items():
        if value is None:
            os.environ.pop(key, None)
        else:
            os.environ[key] = value


EXAMPLE_PLUGIN = Path(__file__).resolve().parents[1] / "examples" / "fruit_bowl" / "fruit_bowl"
"""The example plugin's package folder (``examples/fruit_bowl``), for ``--plugin``."""


@pytest.fixture
def isolated_registry(monkeypatch: pytest.MonkeyPatch) -> Iterator[None]:
    """What a test registers or loads (plugins, their modules, DOMINFER_PLUGINS) is undone after
    it, so that no other test sees its types, predicates, actions, skills or tasks."""
    import sys

    from dominfer.logic import plugin_loading
    from dominfer.logic.registry import registry

    reg = registry()
    saved = reg.snapshot()
    loaded, checked = dict(plugin_loading._LOADED), set(plugin_loading._CHECKED)
    modules = set(sys.modules)
    monkeypatch.setenv(plugin_loading.ENV_VAR, os.environ.get(plugin_loading.ENV_VAR, ""))
    yield
    reg.restore(saved)
    plugin_loading._LOADED.clear()
    plugin_loading._LOADED.update(loaded)
    plugin_loading._CHECKED.clear()
    plugin_loading._CHECKED.update(checked)
    for name in set(sys.modules) - modules:
        if name.startswith(("dominfer_plugin_", "fruit_bowl", "bad_plugin")):
            del sys.modules[name]
