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
  their transforms, the plan as a text log, the problem as a document.

Reports written before the ``validation`` field existed have no plans: their overlay has no
replays, and the summary says so.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from dominfer.errors import DominferError, VizError
from dominfer.inference.report import REPORT_SCHEMA
from dominfer.logic.action import GroundAction
from dominfer.logic.atoms import Atom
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
from dominfer.viz.log_recording import finger_centers, log_scene, object_entity

if TYPE_CHECKING:
    from dominfer.sim.tasks import TaskProblem
    from dominfer.viz.plan_replay import Replay
    from dominfer.viz.recording import Progress, VizConfig

_REQUIRED = ("schema", "domain_pddl", "scores", "omega", "candidates", "success")


@dataclass(frozen=True)
class ValidationRun:
    """One entry of the report's ``validation`` field: a problem and the plan the domain found."""

    name: str
    problem: TaskProblem
    success: bool
    plan: tuple[GroundAction, ...]
    reason: str = ""  # why it failed, or "solved"; empty where the report gives none


@dataclass(frozen=True)
class InferenceReport:
    """The parts of ``report.json`` the overlay shows (see :mod:`dominfer.inference.report`)."""

    source: Path
    data: Mapping[str, Any] = field(repr=False)  # the whole JSON object
    scores: Mapping[str, float]
    candidates: tuple[Mapping[str, Any], ...]
    validation: tuple[ValidationRun, ...]
    has_validation: bool  # False for reports written before the field existed

    @property
    def domain_pddl(self) -> str:
        """The inferred domain, as PDDL."""
        return str(self.data["domain_pddl"])


def parse_step(text: object, where: str) -> GroundAction:
    """A plan step written ``stack(a,b)`` (or ``(stack a b)``) as a ground action."""
    if not isinstance(text, str) or not text.strip():
        raise VizError(f"a plan step must be a string like 'stack(a,b)', got {text!r}", where)
    try:
        atom = Atom.parse(text)
        return GroundAction(atom.predicate, atom.objects)
    except DominferError as exc:
        raise VizError(f"cannot read plan step {text!r}: {exc}", where) from None


def _validation_run(entry: object, where: str) -> ValidationRun:
    from dominfer.inference.validation import problem_from_json

    if not isinstance(entry, dict):
        raise VizError(f"expected a JSON object, got {type(entry).__name__}", where)
    missing = [k for k in ("name", "problem", "success", "plan") if k not in entry]
    if missing:
        raise VizError(f"missing key(s) {', '.join(missing)}", where)
    name, success, plan = entry["name"], entry["success"], entry["plan"]
    if not isinstance(name, str) or not isinstance(success, bool) or not isinstance(plan, list):
        raise VizError("'name' must be a string, 'success' true/false, 'plan' a list", where)
    if not isinstance(entry["problem"], dict):
        raise VizError("'problem' must be a JSON object (a problem file's content)", where)
    try:
        problem = problem_from_json(json.dumps(entry["problem"]), f"{where}.problem")
    except DominferError as exc:
        raise VizError(str(exc)) from None
    steps = tuple(parse_step(s, f"{where}.plan[{i}]") for i, s in enumerate(plan))
    reason = entry.get("reason", "")
    return ValidationRun(name, problem, success, steps, reason if isinstance(reason, str) else "")


def read_report(path: str | Path) -> InferenceReport:
    """``report.json`` of ``dominfer infer``, checked; VizError naming the file and the field."""
    source = Path(path)
    try:
        text = source.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        reason = exc.strerror if isinstance(exc, OSError) else str(exc)
        raise VizError(f"cannot read the inference report: {reason}", source) from None
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise VizError(
            f"not JSON (line {exc.lineno}, column {exc.colno}: {exc.msg})",
            source,
            hint="give the report.json that `dominfer infer --out DIR` wrote",
        ) from None
    if not isinstance(data, dict):
        raise VizError(f"expected a JSON object, got {type(data).__name__}", source)
    missing = [k for k in _REQUIRED if k not in data]
    if missing:
        raise VizError(f"not an inference report: missing {', '.join(missing)}", source)
    if data["schema"] != REPORT_SCHEMA:
        raise VizError(
            f"schema {data['schema']!r} is not {REPORT_SCHEMA!r}",
            source,
            hint="written by another dominfer version?",
        )
    scores = data["scores"]
    if not isinstance(scores, dict) or not all(
        isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)
        for v in scores.values()
    ):
        raise VizError("'scores' must map elements to numbers", source)
    candidates = data["candidates"]
    if not isinstance(candidates, list) or not all(isinstance(c, dict) for c in candidates):
        raise VizError("'candidates' must be a list of objects", source)
    if not isinstance(data["domain_pddl"], str):
        raise VizError("'domain_pddl' must be a string", source)
    raw = data.get("validation")
    if raw is not None and not isinstance(raw, list):
        raise VizError("'validation' must be a list", source)
    runs = tuple(_validation_run(e, f"{source}: validation[{i}]") for i, e in enumerate(raw or []))
    return InferenceReport(
        source,
        data,
        {str(k): float(v) for k, v in scores.items()},
        tuple(candidates),
        runs,
        raw is not None,
    )


@dataclass(frozen=True)
class OverlaySummary:
    """What an overlay holds."""

    elements: int  # scored elements
    candidates: int  # search-trace entries
    replays: int  # validation plans executed in simulation
    notes: tuple[str, ...]  # what was skipped or did not go as in the report, in words


# --- documents -----------------------------------------------------------------------------------


def summary_markdown(report: InferenceReport) -> str:
    """The run in a few lines of markdown."""
    d = report.data
    totals = d.get("totals") or {}
    lines = [
        f"# Inference: {d.get('task') or 'custom task'}",
        "",
        f"- report: `{report.source}`",
        f"- prior: {d.get('prior')}, search: {d.get('method')}",
        f"- solved Q_v: **{'yes' if d['success'] else 'no'}**",
        f"- ω ({len(d['omega'])}): {', '.join(d['omega'])}",
        f"- ω_top: {', '.join(d.get('omega_top') or [])}",
        f"- priority list L: {', '.join(d.get('priority_list') or []) or '(empty)'}",
        f"- validation problems: {', '.join(d.get('validation_problems') or []) or '?'}",
    ]
    if totals:
        lines.append(
            "- cost: " + ", ".join(f"{k.replace('_', ' ')} {v}" for k, v in sorted(totals.items()))
        )
    return "\n".join(lines) + "\n"


def ranked_scores(report: InferenceReport) -> list[tuple[str, float]]:
    """The scored elements, highest score first (ties by name)."""
    return sorted(report.scores.items(), key=lambda kv: (-kv[1], kv[0]))


def scores_markdown(report: InferenceReport) -> str:
    """A table of the scores: rank, element, u_e, in ω_top, in the final ω."""
    top = set(report.data.get("omega_top") or [])
    final = set(report.data["omega"])
    lines = ["| rank | element | u | ω_top | ω |", "|---|---|---|---|---|"]
    for rank, (element, score) in enumerate(ranked_scores(report)):
        lines.append(
            f"| {rank} | {element} | {score:.3f} | {'✓' if element in top else ''} | "
            f"{'✓' if element in final else ''} |"
        )
    return "\n".join(lines) + "\n"


def candidate_text(candidate: Mapping[str, Any]) -> str:
    """One line of the search trace."""
    change = candidate.get("change") or "ω_top"
    solved = f"{candidate.get('solved', '?')}/{candidate.get('total', '?')}"
    mark = "solved Q_v" if candidate.get("success") else f"solved {solved}"
    return (
        f"candidate {candidate.get('index', '?')} [{candidate.get('phase', '?')}] {change}: "
        f"|ω|={len(candidate.get('omega') or [])}, {mark}, "
        f"queries {candidate.get('queries', 0)} ({candidate.get('cached_queries', 0)} cached)"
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
    index = [int(c.get("index", i)) for i, c in enumerate(candidates)]
    column = rr.TimeColumn(SEARCH_TIMELINE, sequence=index)
    rec.send_columns(
        SEARCH_LOG,
        indexes=[column],
        columns=rr.TextLog.columns(
            text=[candidate_text(c) for c in candidates],
            level=["INFO" if c.get("success") else "WARN" for c in candidates],
        ),
    )
    series = {
        "omega_size": [float(len(c.get("omega") or [])) for c in candidates],
        "solved": [float(c.get("solved", 0)) for c in candidates],
        "queries": [float(c.get("queries", 0)) for c in candidates],
    }
    for name, values in series.items():
        entity = f"{SEARCH_SERIES}/{name}"
        rec.log(entity, rr.SeriesLines(names=name), static=True)
        rec.send_columns(
            entity, indexes=[column], columns=rr.Scalars.columns(scalars=np.asarray(values))
        )
    return len(candidates)


def problem_markdown(run: ValidationRun, replay: Replay | None, index: int) -> str:
    """A validation problem: its goal, objects, plan and how the plan went in the replay."""
    lines = [
        f"# validation {index}: {run.name}",
        "",
        f"- solved in the inference run: **{'yes' if run.success else 'no'}**"
        + (f" ({run.reason})" if run.reason else ""),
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


def log_replay(rec: Any, run: ValidationRun, replay: Replay, index: int) -> None:
    """A replayed plan on timeline ``validation_<index>``: transforms, fingers, plan log."""
    import rerun as rr

    from dominfer.sim.demonstrator import scene_info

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
    if not report.has_validation:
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


def log_overlay(
    rec: Any, report: InferenceReport, config: VizConfig, progress: Progress | None = None
) -> OverlaySummary:
    """Everything of an inference report: documents, scores, search trace, validation replays."""
    log_documents(rec, report)
    candidates = log_search(rec, report)
    replays, notes = log_validation(rec, report, config, progress)
    return OverlaySummary(len(report.scores), candidates, replays, tuple(notes))


def problem_entry(
    name: str, problem: TaskProblem, success: bool, plan: Sequence[GroundAction]
) -> dict[str, Any]:
    """A ``validation`` entry of a report, in the format :func:`read_report` reads."""
    from dominfer.inference.validation import problem_to_json

    return {
        "name": name,
        "problem": json.loads(problem_to_json(problem)),
        "success": success,
        "plan": [str(s) for s in plan],
    }
