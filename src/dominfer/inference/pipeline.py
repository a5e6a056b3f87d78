"""``infer(demos, InferConfig)``: the one library entry point of domain inference.

It ingests the demonstrations (or takes them ingested), scores the vocabulary with a prior, draws
or takes the validation problems Q_v, runs the domain search with plan(D, Q_v) in simulation, and
returns the domain with its :class:`~dominfer.inference.report.InferenceReport`. The CLI, the
benchmarks and the tests all call it.

It also reports where the vocabulary has no word for what the demonstrations show
(:mod:`dominfer.inference.gaps`); with ``InferConfig.invent`` it invents candidate predicates for
those steps (:mod:`dominfer.inference.invention`), adds them to the search's elements with their
prior, and lets the search keep the fewest that solve Q_v; a validation goal the vocabulary
cannot state is then read off the problem's goal scene (:mod:`dominfer.inference.scene_goals`).
Without gaps, or without ``invent``, the search runs exactly as before.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Literal

from dominfer.atomic import atomic_folder
from dominfer.errors import InferenceError
from dominfer.inference.evidence import evidence_ranks
from dominfer.inference.gaps import find_gaps, search_gap
from dominfer.inference.invented_plugin import PLUGIN_FILE
from dominfer.inference.invention import InventConfig, Invention, invent, with_predicates
from dominfer.inference.operators import LearnConfig
from dominfer.inference.priors import (
    PRIORS,
    DemoStates,
    GatPrior,
    PriorQuery,
    ProblemStates,
    make_prior,
)
from dominfer.inference.report import InferenceReport
from dominfer.inference.scene_goals import SceneGoals, goal_scenes
from dominfer.inference.scoring import Element
from dominfer.inference.search import SEARCHES, Candidate, SearchResult, run_search
from dominfer.inference.validation import (
    ValidationSource,
    sample_validation,
    setting_differences,
    setting_from_scenes,
)
from dominfer.ingest.pipeline import IngestConfig, IngestResult, ingest
from dominfer.logic.domain import Domain
from dominfer.logic.layout import DEFAULT_SETTING
from dominfer.logic.pddl_io import domain_to_pddl
from dominfer.logic.scene import SceneArrays
from dominfer.logic.task_problem import TaskProblem
from dominfer.logic.vocabulary import Vocabulary
from dominfer.planning.execute import TampConfig
from dominfer.planning.tamp import TampValidator

Demo = str | Path | IngestResult

DOMAIN_FILE = "domain.pddl"
REPORT_FILE = "report.json"
"""What :meth:`InferenceResult.write` puts in its folder."""


@dataclass(frozen=True)
class InferConfig:
    """How a domain is inferred from demonstrations."""

    # The domain search: "ours" (Algorithm 1), "rib", "contraction" or "hill-climbing".
    search: str = "ours"
    # Where the scores u_p, u_a come from: "gat" (the learned estimators), "uniform" or
    # "oracle" (see dominfer.inference.priors). gat is the default: measured leave-one-task-out
    # (benchmarks/bench_estimator.py), its search requests fewer motion-planner queries than
    # uniform's on all 12 tasks, with the same fresh-problem success.
    prior: str = "gat"
    # The gat prior's model folder (model.safetensors, config.json); None: the model that ships
    # with dominfer. Only the gat prior reads a model.
    model: Path | None = None
    # The task; None takes it from the demonstrations' scene metadata (they must agree).
    task: str | None = None
    # Validation problems Q_v; empty: sample `validation` of them from the task's sampler.
    problems: tuple[TaskProblem, ...] = ()
    # How many validation problems to sample, and their object counts (cycled).
    validation: int = 3
    objects: tuple[int, ...] = (3,)
    # Sample them in the demonstrations' own setting (their table's size, their objects'
    # sizes: dominfer.inference.validation.setting_from_scenes) instead of the simulator's.
    validation_from_scene: bool = False
    # Seed of the search (rib's random orders) and of the skills; the sampled validation
    # problems take seeds from 1000 + seed on, away from the demonstrations' small seeds.
    seed: int = 0
    # Claims of a candidate beyond a tighter domain probed in simulation per validation problem
    # before it is accepted (0: none, as the paper's Algorithm 1).
    probes: int = 3
    # How plan(D, Q_v) runs: fidelity, time limits, replanning (its seed is replaced by `seed`).
    tamp: TampConfig = field(default_factory=TampConfig)
    # How preconditions and effects are read off the demonstrations (negative preconditions,
    # noise-tolerant support, implied preconditions; see dominfer.inference.operators).
    learn: LearnConfig = field(default_factory=LearnConfig)
    # How demonstrations given as files are ingested.
    ingest: IngestConfig = field(default_factory=IngestConfig)
    # Invent predicates for the steps no atom of the vocabulary explains, and let the search
    # keep the fewest that make the domain solve Q_v (dominfer.inference.invention). Off: the
    # gaps are reported, nothing is invented.
    invent: bool = False
    # How candidates are made and scored.
    invention: InventConfig = field(default_factory=InventConfig)
    # (validation problem name, goal scene): the configuration a problem should end in, one
    # time step (of a longer scene, the last). A goal the vocabulary cannot state is read off
    # it with the invented predicates (dominfer.inference.scene_goals).
    goal_scenes: tuple[tuple[str, SceneArrays], ...] = ()

    def __post_init__(self) -> None:
        if self.search not in SEARCHES:
            raise InferenceError(
                f"unknown search method {self.search!r}", hint=f"known: {', '.join(SEARCHES)}"
            )
        if self.prior not in PRIORS:
            raise InferenceError(
                f"unknown prior {self.prior!r}", hint=f"known: {', '.join(sorted(PRIORS))}"
            )
        if self.model is not None and self.prior != "gat":
            raise InferenceError(
                f"a model was given ({self.model}) but the {self.prior} prior reads none",
                hint="use the gat prior with it (--prior gat), or drop the model",
            )
        if not self.problems and (self.validation < 1 or not self.objects):
            raise InferenceError("need at least one validation problem and one object number")
        if self.problems and self.validation_from_scene:
            raise InferenceError(
                "validation problems were given and also asked to be sampled from the scene",
                hint="give problem files (--problem) or --validation-from-scene, not both",
            )
        if self.probes < 0:
            raise InferenceError(f"probes must be >= 0, got {self.probes}")
        object.__setattr__(self, "problems", tuple(self.problems))
        object.__setattr__(self, "objects", tuple(self.objects))
        object.__setattr__(self, "goal_scenes", tuple((str(n), s) for n, s in self.goal_scenes))
        if self.model is not None:
            object.__setattr__(self, "model", Path(self.model))


@dataclass(frozen=True)
class InferenceResult:
    """An inferred domain, how it was found, and its report."""

    task: str | None
    demos: tuple[IngestResult, ...]
    problems: tuple[TaskProblem, ...]  # Q_v, in the order validated
    scores: dict[Element, float]
    search: SearchResult
    report: InferenceReport
    validation: ValidationSource  # where Q_v came from
    # the gaps found and the predicates invented for them (none: nothing invented)
    invention: Invention = field(default_factory=lambda: Invention((), ()))

    @property
    def domain(self) -> Domain:
        """D_ω of the final ω."""
        return self.search.domain

    @property
    def success(self) -> bool:
        """True when the domain solved every validation problem in simulation."""
        return self.search.success

    def write(self, out: str | Path) -> tuple[Path, ...]:
        """Write ``domain.pddl`` and ``report.json`` into folder ``out``, together
        (:func:`~dominfer.atomic.atomic_folder`: a failure leaves the previous pair as it was,
        never a new domain beside an old report), and ``invented.py``, the plugin of the
        invented predicates the domain keeps, when it keeps some; their paths."""
        folder = Path(out)
        texts = {DOMAIN_FILE: domain_to_pddl(self.domain), REPORT_FILE: self.report.to_json()}
        if self.report.invented_plugin:
            texts[PLUGIN_FILE] = self.report.invented_plugin
        with atomic_folder(folder, texts) as stage:
            for name, text in texts.items():
                (stage / name).write_text(text, encoding="utf-8")
        return tuple(folder / name for name in texts)


def infer(
    demos: Sequence[Demo],
    config: InferConfig | None = None,
    *,
    vocabulary: Vocabulary | None = None,
    on_demo: Callable[[IngestResult], None] | None = None,
    on_candidate: Callable[[Candidate], None] | None = None,
    on_validation: Callable[[ValidationSource], None] | None = None,
    on_model: Callable[[dict[str, str]], None] | None = None,
) -> InferenceResult:
    """Infer a domain from ``demos`` (MCAP logs, or their :class:`IngestResult`).

    The gat prior's model is loaded before anything else (a bad model folder stops here); a
    demonstration in which no action is found stops with why (see
    :meth:`~dominfer.ingest.IngestResult.require_actions`), before the search. ``on_demo``,
    ``on_validation`` (where Q_v comes from), ``on_model`` (the gat prior's model, as
    ``report.json`` records it) and ``on_candidate`` report progress.
    """
    cfg = config or InferConfig()
    vocab = vocabulary or Vocabulary.default()
    if not demos:
        raise InferenceError("no demonstrations given", hint="give at least one demo log")
    prior = make_prior(cfg.prior, cfg.model)
    model = prior.model_record(vocab) if isinstance(prior, GatPrior) else {}
    if model and on_model is not None:
        on_model(model)
    ingested = []
    for demo in demos:
        result = demo if isinstance(demo, IngestResult) else ingest(demo, cfg.ingest, vocab)
        ingested.append(result)
        if on_demo is not None:
            on_demo(result)
        result.require_actions()
    task = cfg.task or _task_of(ingested)
    problems, source = _validation(cfg, task, ingested)
    if on_validation is not None:
        on_validation(source)
    gaps = find_gaps(ingested, vocab)
    invention = invent(ingested, gaps, vocab, cfg.invention) if cfg.invent else Invention(gaps, ())
    search_vocab, searched = vocab, ingested
    if invention.candidates:
        search_vocab = invention.vocabulary(vocab)
        searched = [with_predicates(r, invention.specs(), vocab) for r in ingested]
    steps = [step for r in ingested for step in r.trajectory.steps]
    query = PriorQuery(
        task,
        tuple(_states(r) for r in ingested),
        tuple(
            ProblemStates(
                tuple((o.name, o.type) for o in p.objects), p.initial_state(vocab), p.goal
            )
            for p in problems
        ),
        evidence_ranks(vocab, steps, [p.goal for p in problems]),
    )
    scores = prior.scores(vocab, query)
    scores.update(invention.scores)
    goals = None
    if invention.candidates and cfg.goal_scenes:
        invented = Vocabulary(vocab.types, invention.specs(), ())
        goals = SceneGoals.read(problems, goal_scenes(cfg.goal_scenes), vocab, invented)
    tamp = replace(cfg.tamp, seed=cfg.seed)
    with TampValidator(problems, search_vocab, tamp, goals=goals) as validator:
        found = run_search(
            cfg.search,
            search_vocab,
            [step for r in searched for step in r.trajectory.steps],
            validator,
            scores,
            cfg.seed,
            on_candidate,
            cfg.probes,
            cfg.learn,
        )
        validated = [validator.problem_for(found.domain, p) for p in problems]
    reasons = [p.describe() for p in found.outcome.problems] if found.outcome else []
    report = InferenceReport.from_search(
        found,
        task=task,
        prior=cfg.prior,
        scores=scores,
        demos=[r.trajectory.source for r in ingested],
        problems=validated,
        model=model,
        plugins=vocab.plugins(),
        invention=invention,
        search_gap=None if found.success else search_gap(problems, search_vocab, reasons),
    )
    return InferenceResult(
        task, tuple(searched), tuple(problems), scores, found, report, source, invention
    )


def _validation(
    cfg: InferConfig, task: str | None, demos: Sequence[IngestResult]
) -> tuple[tuple[TaskProblem, ...], ValidationSource]:
    """Q_v (given, or sampled in the simulator's or the demonstrations' setting) and where it
    came from."""
    scene = setting_from_scenes([r.log.scene for r in demos])
    if cfg.problems:
        problems = cfg.problems
        kind: Literal["given", "sampled", "scene"] = "given"
        setting = DEFAULT_SETTING
    elif task is None:
        raise InferenceError(
            "the demonstrations name no task, so no validation problems can be sampled",
            hint="name the task (--task) or give validation problems (--problem FILE)",
        )
    else:
        kind = "scene" if cfg.validation_from_scene else "sampled"
        setting = scene if cfg.validation_from_scene else DEFAULT_SETTING
        problems = sample_validation(
            task, cfg.validation, cfg.objects, seed=1000 + cfg.seed, setting=setting
        )
    differences = setting_differences(scene, problems)
    return problems, ValidationSource(kind, len(problems), task, setting, differences)


def _task_of(demos: Sequence[IngestResult]) -> str | None:
    tasks = {r.log.scene.task for r in demos if r.log.scene.task}
    if len(tasks) > 1:
        raise InferenceError(
            f"the demonstrations show different tasks: {', '.join(sorted(tasks))}",
            hint="infer one task at a time, or name it (--task)",
        )
    return tasks.pop() if tasks else None


def _states(result: IngestResult) -> DemoStates:
    objects = tuple((o.name, o.type) for o in result.log.scene.objects)
    trajectory = result.trajectory
    return DemoStates(
        objects, trajectory.initial_state, trajectory.final_state, tuple(trajectory.steps)
    )
