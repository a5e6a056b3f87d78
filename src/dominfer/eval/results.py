"""The results table of the evaluation: one row per case, kept as the cases finish.

A case is one (experiment, method, task, objects, seed): one fresh problem solved by one method,
or one search run. Each finished case is written at once as a small JSON file under
``<out>/rows/`` (atomically), so an interrupted run resumes where it stopped without redoing or
duplicating a case; :meth:`ResultStore.table` gathers them into ``results.parquet`` (written with
polars, format version in each row's ``format`` column). The rows of ``results.parquet`` count as
finished too, so a results folder kept without its ``rows/`` (as the repository keeps
``results/eval``) still resumes.
"""

from __future__ import annotations

import json
import re
from collections.abc import Sequence
from dataclasses import asdict, dataclass, fields
from pathlib import Path
from typing import Any

import polars as pl

from dominfer.atomic import atomic_path, atomic_write_text
from dominfer.errors import EvalError

RESULTS_FORMAT = "dominfer.eval-results/1"
RESULTS_FILE = "results.parquet"
_SAFE = re.compile(r"[^A-Za-z0-9_.-]+")


@dataclass(frozen=True)
class ResultRow:
    """What one case gave."""

    experiment: str  # "success", "search-cost", "validation-size"
    method: str  # "ours-uniform", "bc-hybrid", "rib", "ours-qv3", …
    task: str
    objects: int  # movable objects of the problem (search-cost: of the validation problems)
    seed: int  # the fresh problem's seed (search-cost: the search's seed)
    success: bool
    time_s: float  # wall time of the case (search-cost: of the search)
    queries: int  # motion-planner queries issued
    requested: int  # motion-planner queries asked for (issued + answered from the cache)
    plan_length: int  # steps executed
    reason: str  # "solved", or why not
    detail: str = ""
    candidates: int = 0  # search-cost: candidates the search tried
    omega_size: int = 0  # the size of the domain set the method used (0: not a domain)
    validation: int = 0  # |Q_v| of the inference the method ran (0: none)
    format: str = RESULTS_FORMAT

    @property
    def key(self) -> str:
        """The case's identity, as a file name."""
        return case_key(self.experiment, self.method, self.task, self.objects, self.seed)


def case_key(experiment: str, method: str, task: str, objects: int, seed: int) -> str:
    """``experiment.method.task.objects.seed`` with unsafe characters replaced."""
    return ".".join(_SAFE.sub("_", str(p)) for p in (experiment, method, task, objects, seed))


_POLARS: dict[str, Any] = {
    "bool": pl.Boolean,
    "int": pl.Int64,
    "float": pl.Float64,
    "str": pl.String,
}
_SCHEMA: dict[str, Any] = {f.name: _POLARS[str(f.type)] for f in fields(ResultRow)}


class ResultStore:
    """The rows of one results folder."""

    def __init__(self, folder: str | Path) -> None:
        self.folder = Path(folder)
        self.rows_dir = self.folder / "rows"

    def done(self) -> set[str]:
        """The keys of the cases already finished."""
        return {row.key for row in self.rows()}

    def add(self, row: ResultRow) -> None:
        """Keep ``row`` (atomically: a case is either finished or not)."""
        self.rows_dir.mkdir(parents=True, exist_ok=True)
        atomic_write_text(self.rows_dir / f"{row.key}.json", json.dumps(asdict(row)) + "\n")

    def rows(self) -> list[ResultRow]:
        """Every finished case, sorted by key: ``results.parquet``'s rows, and the row files
        (which replace a parquet row of the same case)."""
        out: dict[str, ResultRow] = {}
        table = self.folder / RESULTS_FILE
        if table.is_file():
            for values in read_results(table).iter_rows(named=True):
                row = ResultRow(**values)
                out[row.key] = row
        for path in sorted(self.rows_dir.glob("*.json")) if self.rows_dir.is_dir() else ():
            try:
                data = json.loads(path.read_text(encoding="utf-8"))
                row = ResultRow(**data)
            except (OSError, ValueError, TypeError) as exc:
                raise EvalError(f"not a result row: {exc}", file=path) from None
            if row.format != RESULTS_FORMAT:
                raise EvalError(f"row format {row.format!r} is not {RESULTS_FORMAT!r}", file=path)
            out[row.key] = row
        return [out[key] for key in sorted(out)]

    def forget(
        self,
        *,
        experiment: str | None = None,
        methods: Sequence[str] = (),
        tasks: Sequence[str] = (),
        objects: Sequence[int] = (),
    ) -> list[ResultRow]:
        """Drop the finished cases that match every filter given (an empty one matches all),
        so that the next run of their experiment measures them again; returns them.

        For rows measured under conditions that should not count (a machine busy with other
        jobs makes 30 s limits bite). ``results.parquet`` is rewritten atomically first, then
        the row files go: an interruption leaves at worst a row file that still counts.
        """
        if experiment is None and not (methods or tasks or objects):
            raise EvalError(
                "forget needs at least one filter (experiment, method, task or objects)",
                file=self.folder,
                hint="delete the folder to start over",
            )

        def matches(row: ResultRow) -> bool:
            return (
                (experiment is None or row.experiment == experiment)
                and (not methods or row.method in methods)
                and (not tasks or row.task in tasks)
                and (not objects or row.objects in objects)
            )

        rows = self.rows()
        dropped = [r for r in rows if matches(r)]
        if not dropped:
            return []
        self._write_table([r for r in rows if not matches(r)])
        for row in dropped:
            (self.rows_dir / f"{row.key}.json").unlink(missing_ok=True)
        return dropped

    def table(self) -> pl.DataFrame:
        """Every finished case as a table; also written to ``results.parquet``."""
        return self._write_table(self.rows())

    def _write_table(self, rows: list[ResultRow]) -> pl.DataFrame:
        """``rows`` as ``results.parquet`` (atomically), and as the frame written."""
        frame = pl.DataFrame([asdict(r) for r in rows], schema=_SCHEMA, orient="row")
        self.folder.mkdir(parents=True, exist_ok=True)
        with atomic_path(self.folder / RESULTS_FILE) as tmp:
            frame.write_parquet(tmp)
        return frame


def read_results(path: str | Path) -> pl.DataFrame:
    """A results table (``results.parquet``, or the folder holding it), checked."""
    source = Path(path)
    if source.is_dir():
        source = source / RESULTS_FILE
    try:
        frame = pl.read_parquet(source)
    except (OSError, pl.exceptions.PolarsError) as exc:
        raise EvalError(f"cannot read the results table: {exc}", file=source) from None
    missing = [name for name in _SCHEMA if name not in frame.columns]
    if missing:
        raise EvalError(f"not a results table: missing {', '.join(missing)}", file=source)
    formats = set(frame["format"].unique().to_list())
    if formats - {RESULTS_FORMAT}:
        raise EvalError(
            f"rows of format {sorted(formats)} (expected {RESULTS_FORMAT})", file=source
        )
    return frame
