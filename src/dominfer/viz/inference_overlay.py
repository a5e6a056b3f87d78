"""The results of an inference run (``report.json``) as Rerun data, to lay over a log's recording.

:func:`read_report` reads and checks ``report.json``; :func:`log_overlay` logs it:

- ``/inference/domain``: the inferred domain as a PDDL text document;
- ``/inference/summary``: task, prior, search method, outcome, ω, ω_top, the priority list, costs;
- ``/inference/scores`` (a bar chart, highest first) and ``/inference/scores_table``: the
  estimator's score u_e of every element, whether it is in ω_top and in the final ω;
- ``/inference/search/log`` and ``/inference/search/series/{omega_size,solved,queries}`` on the
  sequence timeline ``search_candidate``: which element was added or removed at each candidate,
  and whether it solved Q_v;
- ``/validation/<i>/…`` on the duration timeline ``validation_<i>``: validation problem ``i``'s
  plan (the report's ``validation`` entries) executed in simulation: the world as boxes with
  their transforms, the plan as a text log, the problem as a document;
- ``/inference/scene_graphs/…``: the estimator's input graphs for the log's demonstration
  (initial state and goal) and its state before each action, on the log's clock
  (:mod:`dominfer.viz.scene_graphs`);
- ``/inference/gaps``: the demonstration's steps no predicate of the vocabulary explains, as
  warnings on the log's clock where each step starts (the summary lists them, and the predicates
  invented for them).

Reports written before the ``validation`` field existed have no plans: their overlay has no
replays, and the summary says so.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from dominfer.errors import InferenceError, VizError
from dominfer.inference.report import CandidateRecord, InferenceReport, ValidationRecord
from dominfer.viz.blueprint import (
    DOMAIN_DOCUMENT,
    SCORES_CHART,
    SCORES_DOCUMENT,
    SEARCH_LOG,
    SEARCH_SERIES,
    SEARCH_TIMELINE,
    SUMMARY_DOCUMENT,
    validation_root,
    validation_timeline,
)
from dominfer.viz.log_recording import finger_centers, log_scene, log_time, object_entity

GAPS_LOG = "/inference/gaps"
"""Entity of the demonstration steps no predicate explains (on the log's clock)."""

if TYPE_CHECKING:
    from dominfer.ingest.pipeline import IngestResult
    from dominfer.viz.plan_replay import Replay
    from dominfer.viz.recording import Progress, VizConfig


def read_report(path: str | Path) -> InferenceReport:
    """``report.json`` of ``dominfer infer``, checked; VizError naming the file and the field."""
    try:
        return InferenceReport.read(path)
    except InferenceError as exc:
        raise VizError(exc.what, exc.where, exc.hint) from None


@dataclass(frozen=True)
class OverlaySummary:
    """What an overlay holds."""

    elements: int  # scored elements
    candidates: int  # search-trace entries
    replays: int  # validation plans executed in simulation
    notes: tuple[str, ...]  # what was skipped or did not go as in the report, in words
    states: int = 0  # the demonstration's states drawn as scene graphs, one per action


# --- documents -----------------------------------------------------------------------------------


def summary_markdown(report: InferenceReport) -> str:
    """The run in a few lines of markdown."""
    totals = report.totals
    lines = [
        f"# Inference: {report.task or 'custom task'}",
        "",
        f"- report: `{report.source}`",
        f"- prior: {report.prior}, search: {report.method}"
        + (
            f" (model {report.model.get('folder', '?')}, trained on "
            f"{report.model.get('dataset') or '?'})"
            if report.model
            else ""
        ),
        f"- solved Q_v: **{'yes' if report.success else 'no'}**",
        f"- ω ({len(report.omega)}): {', '.join(report.omega)}",
        f"- ω_top: {', '.join(report.omega_top)}",
        f"- priority list L: {', '.join(report.priority_list) or '(empty)'}",
        f"- validation problems: {', '.join(report.validation_problems) or '?'}",
        f"- cost: candidates {totals.candidates}, queries {totals.queries} issued and "
        f"{totals.cached_queries} cached, task planner calls {totals.task_planner_calls}, "
        f"time {totals.time_s:.1f} s",
    ]
    if report.gaps:
        lines += ["", f"## Gaps: {len(report.gaps)} step(s) no predicate explains", ""]
        lines += [f"- `{g.demo}` {g.describe()}" for g in report.gaps]
    if report.invented:
        lines += ["", "## Invented predicates", ""]
        lines += [
            f"- `{c.name}` ({'kept' if c.kept else 'not kept'}, u={c.score:.2f}): {c.description}"
            for c in report.invented
        ]
    gap = report.search_gap.get("unstated_goal_predicates")
    if gap:
        lines += [
            "",
            f"The validation goals name predicates the vocabulary lacks: {', '.join(gap)}",
        ]
    return "\n".join(lines) + "\n"


def ranked_scores(report: InferenceReport) -> list[tuple[str, float]]:
    """The scored elements, highest score first (ties by name)."""
    return sorted(report.scores.items(), key=lambda kv: (-kv[1], kv[0]))


def scores_markdown(report: InferenceReport) -> str:
    """A table of the scores: rank, element, u_e, in ω_top, in the final ω."""
    top = set(report.omega_top)
    final = set(report.omega)
    lines = ["| rank | element | u | ω_top | ω |", "|---|---|---|---|---|"]
    for rank, (element, score) in enumerate(ranked_scores(report)):
        lines.append(
            f"| {rank} | {element} | {score:.3f} | {'✓' if element in top else ''} | "
            f"{'✓' if element in final else ''} |"
        )
    return "\n".join(lines) + "\n"


def candidate_text(candidate: CandidateRecord) -> str:
    """One line of the search trace."""
    change = candidate.change or "ω_top"
    mark = "solved Q_v" if candidate.success else f"solved {candidate.solved}/{candidate.total}"
    return (
        f"candidate {candidate.index} [{candidate.phase}] {change}: "
        f"|ω|={len(candidate.omega)}, {mark}, "
        f"queries {candidate.queries} ({candidate.cached_queries} cached)"
    )


# --- logging -------------------------------------------------------------------------------------


def log_documents(rec: Any, report: InferenceReport) -> None:
    """The domain, the summary and the scores (static)."""
    import rerun as rr

    rec.log(DOMAIN_DOCUMENT, rr.TextDocument(report.domain_pddl), static=True)
    rec.log(
        SUMMARY_DOCUMENT,
        rr.TextDocument(summary_markdown(report), media_type="text/markdown"),
        static=True,
    )
    ranked = ranked_scores(report)
    if ranked:
        values = np.array([score for _, score in ranked], dtype=np.float64)
        rec.log(SCORES_CHART, rr.BarChart(values), static=True)
    rec.log(
        SCORES_DOCUMENT,
        rr.TextDocument(scores_markdown(report), media_type="text/markdown"),
        static=True,
    )


def log_search(rec: Any, report: InferenceReport) -> int:
    """The search trace on the ``search_candidate`` timeline; the number of candidates."""
    import rerun as rr

    candidates = report.candidates
    if not candidates:
        return 0
    index = [c.index for c in candidates]
    column = rr.TimeColumn(SEARCH_TIMELINE, sequence=index)
    rec.send_columns(
        SEARCH_LOG,
        indexes=[column],
        columns=rr.TextLog.columns(
            text=[candidate_text(c) for c in candidates],
            level=["INFO" if c.success else "WARN" for c in candidates],
        ),
    )
    series = {
        "omega_size": [float(len(c.omega)) for c in candidates],
        "solved": [float(c.solved) for c in candidates],
        "queries": [float(c.queries) for c in candidates],
    }
    for name, values in series.items():
        entity = f"{SEARCH_SERIES}/{name}"
        rec.log(entity, rr.SeriesLines(names=name), static=True)
        rec.send_columns(
            entity, indexes=[column], columns=rr.Scalars.columns(scalars=np.asarray(values))
        )
    return len(candidates)


def problem_markdown(run: ValidationRecord, replay: Replay | None, index: int) -> str:
    """A validation problem: its goal, objects, plan and how the plan went in the replay."""
    lines = [
        f"# validation {index}: {run.name}",
        "",
        f"- solved in the inference run: **{'yes' if run.success else 'no'}**"
        + f" ({run.reason}{': ' + run.detail if run.detail else ''})",
        f"- goal: {' '.join(sorted(map(str, run.problem.goal)))}",
        f"- objects: {', '.join(f'{o.name} ({o.type})' for o in run.problem.objects)}",
        f"- plan ({len(run.plan)} steps): {' '.join(map(str, run.plan)) or '(none)'}",
    ]
    if replay is None:
        lines.append("- not replayed in simulation")
    else:
        reached = "yes" if replay.goal_reached else f"no (unmet: {' '.join(replay.unmet)})"
        lines.append(f"- goal reached in the replay: **{reached}**")
        for step in replay.steps:
            if not step.success:
                lines.append(f"- step {step.action} failed in the replay: {step.message}")
    return "\n".join(lines) + "\n"


def log_replay(rec: Any, run: ValidationRecord, replay: Replay, index: int) -> None:
    """A replayed plan on timeline ``validation_<index>``: transforms, fingers, plan log."""
    import rerun as rr

    from dominfer.rollout.demonstrator import scene_info

    root = f"{validation_root(index)}/world"
    timeline = validation_timeline(index)
    log_scene(rec, scene_info(run.problem), root)
    column = rr.TimeColumn(timeline, duration=replay.t_ns.astype("timedelta64[ns]"))
    for f, frame in enumerate(replay.frames):
        rec.send_columns(
            object_entity(frame, root),
            indexes=[column],
            columns=rr.Transform3D.columns(
                translation=replay.positions[:, f], quaternion=replay.quaternions[:, f]
            ),
        )
    rec.send_columns(
        f"{object_entity('gripper', root)}/fingers",
        indexes=[column],
        columns=rr.Boxes3D.columns(centers=finger_centers(replay.gripper_width)).partition(
            [2] * len(replay.t_ns)
        ),
    )
    if replay.steps:
        starts = np.array([s.start_ns for s in replay.steps], dtype=np.int64)
        rec.send_columns(
            f"{validation_root(index)}/plan",
            indexes=[rr.TimeColumn(timeline, duration=starts.astype("timedelta64[ns]"))],
            columns=rr.TextLog.columns(
                text=[
                    f"step {i}: {s.action}" + ("" if s.success else f" FAILED: {s.message}")
                    for i, s in enumerate(replay.steps)
                ],
                level=["INFO" if s.success else "ERROR" for s in replay.steps],
            ),
        )


def log_validation(
    rec: Any, report: InferenceReport, config: VizConfig, progress: Progress | None
) -> tuple[int, list[str]]:
    """Every validation run: its document, and its plan replayed; (replays, notes)."""
    import rerun as rr

    notes: list[str] = []
    if report.validation is None:
        notes.append(
            "the report has no 'validation' field (written by an older dominfer): "
            "no validation plans to replay"
        )
        return 0, notes
    replays = 0
    for i, run in enumerate(report.validation):
        replay = None
        if config.replay and run.plan:
            from dominfer.viz.plan_replay import replay_plan

            if progress:
                progress(f"replaying validation {i} ({run.name}) in simulation")
            replay = replay_plan(
                run.problem, run.plan, rate_hz=config.replay_hz, seed=config.replay_seed
            )
            log_replay(rec, run, replay, i)
            replays += 1
            failed = [s for s in replay.steps if not s.success]
            if failed:
                notes.append(f"validation {i} ({run.name}): {failed[0].action} failed in replay")
            elif not replay.goal_reached and run.success:
                notes.append(f"validation {i} ({run.name}): goal not reached in replay")
        elif not run.plan:
            notes.append(f"validation {i} ({run.name}): no plan in the report")
        rec.log(
            f"{validation_root(i)}/problem",
            rr.TextDocument(problem_markdown(run, replay, i), media_type="text/markdown"),
            static=True,
        )
    return replays, notes


def log_gaps(rec: Any, report: InferenceReport, source: str | None = None) -> int:
    """The report's gaps (of the demonstration ``source`` only, when given) as warnings on the
    log's clock; how many."""
    import rerun as rr

    gaps = [g for g in report.gaps if source is None or g.demo == source]
    if gaps:
        rec.send_columns(
            GAPS_LOG,
            indexes=[log_time([g.start_ns for g in gaps])],
            columns=rr.TextLog.columns(
                text=[f"gap: {g.describe()}" for g in gaps],
                level=["WARN"] * len(gaps),
            ),
        )
    return len(gaps)


def goal_predicates(report: InferenceReport) -> set[str]:
    """The predicates the report's validation goals state (none for a report without them)."""
    return {a.predicate for run in report.validation or () for a in run.problem.goal}


def log_overlay(
    rec: Any,
    report: InferenceReport,
    config: VizConfig,
    progress: Progress | None = None,
    demo: IngestResult | None = None,
) -> OverlaySummary:
    """Everything of an inference report: documents, scores, search trace, validation replays,
    and with ``demo`` (the log, ingested) the estimator's input graphs and its states."""
    from dominfer.viz.scene_graphs import log_demo_graphs

    log_documents(rec, report)
    candidates = log_search(rec, report)
    replays, notes = log_validation(rec, report, config, progress)
    states = 0
    if demo is not None:
        log_demo_graphs(rec, demo.log.scene, demo.trajectory, goal_predicates(report))
        states = len(demo.trajectory.steps)
    log_gaps(rec, report, demo.trajectory.source if demo is not None else None)
    return OverlaySummary(len(report.scores), candidates, replays, tuple(notes), states)
