"""Figures and a markdown summary of a results table, beside the paper's numbers.

- ``success.png``/``.svg``: one panel per task, success rate (%) against the number of objects,
  one line per method; the paper's composed-task table drawn dashed where it gives numbers.
- ``search_cost.png``/``.svg``: per task, motion-planner queries requested by each search
  method (log scale), the paper's measure; issued queries (after the cache) as hatched bars.
- ``validation_size.png``/``.svg``: per task, success on fresh problems against |Q_v|.
- ``summary.md``: the same numbers as tables.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

import polars as pl

from dominfer.atomic import atomic_path, atomic_write_text

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure
    from matplotlib.lines import Line2D

# The paper's composed-task table: success (%) of its method at 3…9 objects.
PAPER_COMPOSED: Mapping[str, Mapping[int, float]] = {
    "cook_and_plate": dict(zip(range(3, 10), (100, 100, 100, 100, 100, 40, 50), strict=True)),
    "unpack_and_cook": dict(zip(range(3, 10), (100, 100, 100, 100, 100, 80, 50), strict=True)),
    "labeling": dict.fromkeys(range(3, 10), 100.0),
}
PAPER_LABEL = "paper (ours)"


def success_rates(frame: pl.DataFrame, experiment: str = "success") -> pl.DataFrame:
    """Success rate (%) and case count per method, task and object count."""
    return (
        frame.filter(pl.col("experiment") == experiment)
        .group_by("method", "task", "objects")
        .agg(
            (pl.col("success").mean() * 100).alias("success_pct"),
            pl.len().alias("cases"),
            pl.col("time_s").mean().alias("mean_time_s"),
        )
        .sort("method", "task", "objects")
    )


def write_figures(frame: pl.DataFrame, out: str | Path) -> list[Path]:
    """Every figure the table has rows for, and ``summary.md``; the paths written."""
    folder = Path(out)
    folder.mkdir(parents=True, exist_ok=True)
    written: list[Path] = []
    experiments = set(frame["experiment"].unique().to_list()) if len(frame) else set()
    if "success" in experiments:
        written += _success_figure(success_rates(frame), folder / "success", "success (%)")
    if "validation-size" in experiments:
        written += _validation_figure(frame, folder / "validation_size")
    if "search-cost" in experiments:
        written += _search_cost_figure(frame, folder / "search_cost")
    summary = folder / "summary.md"
    atomic_write_text(summary, summary_markdown(frame))
    written.append(summary)
    return written


def _axes_grid(count: int) -> tuple[Figure, list[Axes]]:
    import matplotlib

    matplotlib.use("Agg")  # files only: no display
    import matplotlib.pyplot as plt

    cols = min(count, 4)
    rows = math.ceil(count / cols)
    from matplotlib.ticker import MaxNLocator

    fig, axes = plt.subplots(
        rows, cols, figsize=(3.6 * cols, 2.9 * rows), squeeze=False, layout="constrained"
    )
    flat = [ax for row in axes for ax in row]
    for ax in flat:
        ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    for ax in flat[count:]:
        ax.set_visible(False)
    return fig, flat[:count]


def _save(fig: Figure, stem: Path) -> list[Path]:
    import matplotlib.pyplot as plt

    paths = []
    for suffix in (".png", ".svg"):
        path = stem.with_suffix(suffix)
        with atomic_path(path) as tmp:
            fig.savefig(tmp, format=suffix[1:], dpi=120, bbox_inches="tight")
        paths.append(path)
    plt.close(fig)
    return paths


# Markers by method family, so that lines lying on each other (two priors finding the same
# domain) stay visible; colours from the tab10 cycle by the method's place among all shown.
_MARKERS = {"ours": "o", "bc": "s", "given": "D"}


def method_styles(methods: list[str]) -> dict[str, dict[str, Any]]:
    """One plot style per method, the same in every panel: colour by the method's place in
    ``methods`` (sorted), marker by its family (ours-…, bc-…), hollow markers for the second
    and later methods of a family."""
    styles: dict[str, dict[str, Any]] = {}
    seen: dict[str, int] = {}
    for i, method in enumerate(sorted(set(methods))):
        family = method.split("-", 1)[0]
        nth = seen.get(family, 0)
        seen[family] = nth + 1
        color = f"C{i % 10}"
        styles[method] = {
            "color": color,
            "marker": _MARKERS.get(family, "^"),
            "markersize": 7 - 1.5 * min(nth, 2),
            "markerfacecolor": color if nth == 0 else "none",
        }
    return styles


def _success_figure(rates: pl.DataFrame, stem: Path, ylabel: str) -> list[Path]:
    tasks = sorted(set(rates["task"].to_list()))
    styles = method_styles(rates["method"].to_list())
    fig, axes = _axes_grid(len(tasks))
    handles: dict[str, Line2D] = {}
    for ax, name in zip(axes, tasks, strict=True):
        mine = rates.filter(pl.col("task") == name)
        for method in sorted(set(mine["method"].to_list())):
            rows = mine.filter(pl.col("method") == method).sort("objects")
            (line,) = ax.plot(rows["objects"], rows["success_pct"], label=method, **styles[method])
            handles.setdefault(method, line)
        paper = PAPER_COMPOSED.get(name)
        if paper:
            (line,) = ax.plot(
                list(paper), list(paper.values()), "k--", alpha=0.6, label=PAPER_LABEL
            )
            handles.setdefault(PAPER_LABEL, line)
        ax.set_title(name)
        ax.set_ylim(-5, 105)
        ax.set_xlabel("objects")
        if ax.get_subplotspec().is_first_col():  # type: ignore[union-attr]
            ax.set_ylabel(ylabel)
        ax.grid(alpha=0.3)
    if handles:  # one legend for the figure: every method, wherever it appears
        fig.legend(
            list(handles.values()),
            list(handles),
            loc="outside upper center",
            ncols=min(len(handles), 6),
            fontsize=8,
        )
    return _save(fig, stem)


def _validation_figure(frame: pl.DataFrame, stem: Path) -> list[Path]:
    rows = (
        frame.filter(pl.col("experiment") == "validation-size")
        .group_by("task", "validation")
        .agg((pl.col("success").mean() * 100).alias("success_pct"))
        .sort("task", "validation")
    )
    tasks = sorted(set(rows["task"].to_list()))
    fig, axes = _axes_grid(len(tasks))
    for ax, name in zip(axes, tasks, strict=True):
        mine = rows.filter(pl.col("task") == name)
        ax.plot(mine["validation"], mine["success_pct"], marker="o")
        ax.set_title(name)
        ax.set_ylim(-5, 105)
        ax.set_xlabel("|Q_v|")
        ax.set_ylabel("fresh success (%)")
        ax.grid(alpha=0.3)
    return _save(fig, stem)


def search_costs(frame: pl.DataFrame) -> pl.DataFrame:
    """Per task and search method: runs, solved runs, mean candidates, queries and time."""
    return (
        frame.filter(pl.col("experiment") == "search-cost")
        .group_by("task", "method")
        .agg(
            pl.len().alias("runs"),
            pl.col("success").sum().alias("solved"),
            pl.col("candidates").mean().alias("candidates"),
            pl.col("requested").mean().alias("requested"),
            pl.col("queries").mean().alias("issued"),
            pl.col("omega_size").mean().alias("omega_size"),
            pl.col("time_s").mean().alias("time_s"),
        )
        .sort("task", "method")
    )


def _search_cost_figure(frame: pl.DataFrame, stem: Path) -> list[Path]:
    costs = search_costs(frame)
    tasks = sorted(set(costs["task"].to_list()))
    fig, axes = _axes_grid(len(tasks))
    for ax, name in zip(axes, tasks, strict=True):
        mine = costs.filter(pl.col("task") == name)
        methods = mine["method"].to_list()
        xs = range(len(methods))
        ax.bar(xs, mine["requested"].to_list(), label="requested")
        ax.bar(xs, mine["issued"].to_list(), hatch="//", alpha=0.6, label="issued")
        ax.set_xticks(list(xs), methods, rotation=30, fontsize=7)
        ax.set_yscale("log")
        ax.set_title(name)
        ax.set_ylabel("motion-planner queries")
    if axes:
        axes[0].legend(fontsize=7)
    return _save(fig, stem)


def summary_markdown(frame: pl.DataFrame) -> str:
    """The results as markdown tables."""
    lines = ["# dominfer evaluation", ""]
    if not len(frame):
        return "\n".join([*lines, "(no results yet)", ""])
    rates = success_rates(frame)
    if len(rates):
        lines += ["## Planning success (%) on fresh problems", ""]
        lines += _pivot(rates, "success_pct", composed=True)
    sizes = success_rates(frame, "validation-size")
    if len(sizes):
        lines += ["## Success (%) against |Q_v|", ""]
        lines += _pivot(sizes, "success_pct")
    costs = search_costs(frame)
    if len(costs):
        lines += [
            "## Search cost",
            "",
            "| task | method | solved/runs | candidates | requested | issued | |ω| | time s |",
            "|---|---|---|---|---|---|---|---|",
        ]
        for r in costs.iter_rows(named=True):
            lines.append(
                f"| {r['task']} | {r['method']} | {r['solved']}/{r['runs']} | "
                f"{r['candidates']:.0f} | {r['requested']:.0f} | {r['issued']:.0f} | "
                f"{r['omega_size']:.1f} | {r['time_s']:.1f} |"
            )
        lines.append("")
    return "\n".join(lines) + "\n"


def _pivot(rates: pl.DataFrame, column: str, composed: bool = False) -> list[str]:
    counts = sorted(set(rates["objects"].to_list()))
    lines = [
        "| task | method | " + " | ".join(map(str, counts)) + " |",
        "|---|---|" + "---|" * len(counts),
    ]
    groups = sorted(rates.group_by("task", "method"), key=lambda kv: tuple(map(str, kv[0])))
    for (task, method), rows in groups:
        by = dict(zip(rows["objects"].to_list(), rows[column].to_list(), strict=True))
        n = dict(zip(rows["objects"].to_list(), rows["cases"].to_list(), strict=True))
        cells = [f"{by[c]:.0f} ({n[c]})" if c in by else "" for c in counts]
        lines.append(f"| {task} | {method} | " + " | ".join(cells) + " |")
        paper = PAPER_COMPOSED.get(str(task)) if composed else None
        if paper and method == rates["method"].sort()[0]:
            cells = [f"{paper[c]:.0f}" if c in paper else "" for c in counts]
            lines.append(f"| {task} | {PAPER_LABEL} | " + " | ".join(cells) + " |")
    lines.append("")
    lines.append("Cells: success % (cases).")
    lines.append("")
    return lines
