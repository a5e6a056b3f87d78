"""``report.json`` of an inference run, owned by one type: :class:`InferenceReport`.

The report says what was searched (the prior's scores, ω_top, the priority list L), every
candidate tried with its outcome and costs, what was found (ω and the domain as PDDL), what the
demonstrations said about each action, and per validation problem the problem itself and the
final domain's executed plan. Where the vocabulary had no word for what the demonstrations show,
it lists the steps no atom explains (``gaps``), the predicates invented for them (``invented``,
with the plugin file of those the domain keeps, ``invented_plugin``), and when the search solved
nothing, why (``search_gap``); a report without them has none of these keys. ``dominfer infer``
writes it with :meth:`InferenceReport.to_json`; ``dominfer viz --inference`` reads it with
:meth:`InferenceReport.from_json`.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Any, TypeVar

from dominfer.errors import DominferError, InferenceError
from dominfer.inference.gaps import SearchGap, describe_gap
from dominfer.inference.invented_plugin import plugin_source
from dominfer.inference.invention import Invention
from dominfer.inference.scoring import Element, predicate, priority_list, top_domain_set
from dominfer.inference.search import Phase, SearchResult
from dominfer.logic.action import GroundAction
from dominfer.logic.atoms import Atom
from dominfer.logic.pddl_io import domain_to_pddl
from dominfer.logic.task_problem import TaskProblem
from dominfer.planning.execute import ProblemOutcome, Reason

REPORT_FORMAT = "dominfer.inference-report/2"
_REQUIRED = ("format", "domain_pddl", "scores", "omega", "candidates", "success")

T = TypeVar("T")


@dataclass(frozen=True)
class CandidateRecord:
    """One plan(D_ω, Q_v) call of the search (or one probe of a candidate)."""

    index: int
    phase: Phase
    change: str  # "+predicate:on", "-action:push", "start"
    omega: tuple[str, ...]
    solved: int
    total: int
    success: bool
    queries: int  # motion-planner queries issued
    cached_queries: int  # answered from the cache of identical queries
    task_planner_calls: int
    time_s: float


@dataclass(frozen=True)
class EvidenceRecord:
    """What the demonstrations said about one action, as learned for the final ω."""

    instances: int
    skipped: int
    preconditions: tuple[str, ...]
    negative_preconditions: tuple[str, ...]
    add_effects: tuple[str, ...]
    delete_effects: tuple[str, ...]
    dropped_as_incidental: tuple[str, ...] = ()
    dropped_negative_as_incidental: tuple[str, ...] = ()


@dataclass(frozen=True)
class ValidationRecord:
    """One validation problem and what the final domain did with it."""

    name: str
    problem: TaskProblem
    success: bool
    plan: tuple[GroundAction, ...]
    reason: Reason = Reason.NOT_VALIDATED
    detail: str = ""


@dataclass(frozen=True)
class GapRecord:
    """A step of a demonstration that no atom of the vocabulary explains."""

    demo: str
    step: int
    action: str
    kind: str  # unchanged, unplaced, unnamed (dominfer.inference.gaps.GapKind)
    objects: tuple[str, ...]
    detail: str
    start_ns: int
    end_ns: int

    def describe(self) -> str:
        """One line: the step and its action (or, between steps, when), what is missing."""
        return describe_gap(self.step, self.action, self.detail, self.start_ns, self.end_ns)


@dataclass(frozen=True)
class InventedRecord:
    """A predicate invented for the gaps: what it is, how well it separates the examples, its
    prior score, and whether the final ω keeps it."""

    name: str
    parameters: tuple[tuple[str, str], ...]
    description: str
    explains: tuple[str, ...]
    separation: float
    score: float
    kept: bool
    definition: Mapping[str, Any] = field(default_factory=dict)  # features, bounds, over


@dataclass(frozen=True)
class Totals:
    """The costs of the whole search."""

    candidates: int
    queries: int
    cached_queries: int
    task_planner_calls: int
    time_s: float

    @property
    def requested_queries(self) -> int:
        """Queries the TAMP checks asked for (issued + cached): the paper's measure."""
        return self.queries + self.cached_queries


@dataclass(frozen=True)
class InferenceReport:
    """Everything ``report.json`` holds."""

    task: str | None
    prior: str
    method: str
    demos: tuple[str, ...]
    validation_problems: tuple[str, ...]
    scores: Mapping[str, float]
    omega_top: tuple[str, ...]
    priority_list: tuple[str, ...]
    success: bool
    omega: tuple[str, ...]
    domain_pddl: str
    evidence: Mapping[str, EvidenceRecord]
    candidates: tuple[CandidateRecord, ...]
    totals: Totals
    validation: tuple[ValidationRecord, ...] | None = None  # None: the report has no field
    # The prior's model, for a prior that reads one (gat): folder ("default": the one shipped),
    # dataset, dataset_fingerprint, weights_sha256. Empty for the others.
    model: Mapping[str, str] = field(default_factory=dict)
    # (name, version) of the plugins (not dominfer's own) of the vocabulary it was inferred in
    plugins: tuple[tuple[str, str], ...] = ()
    gaps: tuple[GapRecord, ...] = ()  # the steps no atom of the vocabulary explains
    invented: tuple[InventedRecord, ...] = ()  # the predicates invented for them
    invented_plugin: str = ""  # the plugin file of those the final ω keeps ("" if none)
    # why no ω solved Q_v: the unstated goal predicates, the reasons (empty: it solved)
    search_gap: Mapping[str, Any] = field(default_factory=dict)
    source: str = field(default="", compare=False)  # the file it was read from, if any

    def __post_init__(self) -> None:
        object.__setattr__(self, "scores", MappingProxyType(dict(self.scores)))
        object.__setattr__(self, "evidence", MappingProxyType(dict(self.evidence)))
        object.__setattr__(self, "model", MappingProxyType(dict(self.model)))
        object.__setattr__(self, "search_gap", MappingProxyType(dict(self.search_gap)))

    @classmethod
    def from_search(
        cls,
        result: SearchResult,
        *,
        task: str | None,
        prior: str,
        scores: Mapping[Element, float],
        demos: Sequence[str],
        problems: Sequence[TaskProblem],
        model: Mapping[str, str] | None = None,
        plugins: Sequence[tuple[str, str]] = (),
        invention: Invention | None = None,
        search_gap: SearchGap | None = None,
    ) -> InferenceReport:
        """The report of a search ``result`` on the validation ``problems``, in their order
        (with the goals they were validated for), with the gaps and invented predicates of
        ``invention`` and, when nothing solved Q_v, ``search_gap``."""
        start = top_domain_set(scores)
        found = invention or Invention((), ())
        kept = [c for c in found.candidates if c.name in result.omega.predicates]
        outcomes = result.outcome.problems if result.outcome is not None else ()
        return cls(
            task=task,
            prior=prior,
            method=result.method,
            demos=tuple(demos),
            validation_problems=tuple(p.name for p in problems),
            scores={str(e): round(u, 6) for e, u in sorted(scores.items())},
            omega_top=tuple(str(e) for e in start.sorted()),
            priority_list=tuple(str(e) for e in priority_list(scores, start)),
            success=result.success,
            omega=tuple(str(e) for e in result.omega.sorted()),
            domain_pddl=domain_to_pddl(result.domain),
            evidence={
                name: EvidenceRecord(
                    ev.instances,
                    ev.skipped,
                    _strs(ev.learned.preconditions),
                    _strs(ev.learned.negative_preconditions),
                    _strs(ev.learned.add_effects),
                    _strs(ev.learned.delete_effects),
                    _strs(ev.dropped),
                    _strs(ev.dropped_negative),
                )
                for name, ev in sorted(result.evidence.items())
            },
            candidates=tuple(
                CandidateRecord(
                    c.index,
                    c.phase,
                    c.change,
                    tuple(str(e) for e in c.omega.sorted()),
                    c.solved,
                    c.total,
                    c.success,
                    c.queries,
                    c.cached_queries,
                    c.task_planner_calls,
                    round(c.time_s, 4),
                )
                for c in result.trace
            ),
            totals=Totals(
                len(result.trace),
                result.queries,
                result.cached_queries,
                result.task_planner_calls,
                round(result.time_s, 4),
            ),
            validation=tuple(
                _validation(problem, outcomes[i] if i < len(outcomes) else None)
                for i, problem in enumerate(problems)
            ),
            model=dict(model or {}),
            plugins=tuple(plugins),
            gaps=tuple(
                GapRecord(
                    g.source,
                    g.step,
                    g.action,
                    str(g.kind),
                    g.objects,
                    g.detail,
                    g.start_ns,
                    g.end_ns,
                )
                for g in found.gaps
            ),
            invented=tuple(
                InventedRecord(
                    c.name,
                    c.parameters,
                    c.description(),
                    c.explains,
                    round(c.separation, 6),
                    round(scores.get(predicate(c.name), 0.0), 6),
                    c in kept,
                    {k: c.to_value()[k] for k in ("over", "literals", "margin", "rests")},
                )
                for c in found.candidates
            ),
            invented_plugin=plugin_source(kept, task=task, demos=demos) if kept else "",
            search_gap={} if search_gap is None else search_gap.to_value(),
        )

    # --- JSON ---------------------------------------------------------------------------------

    def to_value(self) -> dict[str, Any]:
        """The report as a JSON value."""
        value: dict[str, Any] = {
            "format": REPORT_FORMAT,
            "task": self.task,
            "prior": self.prior,
            "method": self.method,
            "demos": list(self.demos),
            "validation_problems": list(self.validation_problems),
            "scores": dict(self.scores),
            "omega_top": list(self.omega_top),
            "priority_list": list(self.priority_list),
            "success": self.success,
            "omega": list(self.omega),
            "domain_pddl": self.domain_pddl,
            "evidence": {
                name: {k: list(v) if isinstance(v, tuple) else v for k, v in vars(ev).items()}
                for name, ev in self.evidence.items()
            },
            "candidates": [
                {**vars(c), "phase": str(c.phase), "omega": list(c.omega)} for c in self.candidates
            ],
            "totals": {**vars(self.totals), "requested_queries": self.totals.requested_queries},
        }
        if self.model:
            value["model"] = dict(self.model)
        if self.plugins:
            value["plugins"] = [list(p) for p in self.plugins]
        if self.gaps:
            value["gaps"] = [{**vars(g), "objects": list(g.objects)} for g in self.gaps]
        if self.invented:
            value["invented"] = [
                {
                    **vars(c),
                    "parameters": [list(p) for p in c.parameters],
                    "explains": list(c.explains),
                    "definition": dict(c.definition),
                }
                for c in self.invented
            ]
        if self.invented_plugin:
            value["invented_plugin"] = self.invented_plugin
        if self.search_gap:
            value["search_gap"] = dict(self.search_gap)
        if self.validation is not None:
            value["validation"] = [
                {
                    "name": v.name,
                    "problem": json.loads(v.problem.to_json()),
                    "success": v.success,
                    "reason": str(v.reason),
                    "detail": v.detail,
                    "plan": [str(step) for step in v.plan],
                }
                for v in self.validation
            ]
        return value

    def to_json(self) -> str:
        """The report as indented JSON text."""
        return json.dumps(self.to_value(), indent=2, allow_nan=False) + "\n"

    @classmethod
    def from_json(cls, text: str, source: str = "<report>") -> InferenceReport:
        """A report from its JSON text; :class:`InferenceError` names ``source`` and the field."""
        try:
            data = json.loads(text)
        except json.JSONDecodeError as exc:
            raise InferenceError(
                f"not JSON (line {exc.lineno}, column {exc.colno}: {exc.msg})",
                file=source,
                hint="give the report.json that `dominfer infer --out DIR` wrote",
            ) from None
        except RecursionError:
            raise InferenceError("JSON nested too deeply", file=source) from None
        return cls.from_value(data, source)

    @classmethod
    def read(cls, path: str | Path) -> InferenceReport:
        """The report in file ``path``."""
        try:
            text = Path(path).read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError) as exc:
            reason = exc.strerror if isinstance(exc, OSError) else str(exc)
            raise InferenceError(f"cannot read the inference report: {reason}", file=path) from None
        return cls.from_json(text, str(path))

    @classmethod
    def from_value(cls, data: Any, source: str = "<report>") -> InferenceReport:
        """A report from its JSON value."""
        if not isinstance(data, dict):
            raise InferenceError(f"expected a JSON object, got {type(data).__name__}", file=source)
        missing = [k for k in _REQUIRED if k not in data]
        if missing:
            raise InferenceError(
                f"not an inference report: missing {', '.join(missing)}", file=source
            )
        if data["format"] != REPORT_FORMAT:
            raise InferenceError(
                f"format {data['format']!r} is not {REPORT_FORMAT!r}",
                file=source,
                hint="written by another dominfer version? run `dominfer infer` again",
            )
        r = _Reader(data, source)
        scores = r.get("scores", dict)
        if not all(_finite(v) for v in scores.values()):
            raise InferenceError("'scores' must map elements to numbers", file=source)
        raw_validation = data.get("validation")
        if raw_validation is not None and not isinstance(raw_validation, list):
            raise InferenceError("'validation' must be a list", file=source, field="validation")
        evidence = r.get("evidence", dict, {})
        return cls(
            task=r.optional("task", str),
            prior=r.get("prior", str, ""),
            method=r.get("method", str, ""),
            demos=tuple(r.strings("demos")),
            validation_problems=tuple(r.strings("validation_problems")),
            scores={str(k): float(v) for k, v in scores.items()},
            omega_top=tuple(r.strings("omega_top")),
            priority_list=tuple(r.strings("priority_list")),
            success=r.get("success", bool),
            omega=tuple(r.strings("omega")),
            domain_pddl=r.get("domain_pddl", str),
            evidence={
                str(name): r.record(EvidenceRecord, value, f"evidence.{name}", _evidence)
                for name, value in evidence.items()
            },
            candidates=tuple(
                r.record(CandidateRecord, c, f"candidates[{i}]", _candidate)
                for i, c in enumerate(r.get("candidates", list))
            ),
            totals=r.record(Totals, data.get("totals", {}), "totals", _totals),
            model={str(k): str(v) for k, v in r.get("model", dict, {}).items()},
            plugins=tuple((str(n), str(v)) for n, v in r.get("plugins", list, [])),
            gaps=tuple(
                r.record(GapRecord, g, f"gaps[{i}]", _gap)
                for i, g in enumerate(r.get("gaps", list, []))
            ),
            invented=tuple(
                r.record(InventedRecord, c, f"invented[{i}]", _invented)
                for i, c in enumerate(r.get("invented", list, []))
            ),
            invented_plugin=r.get("invented_plugin", str, ""),
            search_gap=r.get("search_gap", dict, {}),
            validation=None
            if raw_validation is None
            else tuple(
                _validation_entry(e, source, f"validation[{i}]")
                for i, e in enumerate(raw_validation)
            ),
            source=source,
        )


def _strs(items: Any) -> tuple[str, ...]:
    return tuple(sorted(map(str, items)))


def _finite(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)


def _validation(problem: TaskProblem, outcome: ProblemOutcome | None) -> ValidationRecord:
    if outcome is None:
        return ValidationRecord(problem.name, problem, False, ())
    return ValidationRecord(
        problem.name, problem, outcome.success, outcome.plan, outcome.reason, outcome.detail
    )


class _Reader:
    """Typed access to the fields of a report's JSON value, with errors that name the field."""

    def __init__(self, data: Mapping[str, Any], source: str) -> None:
        self.data = data
        self.source = source

    def get(self, key: str, kind: type[T], default: T | None = None) -> T:
        value = self.data.get(key, default)
        if not isinstance(value, kind) or (kind is not bool and isinstance(value, bool)):
            raise InferenceError(
                f"'{key}' must be {kind.__name__}, got {type(value).__name__}",
                file=self.source,
                field=key,
            )
        return value

    def optional(self, key: str, kind: type[T]) -> T | None:
        return None if self.data.get(key) is None else self.get(key, kind)

    def strings(self, key: str) -> list[str]:
        values = self.get(key, list, [])
        if not all(isinstance(v, str) for v in values):
            raise InferenceError(f"'{key}' must be a list of strings", file=self.source, field=key)
        return values

    def record(self, kind: type[T], value: Any, where: str, build: Callable[[Any], T]) -> T:
        if not isinstance(value, dict):
            raise InferenceError(
                f"expected a JSON object, got {type(value).__name__}", file=self.source, field=where
            )
        try:
            return build(value)
        except (KeyError, TypeError, ValueError) as exc:
            raise InferenceError(
                f"not a valid {kind.__name__}: {exc!r}", file=self.source, field=where
            ) from None


def _candidate(c: Mapping[str, Any]) -> CandidateRecord:
    return CandidateRecord(
        int(c["index"]),
        Phase(c["phase"]),
        str(c["change"]),
        tuple(map(str, c["omega"])),
        int(c["solved"]),
        int(c["total"]),
        bool(c["success"]),
        int(c["queries"]),
        int(c["cached_queries"]),
        int(c["task_planner_calls"]),
        float(c["time_s"]),
    )


def _evidence(e: Mapping[str, Any]) -> EvidenceRecord:
    return EvidenceRecord(
        int(e["instances"]),
        int(e["skipped"]),
        *(
            tuple(map(str, e.get(k, ())))
            for k in (
                "preconditions",
                "negative_preconditions",
                "add_effects",
                "delete_effects",
                "dropped_as_incidental",
                "dropped_negative_as_incidental",
            )
        ),
    )


def _gap(g: Mapping[str, Any]) -> GapRecord:
    return GapRecord(
        str(g["demo"]),
        int(g["step"]),
        str(g["action"]),
        str(g["kind"]),
        tuple(map(str, g["objects"])),
        str(g.get("detail", "")),
        int(g.get("start_ns", 0)),
        int(g.get("end_ns", 0)),
    )


def _invented(c: Mapping[str, Any]) -> InventedRecord:
    return InventedRecord(
        str(c["name"]),
        tuple((str(n), str(t)) for n, t in c["parameters"]),
        str(c.get("description", "")),
        tuple(map(str, c.get("explains", ()))),
        float(c["separation"]),
        float(c["score"]),
        bool(c["kept"]),
        dict(c.get("definition", {})),
    )


def _totals(t: Mapping[str, Any]) -> Totals:
    return Totals(
        int(t.get("candidates", 0)),
        int(t.get("queries", 0)),
        int(t.get("cached_queries", 0)),
        int(t.get("task_planner_calls", 0)),
        float(t.get("time_s", 0.0)),
    )


def _validation_entry(entry: Any, source: str, where: str) -> ValidationRecord:
    if not isinstance(entry, dict):
        raise InferenceError(
            f"expected a JSON object, got {type(entry).__name__}", file=source, field=where
        )
    missing = [k for k in ("name", "problem", "success", "plan") if k not in entry]
    if missing:
        raise InferenceError(f"missing key(s) {', '.join(missing)}", file=source, field=where)
    name, success, plan = entry["name"], entry["success"], entry["plan"]
    if not isinstance(name, str) or not isinstance(success, bool) or not isinstance(plan, list):
        raise InferenceError(
            "'name' must be a string, 'success' true/false, 'plan' a list", file=source, field=where
        )
    try:
        problem = TaskProblem.from_value(entry["problem"], f"{source}: {where}.problem")
    except DominferError as exc:
        raise InferenceError(str(exc), file=source, field=f"{where}.problem") from None
    steps = tuple(_step(s, source, f"{where}.plan[{i}]") for i, s in enumerate(plan))
    try:
        reason = Reason(entry.get("reason", Reason.NOT_VALIDATED))
    except ValueError:
        raise InferenceError(
            f"unknown reason {entry.get('reason')!r}",
            file=source,
            field=f"{where}.reason",
            hint=f"known: {', '.join(map(str, Reason))}",
        ) from None
    detail = entry.get("detail", "")
    return ValidationRecord(
        name, problem, success, steps, reason, detail if isinstance(detail, str) else ""
    )


def _step(text: object, source: str, where: str) -> GroundAction:
    """A plan step written ``stack(a,b)`` as a ground action."""
    if isinstance(text, str) and text.strip():
        try:
            atom = Atom.parse(text)
            return GroundAction(atom.predicate, atom.objects)
        except DominferError as exc:
            raise InferenceError(
                f"cannot read plan step {text!r}: {exc}", file=source, field=where
            ) from None
    raise InferenceError(
        f"a plan step must be a string like 'stack(a,b)', got {text!r}", file=source, field=where
    )
