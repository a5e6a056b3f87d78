"""The domain search: Algorithm 1 of the paper (expansion, then contraction) and three baselines.

Every method explores domain sets ω and asks the same question of each: does the domain learned
for ω from the demonstrations solve the validation problems in simulation, plan(D_ω, Q_v)? All of
them go through one :class:`Evaluator`, which learns D_ω, runs the TAMP check, remembers the
answer per ω, and keeps the trace and the costs, so the methods compare one to one.

- ``ours`` (Algorithm 1): start at ω_top; expansion adds the head of the priority list L until
  Q_v is solved; contraction then tries to remove each element, lowest score first, and keeps a
  removal when Q_v is still solved.
- ``rib`` (random initial and blind): a random ω, blind expansion in a random order, then
  contraction in a random order.
- ``contraction``: from the full sets P and A, contraction in name order.
- ``hill-climbing``: blind hill-climbing from the empty domain, adding the element that solves the
  most validation problems (ties by name), then contraction; it maximises Q_v success, then
  minimises size.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from dominfer.errors import UnknownNameError
from dominfer.inference.evidence import evidence_ranks
from dominfer.inference.operators import OperatorEvidence, Transition, learn_domain
from dominfer.inference.scoring import DomainSet, Element, priority_list, top_domain_set
from dominfer.logic.domain import Domain
from dominfer.logic.vocabulary import Vocabulary
from dominfer.planning.tamp import TampValidator, ValidationOutcome


@dataclass(frozen=True)
class Candidate:
    """One plan(D_ω, Q_v) call made by a search."""

    index: int
    phase: str  # "start", "expand", "contract", "climb"
    change: str  # what changed from the candidate it came from: "+predicate:on", "-action:push"
    omega: DomainSet
    solved: int  # validation problems solved
    total: int
    queries: int  # motion-planner queries issued by this call
    cached_queries: int
    task_planner_calls: int
    time_s: float

    @property
    def success(self) -> bool:
        """True when D_ω solved every validation problem."""
        return self.solved == self.total


@dataclass(frozen=True)
class SearchResult:
    """What a search returned: the final domain set and domain, and every candidate it tried."""

    method: str
    omega: DomainSet
    domain: Domain
    success: bool
    trace: tuple[Candidate, ...]
    evidence: Mapping[str, OperatorEvidence] = field(repr=False)
    time_s: float = 0.0
    outcome: ValidationOutcome | None = field(default=None, repr=False)  # plan(D_ω, Q_v) of ω

    @property
    def queries(self) -> int:
        """Motion-planner queries issued over the whole search."""
        return sum(c.queries for c in self.trace)

    @property
    def cached_queries(self) -> int:
        """Queries answered from the cache over the whole search."""
        return sum(c.cached_queries for c in self.trace)

    @property
    def task_planner_calls(self) -> int:
        """Fast Downward calls over the whole search."""
        return sum(c.task_planner_calls for c in self.trace)


@dataclass
class Evaluator:
    """plan(D_ω, Q_v) for domain sets ω, with D_ω learned from the demonstrations."""

    vocabulary: Vocabulary
    transitions: Sequence[Transition]
    validator: TampValidator
    on_candidate: Callable[[Candidate], None] | None = None  # progress display, reports
    trace: list[Candidate] = field(default_factory=list)
    _memo: dict[DomainSet, ValidationOutcome] = field(default_factory=dict)

    def domain(self, omega: DomainSet) -> tuple[Domain, dict[str, OperatorEvidence]]:
        """D_ω: the domain of ω with preconditions and effects learned from the transitions."""
        return learn_domain(self.vocabulary, omega.predicates, omega.actions, self.transitions)

    def solves(self, omega: DomainSet, phase: str, change: str) -> bool:
        """Whether D_ω solves Q_v; each ω is checked once, and every check is traced."""
        known = self._memo.get(omega)
        if known is None:
            domain, _ = self.domain(omega)
            known = self.validator.validate(domain)
            self._memo[omega] = known
            self.trace.append(
                Candidate(
                    len(self.trace),
                    phase,
                    change,
                    omega,
                    known.solved,
                    len(known.problems),
                    known.queries,
                    known.cached_queries,
                    known.task_planner_calls,
                    known.time_s,
                )
            )
            if self.on_candidate is not None:
                self.on_candidate(self.trace[-1])
        return known.success

    def outcome(self, omega: DomainSet) -> ValidationOutcome | None:
        """plan(D_ω, Q_v) of an ω already checked, or None."""
        return self._memo.get(omega)

    def solved_count(self, omega: DomainSet, phase: str, change: str) -> int:
        """How many validation problems D_ω solves (checked once per ω)."""
        self.solves(omega, phase, change)
        return self._memo[omega].solved


def _contract(evaluator: Evaluator, omega: DomainSet, order: Sequence[Element]) -> DomainSet:
    for element in order:
        if element in omega:
            smaller = omega.without(element)
            if evaluator.solves(smaller, "contract", f"-{element}"):
                omega = smaller
    return omega


def _expand(evaluator: Evaluator, omega: DomainSet, queue: Sequence[Element]) -> DomainSet | None:
    if evaluator.solves(omega, "start", "start"):
        return omega
    for element in queue:
        omega = omega.with_(element)
        if evaluator.solves(omega, "expand", f"+{element}"):
            return omega
    return None


def search_ours(
    evaluator: Evaluator, scores: Mapping[Element, float], rng: np.random.Generator
) -> DomainSet | None:
    """Algorithm 1: ω_top, expansion along L, contraction lowest score first (ties in both broken
    by the demonstrations' evidence, :mod:`dominfer.inference.evidence`)."""
    goals = [p.goal for p in evaluator.validator.problems]
    ranks = evidence_ranks(evaluator.vocabulary, evaluator.transitions, goals)
    start = top_domain_set(scores)
    found = _expand(evaluator, start, priority_list(scores, start, ranks))
    if found is None:
        return None
    order = sorted(found.elements, key=lambda e: (scores.get(e, 0.5), -ranks.get(e, 0), e))
    return _contract(evaluator, found, order)


def search_rib(
    evaluator: Evaluator, scores: Mapping[Element, float], rng: np.random.Generator
) -> DomainSet | None:
    """Random initial ω, blind expansion and contraction in random orders."""
    everything = sorted(scores)
    chosen = rng.random(len(everything)) < 0.5
    start = DomainSet(e for e, keep in zip(everything, chosen, strict=True) if keep)
    rest = [e for e in everything if e not in start]
    found = _expand(evaluator, start, [rest[i] for i in rng.permutation(len(rest))])
    if found is None:
        return None
    members = found.sorted()
    return _contract(evaluator, found, [members[i] for i in rng.permutation(len(members))])


def search_contraction(
    evaluator: Evaluator, scores: Mapping[Element, float], rng: np.random.Generator
) -> DomainSet | None:
    """Contraction from the full sets P and A, in name order."""
    full = DomainSet(scores)
    if not evaluator.solves(full, "start", "start"):
        return None
    return _contract(evaluator, full, full.sorted())


def search_hill_climbing(
    evaluator: Evaluator, scores: Mapping[Element, float], rng: np.random.Generator
) -> DomainSet | None:
    """Blind hill-climbing from ∅: add the element that solves most of Q_v, then contract."""
    omega = DomainSet()
    best = evaluator.solved_count(omega, "start", "start")
    total = len(evaluator.validator.problems)
    while best < total:
        options = [e for e in sorted(scores) if e not in omega]
        if not options:
            return None
        counts = [(evaluator.solved_count(omega.with_(e), "climb", f"+{e}"), e) for e in options]
        top = max(c for c, _ in counts)
        # a plateau is crossed with the first element by name, as a blind climber would
        chosen = next(e for c, e in counts if c == top)
        omega = omega.with_(chosen)
        best = top
    return _contract(evaluator, omega, omega.sorted())


Search = Callable[[Evaluator, Mapping[Element, float], np.random.Generator], DomainSet | None]

SEARCHES: dict[str, Search] = {
    "ours": search_ours,
    "rib": search_rib,
    "contraction": search_contraction,
    "hill-climbing": search_hill_climbing,
}


def run_search(
    method: str,
    vocabulary: Vocabulary,
    transitions: Sequence[Transition],
    validator: TampValidator,
    scores: Mapping[Element, float],
    seed: int = 0,
    on_candidate: Callable[[Candidate], None] | None = None,
) -> SearchResult:
    """Search a domain with ``method``; the result's domain is D_ω of the final ω (or of the
    last ω tried, with ``success`` False, when nothing solved Q_v)."""
    try:
        search = SEARCHES[method]
    except KeyError:
        raise UnknownNameError("search method", method, SEARCHES) from None
    started = time.perf_counter()
    evaluator = Evaluator(vocabulary, transitions, validator, on_candidate)
    found = search(evaluator, scores, np.random.default_rng(seed))
    omega = found if found is not None else evaluator.trace[-1].omega
    domain, evidence = evaluator.domain(omega)
    return SearchResult(
        method,
        omega,
        domain,
        found is not None,
        tuple(evaluator.trace),
        evidence,
        time.perf_counter() - started,
        evaluator.outcome(omega),
    )


__all__ = [
    "SEARCHES",
    "Candidate",
    "Evaluator",
    "SearchResult",
    "run_search",
]
