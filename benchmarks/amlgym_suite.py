"""AMLGym's benchmark domains and the OffLAM learner it ships, for ``bench_learn.py``.

AMLGym (:data:`INSTALL` says how to install it) packages the IPC
learning-track domains with ten learning trajectories and ten test problems each, and adapters of
the action-model learners of the field, OffLAM among them (Lamanna et al., "Lifted Action Models
Learning from Partial Traces", AIJ 2025). Nothing of it is a dependency of dominfer.

OffLAM runs in a child process in a scratch folder: the learner and its adapter write and delete
``PDDL/`` and ``tmp/`` in the working folder, and print as they go. Fully observed traces go
through AMLGym's adapter (``get_algorithm("OffLAM")``), which lists as false the unlisted atoms
over each action's objects, as OffLAM expects; partially observed ones go to OffLAM itself with
their false atoms written as negative literals, since the adapter would read every unlisted atom
as false.

AMLGym pins ``up-fast-downward==0.5.2`` through ``olam``, while dominfer needs ``>=1.0``: a plain
``pip install amlgym`` replaces dominfer's planner package. The ``bench`` extra brings the rest of
AMLGym's dependencies, and the two packages with the pin go in without theirs.
"""

from __future__ import annotations

import subprocess
import sys
import tempfile
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cache
from pathlib import Path

from dominfer.errors import DominferError
from dominfer.logic import Domain, Problem
from dominfer.logic.pddl_io import domain_from_pddl, problem_from_pddl, read_domain
from dominfer.logic.trajectory_file import SymbolicTrajectory, read_trajectory, write_trajectory

INSTALL = (
    "pip install -e '.[bench]' && pip install --no-deps amlgym==1.0.13 olam==1.0.3 "
    "(AMLGym's olam pins up-fast-downward==0.5.2, which dominfer's >=1.0 rules out)"
)

_RUN_OFFLAM = """
import contextlib, io, logging, sys
logging.disable(logging.CRITICAL)
domain, partial, out, *traces = sys.argv[1:]
with contextlib.redirect_stdout(io.StringIO()):
    if partial == "1":
        from offlam.algorithm import learn
        # what AMLGym's adapter does to the model: OffLAM writes no requirements
        model = learn(domain, traces).replace("(:requirements)", "(:requirements :typing)")
    else:
        from amlgym.algorithms import get_algorithm
        model = get_algorithm("OffLAM").learn(domain, traces)
open(out, "w").write(model)
"""


def benchmarks_root() -> Path:
    """The folder of AMLGym's benchmarks; SystemExit with the install line when it is missing."""
    try:
        import amlgym.benchmarks as benchmarks  # type: ignore[import-not-found]
    except ImportError:
        raise SystemExit(f"AMLGym is not installed: {INSTALL}") from None
    return Path(benchmarks.__file__).parent


@dataclass(frozen=True)
class AmlgymDomain:
    """One AMLGym domain: the true domain, its learning trajectories and its test problems."""

    name: str
    path: Path
    domain: Domain
    traces: tuple[Path, ...]  # in AMLGym's order: 0_<name>_traj, 1_<name>_traj, …
    problems: tuple[Path, ...]

    def trajectories(self, count: int) -> list[SymbolicTrajectory]:
        """The first ``count`` learning trajectories, read with the domain."""
        return [read_trajectory(p, self.domain) for p in self.traces[:count]]

    def problem(self, index: int) -> Problem:
        """The test problem ``index``."""
        path = self.problems[index]
        return problem_from_pddl(path.read_text(encoding="utf-8"), path)


def _index(path: Path) -> int:
    return int(path.name.split("_", 1)[0])


@cache
def loadable() -> tuple[AmlgymDomain, ...]:
    """Every AMLGym domain that dominfer reads, with trajectories that fit it, sorted by name."""
    root = benchmarks_root()
    out = []
    for path in sorted((root / "domains").glob("*.pddl")):
        name = path.stem
        traces = sorted((root / "trajectories" / "learning" / name).glob("*_traj"), key=_index)
        problems = sorted((root / "problems" / "solving" / name).glob("*.pddl"), key=_index)
        if not traces:
            continue
        try:
            domain = read_domain(path)
            read_trajectory(traces[0], domain)
        except DominferError:
            continue
        out.append(AmlgymDomain(name, path, domain, tuple(traces), tuple(problems)))
    return tuple(out)


def offlam(
    truth: AmlgymDomain, traces: Sequence[SymbolicTrajectory], timeout_s: float = 600
) -> Domain | None:
    """What OffLAM learns from ``traces`` (partially observed or not), or None when it fails or
    runs past ``timeout_s``."""
    benchmarks_root()
    partial = any(t.partial for t in traces)
    with tempfile.TemporaryDirectory(prefix="offlam-") as tmp:
        folder = Path(tmp)
        paths = []
        for i, trace in enumerate(traces):
            paths.append(folder / f"{i}_traj")
            # complete traces as AMLGym ships them (its adapter adds the negatives)
            negatives = truth.domain if partial else None
            write_trajectory(paths[-1], trace, with_objects=False, domain=negatives)
        out = folder / "learned.pddl"
        command = [sys.executable, "-c", _RUN_OFFLAM, str(truth.path), str(int(partial)), str(out)]
        try:
            subprocess.run(
                [*command, *map(str, paths)],
                cwd=folder,
                check=True,
                timeout=timeout_s,
                capture_output=True,
            )
            return domain_from_pddl(out.read_text(encoding="utf-8"), "<offlam>")
        except (subprocess.SubprocessError, OSError, DominferError):
            return None
