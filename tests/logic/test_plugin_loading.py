"""Loading plugins: files, package folders, modules, entry points, DOMINFER_PLUGINS, and the
errors of a broken plugin, each naming what is wrong and where."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from dominfer.errors import PluginError
from dominfer.logic.plugin_loading import (
    ENV_VAR,
    load_plugins,
    module_name_of,
    parse_plugins_text,
    plugins_text,
    require_plugins,
)
from dominfer.logic.registry import registry
from dominfer.logic.vocabulary import Vocabulary
from tests.conftest import EXAMPLE_PLUGIN

pytestmark = pytest.mark.usefixtures("isolated_registry")


def _plugin(folder: Path, name: str, body: str) -> Path:
    path = folder / f"{name}.py"
    header = "import numpy as np\nfrom dominfer.plugins import Plugin\n"
    path.write_text(header + textwrap.dedent(body), encoding="utf-8")
    return path


def test_the_example_plugin_loads_from_its_folder_and_is_in_the_vocabulary() -> None:
    (info,) = load_plugins([EXAMPLE_PLUGIN])
    assert (info.name, info.version) == ("fruit_bowl", "1.0.0")
    vocab = Vocabulary.default()
    assert {"in_bowl"} <= set(vocab.predicate_names) and "put_in_bowl" in vocab.action_names
    assert vocab.types.is_subtype("fruit", "movable") and vocab.plugins() == (
        ("fruit_bowl", "1.0.0"),
    )
    assert registry().task("fruit_bowl").reference_domain().name == "fruit_bowl"
    # the same folder again, or its __init__.py, is the same plugin: nothing more is loaded
    assert load_plugins([EXAMPLE_PLUGIN / "__init__.py"]) == (info,)
    assert os.environ[ENV_VAR].split(os.pathsep) == [str(EXAMPLE_PLUGIN)]


def test_a_classifier_with_the_wrong_output_shape_is_refused_when_it_loads(tmp_path: Path) -> None:
    path = _plugin(
        tmp_path,
        "bad_shape",
        '''
        p = Plugin("zz_shape", version="1")

        @p.predicate("zz_flat", parameters=[("a", "movable")], tol=0.1)
        def zz_flat(scene, args, *, tol):
            """Returns one value per grounding, not per step and grounding."""
            return np.zeros(len(args), dtype=bool)
    ''',
    )
    with pytest.raises(
        PluginError,
        match=r"plugin 'zz_shape': the classifier of predicate "
        r"'zz_flat' breaks the classifier contract: it returned bool \(2,\), "
        r"expected bool \(3, 2\); return a numpy bool array of shape \(T, G\)",
    ):
        load_plugins([path])  # fmt: skip


def test_a_classifier_that_raises_is_refused_when_it_loads(tmp_path: Path) -> None:
    path = _plugin(
        tmp_path,
        "bad_raise",
        '''
        p = Plugin("zz_raise", version="1")

        @p.predicate("zz_boom", parameters=[("a", "movable")], tol=0.1)
        def zz_boom(scene, args, *, tol):
            """Reads a property nobody registered."""
            return scene.property("mood") > tol
    ''',
    )
    with pytest.raises(PluginError, match=r"classifier of predicate 'zz_boom' raised .*mood"):
        load_plugins([path])


def test_a_plugin_that_raises_on_import_names_the_file_and_line(tmp_path: Path) -> None:
    path = _plugin(
        tmp_path,
        "bad_import",
        """
        p = Plugin("zz_import", version="1")
        sizes = {"cup": (0.1, 0.1, 0.1)}
        p.object_type("cup", "movable", size=sizes["mug"])
    """,
    )
    with pytest.raises(PluginError, match=rf"{path}: importing it raised KeyError: 'mug' "
                       rf"\(line 6 of {path}\); fix the plugin"):  # fmt: skip
        load_plugins([path])
    assert "cup" not in registry().object_types


def test_a_missing_file_a_missing_module_and_a_module_without_a_plugin(tmp_path: Path) -> None:
    with pytest.raises(PluginError, match=r"plugin file .*nope.py does not exist"):
        load_plugins([tmp_path / "nope.py"])
    with pytest.raises(PluginError, match="no module named 'zz_not_installed'; install the"):
        load_plugins(["zz_not_installed"])
    empty = tmp_path / "empty.py"
    empty.write_text("X = 1\n", encoding="utf-8")
    with pytest.raises(PluginError, match="defines no dominfer plugin"):
        load_plugins([empty])


def test_a_plugin_file_has_one_module_name_across_processes(tmp_path: Path) -> None:
    path = (tmp_path / "p.py").resolve()
    assert module_name_of(path) == module_name_of(Path(str(path)))
    assert module_name_of(path) != module_name_of(tmp_path / "q.py")


def test_plugins_text_round_trip_and_a_reader_names_what_is_missing(tmp_path: Path) -> None:
    pairs = (("fruit_bowl", "1.0.0"), ("zz_other", "2"))
    assert parse_plugins_text(plugins_text(pairs)) == pairs
    with pytest.raises(PluginError, match="does not list plugins"):
        parse_plugins_text("fruit_bowl")
    with pytest.raises(PluginError, match=r"x.mcap: made with plugin\(s\) fruit_bowl 1.0.0, "
                       r"zz_other 2, which are not loaded; load it with --plugin"):  # fmt: skip
        require_plugins(pairs, "x.mcap")
    load_plugins([EXAMPLE_PLUGIN])
    require_plugins(pairs[:1], "x.mcap")
    with pytest.raises(PluginError, match=r"fruit_bowl 0.9 \(loaded: 1.0.0\)"):
        require_plugins((("fruit_bowl", "0.9"),), "x.mcap")


def _has_the_example_task(_: int) -> bool:
    from dominfer.logic.tasks import TASKS

    return "fruit_bowl" in TASKS


def test_spawned_workers_of_the_executor_load_the_plugins_of_their_parent() -> None:
    from dominfer.executor import ExecutorConfig, parallel_map

    load_plugins([EXAMPLE_PLUGIN])
    assert list(parallel_map(_has_the_example_task, [0, 1], ExecutorConfig("local", 2))) == [
        True,
        True,
    ]


def test_the_environment_variable_loads_plugins_in_a_new_process() -> None:
    code = "from dominfer.logic.tasks import TASKS; print('fruit_bowl' in TASKS)"
    env = {**os.environ, ENV_VAR: str(EXAMPLE_PLUGIN)}
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True)
    assert out.stdout.split() == ["True"], out.stderr
    env[ENV_VAR] = ""
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True)
    assert out.stdout.split() == ["False"], out.stderr


@pytest.mark.slow
def test_the_example_installed_as_a_package_is_loaded_by_its_entry_point(tmp_path: Path) -> None:
    source, target = tmp_path / "source", tmp_path / "site"
    # a copy: pip builds in the source folder (build/, *.egg-info), never in the checkout
    shutil.copytree(EXAMPLE_PLUGIN.parent, source, ignore=shutil.ignore_patterns("__pycache__"))
    subprocess.run(
        [sys.executable, "-m", "pip", "install", "--quiet", "--no-deps", "--no-build-isolation",
         "--disable-pip-version-check", "--no-index", "--target", str(target),
         str(source)],
        check=True, capture_output=True,
    )  # fmt: skip
    assert (target / "fruit_bowl" / "fruit_bowl.pddl").is_file()
    code = (
        "from dominfer.logic.registry import registry; r = registry(); "
        "print(r.plugins['fruit_bowl'].source, r.task('fruit_bowl').reference_domain().name)"
    )
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(target), *sys.path]), ENV_VAR: ""}
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True)
    assert out.stdout.split() == ["fruit_bowl", "fruit_bowl"], out.stderr
