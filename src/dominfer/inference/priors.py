"""Priors: where the domain search takes its scores u_p, u_a from.

- ``uniform``: every element 0.5; the search knows nothing and orders L by the evidence alone.
- ``oracle``: scores read off the task's hand-written reference domain: for tests and as the best
  case of a prior, never for a real task.
- ``gat``: the learned graph-attention estimators (:mod:`dominfer.models`), by default the model
  that ships with dominfer; see :class:`GatPrior`.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import TYPE_CHECKING, Protocol

from dominfer.errors import InferenceError, UnknownNameError
from dominfer.inference.evidence import DEMONSTRATED, EFFECT, GOAL, NONE, PRECONDITION
from dominfer.inference.operators import Transition
from dominfer.inference.scoring import Element, action, predicate
from dominfer.logic.action import State
from dominfer.logic.action_names import skill_name
from dominfer.logic.domain import Domain
from dominfer.logic.vocabulary import Vocabulary

if TYPE_CHECKING:
    from dominfer.models.trained import TrainedEstimator


@dataclass(frozen=True)
class DemoStates:
    """What a prior may read of one demonstration: its objects, first and last logical state,
    and its steps (each an action with the states around it; empty where not known)."""

    objects: tuple[tuple[str, str], ...]  # (name, type)
    initial: State
    final: State
    steps: tuple[Transition, ...] = ()


@dataclass(frozen=True)
class ProblemStates:
    """What a prior may read of one problem of the task (a validation problem): its objects,
    initial logical state and goal."""

    objects: tuple[tuple[str, str], ...]  # (name, type)
    initial: State
    goal: State


@dataclass(frozen=True)
class PriorQuery:
    """What a prior scores a task from: its name (when known), its demonstrations, and the
    problems of the task the search validates on."""

    task: str | None
    demos: tuple[DemoStates, ...] = ()
    problems: tuple[ProblemStates, ...] = ()
    # The evidence the demonstrations and the goals give each element (tier, density: see
    # dominfer.inference.evidence); empty when not computed.
    evidence: Mapping[Element, tuple[int, float]] = field(default_factory=dict)


class Prior(Protocol):
    """Scores every predicate and action of the vocabulary for a task."""

    name: str

    def scores(self, vocabulary: Vocabulary, query: PriorQuery) -> dict[Element, float]:
        """u_e ∈ [0, 1] for every element e of P ∪ A."""
        ...


def _all(vocabulary: Vocabulary) -> list[Element]:
    return [*map(predicate, vocabulary.predicate_names), *map(action, vocabulary.action_names)]


class UniformPrior:
    """Every element scores 0.5: ω_top is empty and L runs through P ∪ A by name."""

    name = "uniform"

    def scores(self, vocabulary: Vocabulary, query: PriorQuery) -> dict[Element, float]:
        """0.5 for every element."""
        return dict.fromkeys(_all(vocabulary), 0.5)


class OraclePrior:
    """Scores from a reference domain: ``high`` for its predicates and actions, ``low`` otherwise.

    An action ``skill__variant`` of a reference domain counts as the vocabulary's ``skill``.
    """

    name = "oracle"

    def __init__(
        self,
        reference: Callable[[str], Domain] | None = None,
        high: float = 0.9,
        low: float = 0.1,
    ) -> None:
        self._reference = reference
        self.high = high
        self.low = low

    def scores(self, vocabulary: Vocabulary, query: PriorQuery) -> dict[Element, float]:
        """``high`` for the elements of the task's reference domain, ``low`` for the others."""
        if query.task is None:
            raise InferenceError(
                "the oracle prior needs the task", hint="name it (--task) or use another prior"
            )
        domain = self._domain(query.task)
        wanted = {predicate(p) for p in domain.predicate_names}
        wanted |= {action(skill_name(a)) for a in domain.action_names}
        return {e: self.high if e in wanted else self.low for e in _all(vocabulary)}

    def _domain(self, task: str) -> Domain:
        if self._reference is not None:
            return self._reference(task)
        from dominfer.logic.tasks import task as find_task  # the oracle needs the simulator's tasks

        return find_task(task).reference_domain()


class GatPrior:
    """Scores from the learned predicate and action estimators (Huang et al.).

    The estimators read (initial state, goal) pairs of the task: every validation problem, and
    every demonstration, whose goal is its final state restricted to the predicates the
    validation goals are stated in (the final state's other atoms — ``near``, ``touching`` —
    are what the demonstration happened to leave, not what it was asked; without validation
    problems, the atoms the demonstration made true). u_e is the mean over those pairs. The
    element estimators (the shipped model's kind) also read every demonstration's steps, and
    score any vocabulary whose types descend from the generic types (a plugin's predicates and
    actions included); the paper's estimator scores the vocabulary it was trained on only.

    With the query's evidence (``use_evidence``, the default), the network decides what joins
    ω_top, but not what the demonstrations rule in or out. Trained on eight or nine tasks, it is
    confidently wrong on a task unlike them (leave-one-task-out: it reads a held-out stacking
    task as sorting and scores the demonstrated ``stack`` 0.0), so the score of an element is
    bounded by its evidence tier (:mod:`dominfer.inference.evidence`):

    - a predicate a validation goal states is needed (no domain without it can state Q_v):
      at least :attr:`CERTAIN`;
    - a demonstrated action, a predicate some demonstrated action changes, or one that held
      before every instance of one: at least :attr:`FLOORS` of its tier, all below 1/2, so the
      priority list L still runs through them in the uniform prior's order where the network
      does not claim them;
    - an element the demonstrations give no evidence for (an action never demonstrated, a
      predicate no demonstrated action needs or changes and no goal states) adds nothing to a
      domain learned from them: at most :attr:`USELESS`, whatever the network says. A predicate
      the demonstrations never saw true while some of its atoms went unobserved is not such an
      element (:data:`~dominfer.inference.evidence.UNOBSERVED`): the network's score stands;
    - a nullary predicate that every instance of a demonstrated action needs and uses up (a
      resource: ``hand_empty`` for ``pick``) is needed: at least :attr:`CERTAIN`. Without it
      the domain lets the action repeat where the world refuses (a pick while holding), and
      the search's probes refute every domain that lacks it. The labels the network learned
      from do not say so: the paper's greedy removal (in name order, without probes) drops it
      on seven of the nine basic tasks, for a predicate later in name order stands in for it on
      the one problem labelled;
    - the other preconditions that such an action uses up on its arguments (``on_table(o)``
      for ``pick(o)``) are those stand-ins: at most the floor of an effect, whatever the
      network learned from those labels, so they go through L in the evidence's order.

    Leave-one-task-out on the 12 tasks (``benchmarks/bench_estimator.py``, README "Learned
    prior"), the last two bounds take the search from 1123 requested motion-planner queries
    to 881, and no task needs more with them than without.

    Args:
        model: the model folder (``model.safetensors`` and ``config.json``); None for the model
            that ships with dominfer.
        use_evidence: bound the scores by the query's evidence (above); False: the network's
            scores as they are.
    """

    CERTAIN = 0.99
    FLOORS: Mapping[int, float] = MappingProxyType(
        {DEMONSTRATED: 0.45, EFFECT: 0.3, PRECONDITION: 0.2}
    )
    USELESS = 0.01

    name = "gat"

    def __init__(self, model: str | Path | None = None, use_evidence: bool = True) -> None:
        self.model = None if model is None else Path(model)
        self.use_evidence = use_evidence
        self._loaded: dict[str, TrainedEstimator] = {}

    def estimator(self, vocabulary: Vocabulary) -> TrainedEstimator:
        """The estimator, loaded once per vocabulary (and refused for a vocabulary it cannot
        score)."""
        from dominfer.models.trained import load_estimator

        key = vocabulary.fingerprint()
        if key not in self._loaded:
            self._loaded[key] = load_estimator(self.model, vocabulary)
        return self._loaded[key]

    def model_record(self, vocabulary: Vocabulary) -> dict[str, str]:
        """Which model scored: its folder ("default" for the one shipped), the dataset version
        it was trained on and that version's fingerprint, and its weights' SHA-256 (what
        ``report.json`` records under ``model``)."""
        card = self.estimator(vocabulary).card
        return {
            "folder": "default" if self.model is None else str(self.model),
            "dataset": "" if card.dataset is None else str(card.dataset),
            "dataset_fingerprint": "" if card.dataset is None else card.dataset.fingerprint,
            "weights_sha256": card.weights_sha256,
        }

    def network_scores(self, vocabulary: Vocabulary, query: PriorQuery) -> dict[Element, float]:
        """The mean calibrated u_e of the network over the query's problems and demonstrations."""
        from dominfer.datasets.element_graphs import DemoTrace

        estimator = self.estimator(vocabulary)
        # a goal atom of a predicate the vocabulary lacks (read off a goal scene with invented
        # predicates) is nothing the network can read
        known = set(vocabulary.predicate_names)
        goals = [frozenset(a for a in p.goal if a.predicate in known) for p in query.problems]
        goal_predicates = {a.predicate for goal in goals for a in goal}
        pairs = [(p.objects, p.initial, g) for p, g in zip(query.problems, goals, strict=True)]
        pairs += [(d.objects, d.initial, demo_goal(d, goal_predicates)) for d in query.demos]
        if not pairs:
            raise InferenceError(
                "the gat prior scores a task from its demonstrations or validation problems, "
                "and the query has neither"
            )
        traces = [DemoTrace(d.objects, d.steps) for d in query.demos if d.steps]
        u_p, u_a = estimator.probabilities(estimator.graphs(vocabulary, pairs, traces))
        names_p, names_a = vocabulary.predicate_names, vocabulary.action_names
        scores = {predicate(n): float(u) for n, u in zip(names_p, u_p.mean(0), strict=True)}
        scores.update({action(n): float(u) for n, u in zip(names_a, u_a.mean(0), strict=True)})
        return scores

    def scores(self, vocabulary: Vocabulary, query: PriorQuery) -> dict[Element, float]:
        """The network's scores, bounded by the query's evidence (class docstring)."""
        scores = self.network_scores(vocabulary, query)
        if not self.use_evidence:
            return scores
        resources, stand_ins = consumed_preconditions(query.demos)
        for name in resources:
            if predicate(name) in scores:
                scores[predicate(name)] = max(scores[predicate(name)], self.CERTAIN)
        for name in stand_ins:
            e = predicate(name)
            if e in scores and query.evidence.get(e, (NONE, 0.0))[0] != GOAL:
                scores[e] = min(scores[e], self.FLOORS[EFFECT])
        for element, (tier, _) in query.evidence.items():
            if element not in scores:
                continue
            if tier == GOAL:
                scores[element] = max(scores[element], self.CERTAIN)
            elif tier == NONE:
                scores[element] = min(scores[element], self.USELESS)
            elif tier in self.FLOORS:
                scores[element] = max(scores[element], self.FLOORS[tier])
        return scores


def consumed_preconditions(demos: Sequence[DemoStates]) -> tuple[set[str], set[str]]:
    """(resources, stand-ins): of the predicates that a demonstrated action needs and uses up —
    held before every instance of it and deleted by every instance, on its arguments — the
    nullary ones (``hand_empty`` for ``pick``), and the others of the actions that use up a
    resource (``on_table`` for ``pick(o)``); see :class:`GatPrior`."""
    by_action: dict[str, list[Transition]] = {}
    for demo in demos:
        for step in demo.steps:
            by_action.setdefault(step.action.name, []).append(step)
    resources: set[str] = set()
    others: set[str] = set()
    for instances in by_action.values():
        used = set.intersection(
            *(
                {a.predicate for a in s.pre - s.post if set(a.objects) <= set(s.action.objects)}
                for s in instances
            )
        )
        nullary = set.intersection(
            *({a.predicate for a in s.pre - s.post if not a.objects} for s in instances)
        )
        if nullary:
            resources |= nullary
            others |= used - nullary
    return resources, others - resources


def demo_goal(demo: DemoStates, goal_predicates: set[str]) -> State:
    """A demonstration's goal as the estimators were trained on goals (see :class:`GatPrior`):
    the final state's atoms of ``goal_predicates``, or without any, what the demo made true."""
    if goal_predicates:
        return frozenset(a for a in demo.final if a.predicate in goal_predicates)
    return demo.final - demo.initial


def _gat(model: Path | None) -> Prior:
    return GatPrior(model)


def _without_model(factory: Callable[[], Prior], name: str) -> Callable[[Path | None], Prior]:
    def make(model: Path | None) -> Prior:
        if model is not None:
            raise InferenceError(
                f"the {name} prior reads no model, and one was given ({model})",
                hint="a model is for the gat prior (--prior gat --model DIR)",
            )
        return factory()

    return make


PRIORS: dict[str, Callable[[Path | None], Prior]] = {
    "uniform": _without_model(UniformPrior, "uniform"),
    "oracle": _without_model(OraclePrior, "oracle"),
    "gat": _gat,
}
"""Each prior by name: a factory of the prior from a model folder (None: no model or the default
one; only ``gat`` reads one)."""


def make_prior(name: str, model: str | Path | None = None) -> Prior:
    """The prior called ``name``, with the model in folder ``model`` where it reads one."""
    try:
        factory = PRIORS[name]
    except KeyError:
        raise UnknownNameError("prior", name, PRIORS) from None
    return factory(None if model is None else Path(model))
