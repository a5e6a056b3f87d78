"""The viewer layouts (blueprints) of dominfer's recordings.

A log's recording opens on the 3D world beside the action segments, with one tab of 0/1 series
per predicate and the continuous properties; an overlay adds the inference results (the domain,
the scores, the search trace, the scene graphs the estimator read and the demonstration's state
at each action) and one 3D view per validation problem. The overlay's blueprint
holds the log's views too, so whichever file of a merged recording the viewer reads last, the
layout shows everything.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from dominfer.viz.log_recording import (
    ACTIONS,
    LOG_TIMELINE,
    PREDICATES,
    PROPERTIES,
    SCENE_DOCUMENT,
    TRAJECTORY_DOCUMENT,
    WORLD,
    predicate_entity,
)

INFERENCE = "/inference"
DOMAIN_DOCUMENT = f"{INFERENCE}/domain"
SUMMARY_DOCUMENT = f"{INFERENCE}/summary"
SCORES_CHART = f"{INFERENCE}/scores"
SCORES_DOCUMENT = f"{INFERENCE}/scores_table"
SEARCH = f"{INFERENCE}/search"
SEARCH_LOG = f"{SEARCH}/log"
SEARCH_SERIES = f"{SEARCH}/series"
SEARCH_TIMELINE = "search_candidate"
"""Sequence timeline of the search trace: the candidate's index."""
VALIDATION = "/validation"
SCENE_GRAPHS = f"{INFERENCE}/scene_graphs"
INITIAL_GRAPH = f"{SCENE_GRAPHS}/initial"
GOAL_GRAPH = f"{SCENE_GRAPHS}/goal"
STATE_GRAPH = f"{SCENE_GRAPHS}/state"
"""The demonstration's state before each action, on the log's clock."""
ATOMS_DOCUMENT = f"{SCENE_GRAPHS}/atoms"


def validation_root(index: int) -> str:
    """The entity under which validation problem ``index`` is replayed."""
    return f"{VALIDATION}/{index}"


def validation_timeline(index: int) -> str:
    """The timeline (sim time, a duration) of validation problem ``index``'s plan execution."""
    return f"validation_{index}"


def log_views(predicates: Sequence[str] | None) -> Any:
    """The container of a log's views: world and actions, predicate series, documents.

    One tab of series per predicate of ``predicates``; None: one view of all predicates.
    """
    import rerun.blueprint as rrb

    if predicates is None:
        series = [rrb.TimeSeriesView(origin=PREDICATES, name="predicates")]
    else:
        series = [
            rrb.TimeSeriesView(origin=predicate_entity(p), name=p) for p in sorted(predicates)
        ]
    series.append(rrb.TimeSeriesView(origin=PROPERTIES, name="properties"))
    return rrb.Horizontal(
        rrb.Vertical(
            rrb.Spatial3DView(origin=WORLD, name="world"),
            rrb.TextLogView(origin=ACTIONS, name="action segments"),
            row_shares=[3, 2],
        ),
        rrb.Vertical(
            rrb.Tabs(*series, name="predicates"),
            rrb.Tabs(
                rrb.TextDocumentView(origin=TRAJECTORY_DOCUMENT, name="trajectory"),
                rrb.TextDocumentView(origin=SCENE_DOCUMENT, name="scene"),
            ),
            row_shares=[3, 2],
        ),
        column_shares=[3, 2],
        name="log",
    )


def inference_views(validations: int) -> Any:
    """The container of an inference overlay's views."""
    import rerun.blueprint as rrb

    replays = [
        rrb.Vertical(
            rrb.Spatial3DView(origin=f"{validation_root(i)}/world", name=f"validation {i}"),
            rrb.Horizontal(
                rrb.TextLogView(origin=f"{validation_root(i)}/plan", name="plan"),
                rrb.TextDocumentView(origin=f"{validation_root(i)}/problem", name="problem"),
            ),
            row_shares=[3, 1],
            name=f"validation {i}",
        )
        for i in range(validations)
    ]
    search = rrb.Vertical(
        rrb.TextLogView(origin=SEARCH_LOG, name="search trace"),
        rrb.TimeSeriesView(origin=SEARCH_SERIES, name="search progress"),
        name="search",
    )
    graphs = rrb.Vertical(
        rrb.Horizontal(
            rrb.GraphView(origin=INITIAL_GRAPH, name="estimator input: initial state"),
            rrb.GraphView(origin=GOAL_GRAPH, name="estimator input: goal"),
        ),
        rrb.Horizontal(
            rrb.GraphView(origin=STATE_GRAPH, name="state before each action"),
            rrb.TextDocumentView(origin=ATOMS_DOCUMENT, name="edges and atoms"),
            column_shares=[3, 2],
        ),
        name="scene graphs",
    )
    return rrb.Tabs(
        rrb.Horizontal(
            rrb.TextDocumentView(origin=DOMAIN_DOCUMENT, name="inferred domain (PDDL)"),
            rrb.Vertical(
                rrb.TextDocumentView(origin=SUMMARY_DOCUMENT, name="summary"),
                rrb.BarChartView(origin=SCORES_CHART, name="scores"),
                rrb.TextDocumentView(origin=SCORES_DOCUMENT, name="scores per element"),
            ),
            name="domain",
        ),
        search,
        graphs,
        *replays,
        name="inference",
    )


def log_blueprint(predicates: Sequence[str]) -> Any:
    """The blueprint of a log's recording, on the log's own clock."""
    import rerun.blueprint as rrb

    return rrb.Blueprint(
        log_views(predicates),
        rrb.TimePanel(timeline=LOG_TIMELINE),
        collapse_panels=False,
    )


def overlay_blueprint(predicates: Sequence[str] | None, validations: int) -> Any:
    """The blueprint of an inference overlay: the log's views and the inference's, as tabs."""
    import rerun.blueprint as rrb

    return rrb.Blueprint(
        rrb.Tabs(log_views(predicates), inference_views(validations)),
        rrb.TimePanel(timeline=LOG_TIMELINE),
    )
