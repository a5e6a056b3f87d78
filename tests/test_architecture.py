"""The import contract of DESIGN.md: a package imports only packages in rows before its own.

Every import of a dominfer module in ``src/`` counts, also those inside functions (a lazy import
still ties the packages together). The checker is tested on the cycle the code once had: the
demonstrator lived in ``sim`` and imported ``planning``, whose TAMP loop imported ``sim``.

Some rows import fewer packages than the rows before theirs: DESIGN.md's table names what they
may import (:data:`ONLY`). ``models`` learn from datasets and never run anything in the world, so
they import ``datasets`` and ``logic`` (and the rows those stand on that hold no simulator), not
``sim``, ``planning`` or ``rollout``: the closed-loop runs of a policy once lived in ``models.bc``.
"""

from __future__ import annotations

import ast
import subprocess
import sys
from collections.abc import Iterable, Mapping
from pathlib import Path

SRC = Path(__file__).resolve().parents[1] / "src" / "dominfer"

# DESIGN.md's table, lowest layer first; the shared base (the version, the exception tree, the
# atomic file helpers, the executor of parallel sweeps) sits under every row.
ROWS: tuple[tuple[str, ...], ...] = (
    ("logic",),
    ("plugins",),
    ("log_format", "log_writer"),
    ("ingest",),
    ("sim",),
    ("planning",),
    ("rollout",),
    ("datasets",),
    ("models",),
    ("inference",),
    ("viz",),
    ("eval",),
    ("cli",),
)
BASE = frozenset({"", "errors", "atomic", "executor", "json_record"})
RANK = {package: row for row, packages in enumerate(ROWS) for package in packages}
# Third-party modules a package may not import: real logs ingest on a machine without the
# simulator or a model loaded.
FORBIDDEN_THIRD_PARTY: dict[str, frozenset[str]] = {
    "ingest": frozenset({"pybullet", "pybullet_data", "ompl", "torch", "torch_geometric"}),
}
# Packages a row must not import although they sit in rows before it.
NEVER: dict[str, frozenset[str]] = {
    "models": frozenset({"sim", "planning", "rollout"}),
}


def package_of(module: str) -> str:
    """``dominfer.sim.world`` → ``sim``; ``dominfer`` → ``""``."""
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else ""


def all_imports_of(path: Path, module: str) -> set[str]:
    """Every module that file ``path`` (module ``module``) imports, anywhere in it."""
    found = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            found |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            if node.level:  # relative: resolve against the importing module's package
                base = module.split(".")[: -node.level]
                found.add(".".join([*base, node.module] if node.module else base))
            else:
                found.add(node.module or "")
    return found


def imports_of(path: Path, module: str) -> set[str]:
    """The dominfer modules that file ``path`` (module ``module``) imports, anywhere in it."""
    return {m for m in all_imports_of(path, module) if m.split(".")[0] == "dominfer"}


def third_party_violations(graph: Mapping[str, Iterable[str]]) -> list[str]:
    """Every import in ``graph`` (module → all imported modules) of a third-party module that
    :data:`FORBIDDEN_THIRD_PARTY` keeps out of the importing module's package."""
    bad = []
    for module, imported in sorted(graph.items()):
        forbidden = FORBIDDEN_THIRD_PARTY.get(package_of(module), frozenset())
        bad += [
            f"{module} imports {target}"
            for target in sorted(set(imported))
            if target.split(".")[0] in forbidden
        ]
    return bad


def violations(graph: Mapping[str, Iterable[str]]) -> list[str]:
    """Every import in ``graph`` (module → imported modules) of a package in a later row, or of
    a package the table does not know."""
    bad = []
    for module, imported in sorted(graph.items()):
        own = package_of(module)
        for target in sorted(set(imported)):
            other = package_of(target)
            if other == own or other in BASE:
                continue
            if own not in RANK and own not in BASE:
                bad.append(f"{module}: package {own!r} is not in DESIGN.md's table")
            elif other not in RANK:
                bad.append(f"{module} imports {target}: package {other!r} is not in the table")
            elif own in BASE or RANK[other] > RANK[own]:
                bad.append(f"{module} imports {target}, a package above its own")
            elif other in NEVER.get(own, ()):
                bad.append(f"{module} imports {target}: {own} never imports {other}")
    return bad


def source_graph() -> dict[str, set[str]]:
    """module → imported dominfer modules, for every module of src/dominfer."""
    graph = {}
    for path in sorted(SRC.rglob("*.py")):
        parts = path.relative_to(SRC.parent).with_suffix("").parts
        is_package = parts[-1] == "__init__"
        module = ".".join(parts[:-1] if is_package else parts)
        graph[module] = imports_of(path, module + ".__init__" if is_package else module)
    return graph


def test_every_package_imports_only_packages_below_it() -> None:
    graph = source_graph()
    assert len(graph) > 50 and "dominfer.planning.tamp" in graph
    assert violations(graph) == []


def test_ingest_imports_neither_the_simulator_nor_torch() -> None:
    graph = {}
    for path in sorted(SRC.rglob("*.py")):
        parts = path.relative_to(SRC.parent).with_suffix("").parts
        graph[".".join(parts)] = all_imports_of(path, ".".join(parts))
    assert any(m.startswith("dominfer.ingest.read.") for m in graph)
    assert third_party_violations(graph) == []
    # the checker sees a lazy import of PyBullet inside ingest, and allows it elsewhere
    assert third_party_violations(
        {"dominfer.ingest.scene.x": {"pybullet", "numpy"}, "dominfer.sim.world": {"pybullet"}}
    ) == ["dominfer.ingest.scene.x imports pybullet"]


def test_the_checker_finds_the_old_cycle_and_lazy_imports(tmp_path: Path) -> None:
    old = {
        "dominfer.sim.demonstrator": {"dominfer.planning", "dominfer.sim.world"},
        "dominfer.planning.tamp": {"dominfer.sim.tasks"},
        "dominfer.inference.validation": {"dominfer.sim.tasks"},
    }
    assert violations(old) == [
        "dominfer.sim.demonstrator imports dominfer.planning, a package above its own"
    ]
    lazy = tmp_path / "m.py"
    lazy.write_text("def f():\n    from dominfer.viz import recording\n    from . import x\n")
    found = imports_of(lazy, "dominfer.ingest.m")
    assert found == {"dominfer.viz", "dominfer.ingest"}
    assert violations({"dominfer.ingest.m": found}) == [
        "dominfer.ingest.m imports dominfer.viz, a package above its own"
    ]
    assert violations({"dominfer.errors": {"dominfer.sim"}}) == [
        "dominfer.errors imports dominfer.sim, a package above its own"
    ]


def test_the_checker_finds_a_model_that_runs_in_the_world() -> None:
    old = {
        "dominfer.models.bc.closed_loop": {"dominfer.sim.world", "dominfer.models.bc.policy"},
        "dominfer.models.training": {"dominfer.sim.tasks", "dominfer.datasets.graphs"},
        "dominfer.models.bc.train": {"dominfer.rollout.policy_run", "dominfer.logic"},
        "dominfer.inference.validation": {"dominfer.sim.tasks", "dominfer.models"},
    }
    assert violations(old) == [
        "dominfer.models.bc.closed_loop imports dominfer.sim.world: models never imports sim",
        "dominfer.models.bc.train imports dominfer.rollout.policy_run: models never imports "
        "rollout",
        "dominfer.models.training imports dominfer.sim.tasks: models never imports sim",
    ]


def test_the_models_load_no_simulator() -> None:
    """Not even through what they import: the task names come from logic's catalogue."""
    code = (
        "import sys, dominfer.models.training, dominfer.models.bc, dominfer.models.trained; "
        "print([m for m in ('pybullet', 'dominfer.sim', 'dominfer.rollout', 'dominfer.planning') "
        "if m in sys.modules])"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"
