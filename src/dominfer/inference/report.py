"""``report.json`` of an inference run: what was searched, what was found, and what it cost."""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from typing import Any

from dominfer.inference.scoring import Element, priority_list, top_domain_set
from dominfer.inference.search import SearchResult
from dominfer.inference.validation import problem_to_json
from dominfer.logic.pddl_io import domain_to_pddl
from dominfer.planning.tamp import ProblemOutcome
from dominfer.sim.tasks import TaskProblem

REPORT_SCHEMA = "dominfer.inference-report/1"


def report(
    result: SearchResult,
    *,
    task: str | None,
    prior: str,
    scores: Mapping[Element, float],
    demos: Sequence[str],
    validation: Sequence[str],
    problems: Sequence[TaskProblem] = (),
) -> dict[str, Any]:
    """The JSON value of ``report.json``: ω_top, L, every candidate with its outcome and costs,
    the final ω and domain (PDDL), the evidence per action, the totals, and per validation
    problem (``problems``, in the order validated) the problem itself and the final domain's
    executed plan."""
    start = top_domain_set(scores)
    outcomes = result.outcome.problems if result.outcome is not None else ()
    return {
        "schema": REPORT_SCHEMA,
        "task": task,
        "prior": prior,
        "method": result.method,
        "demos": list(demos),
        "validation_problems": list(validation),
        "scores": {str(e): round(u, 6) for e, u in sorted(scores.items())},
        "omega_top": [str(e) for e in start.sorted()],
        "priority_list": [str(e) for e in priority_list(scores, start)],
        "success": result.success,
        "omega": [str(e) for e in result.omega.sorted()],
        "domain_pddl": domain_to_pddl(result.domain),
        "evidence": {
            name: {
                "instances": ev.instances,
                "skipped": ev.skipped,
                "preconditions": sorted(map(str, ev.learned.preconditions)),
                "negative_preconditions": sorted(map(str, ev.learned.negative_preconditions)),
                "add_effects": sorted(map(str, ev.learned.add_effects)),
                "delete_effects": sorted(map(str, ev.learned.delete_effects)),
                "dropped_as_incidental": sorted(map(str, ev.dropped)),
                "dropped_negative_as_incidental": sorted(map(str, ev.dropped_negative)),
            }
            for name, ev in sorted(result.evidence.items())
        },
        "candidates": [
            {
                "index": c.index,
                "phase": c.phase,
                "change": c.change,
                "omega": [str(e) for e in c.omega.sorted()],
                "solved": c.solved,
                "total": c.total,
                "success": c.success,
                "queries": c.queries,
                "cached_queries": c.cached_queries,
                "task_planner_calls": c.task_planner_calls,
                "time_s": round(c.time_s, 4),
            }
            for c in result.trace
        ],
        "validation": [
            _validation_entry(name, problem, outcomes[i] if i < len(outcomes) else None)
            for i, (name, problem) in enumerate(zip(validation, problems, strict=False))
        ],
        "totals": {
            "candidates": len(result.trace),
            "queries": result.queries,
            "cached_queries": result.cached_queries,
            "task_planner_calls": result.task_planner_calls,
            "time_s": round(result.time_s, 4),
        },
    }


def _validation_entry(
    name: str, problem: TaskProblem, outcome: ProblemOutcome | None
) -> dict[str, Any]:
    return {
        "name": name,
        "problem": json.loads(problem_to_json(problem)),
        "success": outcome is not None and outcome.success,
        "reason": outcome.reason if outcome is not None else "not validated",
        "plan": [str(step) for step in outcome.plan] if outcome is not None else [],
    }


def report_json(value: Mapping[str, Any]) -> str:
    """``report`` as indented JSON text."""
    return json.dumps(value, indent=2, allow_nan=False) + "\n"
