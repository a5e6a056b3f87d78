"""The domain search: Algorithm 1 of the paper (expansion, then contraction) and three baselines.

Every method explores domain sets ω and asks the same question of each: does the domain learned
for ω from the demonstrations solve the validation problems in simulation, plan(D_ω, Q_v)? All of
them go through one :class:`Evaluator`, which learns D_ω, runs the TAMP check, remembers the
answer per ω, and keeps the trace and the costs, so the methods compare one to one.

Every contraction, in every method, keeps a removal only when the smaller domain still solves Q_v
*and* survives the probes (:meth:`~dominfer.planning.tamp.TampValidator.probe`): a few of the
ground actions it newly allows along the validated plans are run in simulation, and one whose
physical precondition is violated refutes the removal. Without them a few small validation
problems cannot tell ``clear`` from luck: the planner happened to unstack from the top.
A refutation is a fact about the world, not about the candidate probed: the evaluator keeps
every one (the action and the logical state it failed in), and a later candidate whose domain
allows a refuted action in that state is refuted by it without running anything again. And a
contraction that removes a predicate no goal states, no action changes, and whose every
precondition literal holds throughout Q_v leaves a domain that allows exactly what its parent
allows there: it is accepted on its parent's check, with nothing run
(:meth:`Evaluator.inert_removal`) — unless the demonstrations left an action's effect on it
unobserved (:attr:`~dominfer.inference.operators.OperatorEvidence.unseen_effects`): then that no
action changes it rests on what nobody saw, and the removal is checked like any other.

- ``ours`` (Algorithm 1): start at ω_top; expansion adds the head of the priority list L until
  Q_v is solved, setting aside (until the rest of L is used up) an addition after which the
  task planner finds fewer plans;
  contraction then tries to remove each element, lowest score first (a predicate that can make
  no difference on Q_v before all), and keeps a removal when Q_v is still solved.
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
from enum import StrEnum

import numpy as np

from dominfer.errors import UnknownNameError
from dominfer.inference.evidence import evidence_ranks
from dominfer.inference.operators import LearnConfig, OperatorEvidence, Transition, learn_domain
from dominfer.inference.scoring import DomainSet, Element, Kind, priority_list, top_domain_set
from dominfer.logic.action import GroundAction, State
from dominfer.logic.domain import Domain
from dominfer.logic.vocabulary import Vocabulary
from dominfer.planning.tamp import TampValidator, ValidationOutcome, allows


class Phase(StrEnum):
    """Where in a search a candidate was tried."""

    START = "start"
    EXPAND = "expand"
    CONTRACT = "contract"
    CLIMB = "climb"  # hill-climbing's additions
    PROBE = "probe"  # the probes of a candidate that solved Q_v


@dataclass(frozen=True)
class Candidate:
    """One plan(D_ω, Q_v) call made by a search."""

    index: int
    phase: Phase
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
    # Claims a candidate makes beyond a tighter domain that are probed in simulation per
    # validation problem before it is accepted (0: none, as in the paper's Algorithm 1); see
    # Evaluator.accepts and TampValidator.probe.
    probes: int = 3
    # How D_ω's preconditions and effects are read off the demonstrations (None: the defaults).
    learn: LearnConfig | None = None
    trace: list[Candidate] = field(default_factory=list)
    _memo: dict[DomainSet, ValidationOutcome] = field(default_factory=dict)
    _probed: dict[tuple[DomainSet, DomainSet], bool] = field(default_factory=dict)
    # every refuted probe: the action the simulator refused and the logical state it was in
    _refutations: list[tuple[GroundAction, State]] = field(default_factory=list)
    _planned: dict[DomainSet, int] = field(default_factory=dict)  # of ω refuted unchecked
    _domains: dict[DomainSet, tuple[Domain, dict[str, OperatorEvidence]]] = field(
        default_factory=dict
    )

    def domain(self, omega: DomainSet) -> tuple[Domain, dict[str, OperatorEvidence]]:
        """D_ω: the domain of ω with preconditions and effects learned from the transitions
        (learned once per ω: a candidate's checks, probes and removals all ask for it)."""
        known = self._domains.get(omega)
        if known is None:
            known = learn_domain(
                self.vocabulary,
                omega.predicates,
                omega.actions,
                self.transitions,
                config=self.learn,
            )
            self._domains[omega] = known
        return known

    def solves(self, omega: DomainSet, phase: Phase, change: str) -> bool:
        """Whether D_ω solves Q_v; each ω is checked once, and every check is traced."""
        known = self._memo.get(omega)
        if known is None:
            domain, _ = self.domain(omega)
            known = self.validator.validate(domain)
            self._memo[omega] = known
            self._record(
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
        return known.success

    def accepts(
        self, omega: DomainSet, phase: Phase, change: str, tighter: DomainSet | None = None
    ) -> bool:
        """Whether D_ω solves Q_v and survives the probes of what it allows beyond D_tighter:
        the candidate it was contracted from, or (``None``) the domain of ω's actions learned
        over the whole predicate set, which keeps every literal the demonstrations showed.

        A domain that allows an action an earlier probe saw refused, in the state it was refused
        in, is refuted by that without a check (traced as a probe that issued nothing)."""
        if self.probes > 0 and self._refutations:
            domain = self.domain(omega)[0]
            seen = next((r for r in self._refutations if allows(domain, *r)), None)
            if seen is not None:
                # what the task planner alone finds (no skill runs), for the expansion's losses
                planned, calls, took = self.validator.plannable(domain)
                self._planned[omega] = planned
                self._record(
                    Candidate(
                        len(self.trace),
                        Phase.PROBE,
                        f"{change} refuted by {seen[0]}, seen before",
                        omega,
                        0,
                        1,
                        0,
                        0,
                        calls,
                        took,
                    )
                )
                return False
        if tighter is not None and self.inert_removal(omega, tighter):
            self._memo[omega] = self._memo[tighter]
            self._probed[(omega, tighter)] = True
            parent = self._memo[omega]
            self._record(
                Candidate(
                    len(self.trace),
                    phase,
                    f"{change}, equivalent on Q_v",
                    omega,
                    parent.solved,
                    len(parent.problems),
                    0,
                    0,
                    0,
                    0.0,
                )
            )
            return True
        if not self.solves(omega, phase, change):
            return False
        if self.probes <= 0:
            return True
        reference = (
            tighter if tighter is not None else omega.with_all(self.vocabulary.predicate_names)
        )
        if reference == omega:
            return True
        known = self._probed.get((omega, reference))
        if known is None:
            outcome = self._memo[reference] if tighter is not None else self._memo[omega]
            probe = self.validator.probe(
                self.domain(omega)[0], self.domain(reference)[0], outcome, self.probes
            )
            known = probe.success
            self._probed[(omega, reference)] = known
            if probe.refuted is not None:
                self._refutations.append((probe.refuted, probe.state))
            note = f" refuted by {probe.refuted}" if probe.refuted else f" {probe.probes} passed"
            self._record(
                Candidate(
                    len(self.trace),
                    Phase.PROBE,
                    change + note,
                    omega,
                    int(known),
                    1,
                    probe.queries,
                    probe.cached_queries,
                    0,
                    probe.time_s,
                )
            )
        return known

    def inert_removal(self, omega: DomainSet, tighter: DomainSet) -> bool:
        """Whether ω is an accepted ``tighter`` less one predicate that can make no difference on
        Q_v (:meth:`TampValidator.inert`) and D_ω is D_tighter without its literals: the two
        allow the same actions in every state Q_v can reach, so plan(D_tighter, Q_v) and its
        probes answer for D_ω, and nothing is run again."""
        gone = tighter.elements - omega.elements
        if len(gone) != 1 or omega.elements - tighter.elements:
            return False
        (element,) = gone
        known = self._memo.get(tighter)
        if element.kind is not Kind.PREDICATE or known is None or not known.success:
            return False
        (tight, evidence), loose = self.domain(tighter), self.domain(omega)[0]
        kept = tight.predicate_names - {element.name}
        same = loose.action_names == tight.action_names and all(
            loose.action(a.name) == a.keep_predicates(kept) for a in tight.sorted_actions()
        )
        unseen = {a.predicate for e in evidence.values() for a in e.unseen_effects}
        return same and self.validator.inert(tight, element.name, unseen)

    def _record(self, candidate: Candidate) -> None:
        self.trace.append(candidate)
        if self.on_candidate is not None:
            self.on_candidate(candidate)

    def planned(self, omega: DomainSet) -> int:
        """:attr:`ValidationOutcome.planned` of an ω already checked, or, for one refuted by an
        earlier probe without a check, the task planner's count alone."""
        known = self._memo.get(omega)
        return known.planned if known is not None else self._planned[omega]

    def outcome(self, omega: DomainSet) -> ValidationOutcome | None:
        """plan(D_ω, Q_v) of an ω already checked, or None."""
        return self._memo.get(omega)

    def solved_count(self, omega: DomainSet, phase: Phase, change: str) -> int:
        """How many validation problems D_ω solves (checked once per ω)."""
        self.solves(omega, phase, change)
        return self._memo[omega].solved


def _contract(evaluator: Evaluator, omega: DomainSet, order: Sequence[Element]) -> DomainSet:
    for element in order:
        if element in omega and evaluator.accepts(
            omega.without(element), Phase.CONTRACT, f"-{element}", tighter=omega
        ):
            omega = omega.without(element)
    return omega


def _expand(
    evaluator: Evaluator, omega: DomainSet, queue: Sequence[Element], keep_losses: bool = True
) -> DomainSet | None:
    """Add the elements of ``queue`` in order until Q_v is solved.

    With ``keep_losses`` False an addition after which the task planner finds plans for fewer
    validation problems (:attr:`ValidationOutcome.planned`) is set aside and tried again, in
    order, only after the rest of the queue: a distractor whose coincidental preconditions block
    the planner does not stay in ω while the elements the task needs are still to come. Failures
    in simulation do not count as a loss: a needed element often makes the plans of an
    incomplete ω fail before the rest of the task's elements arrive (an addition refuted by an
    earlier probe without a check, :meth:`Evaluator.accepts`, is judged by the task planner's
    plans alone).
    """
    if evaluator.accepts(omega, Phase.START, "start"):
        return omega
    best = evaluator.planned(omega)
    deferred: list[Element] = []
    for element in queue:
        trial = omega.with_(element)
        if evaluator.accepts(trial, Phase.EXPAND, f"+{element}"):
            return trial
        score = evaluator.planned(trial)
        if not keep_losses and score < best:
            deferred.append(element)
            continue
        omega, best = trial, max(best, score)
    for element in deferred:
        omega = omega.with_(element)
        if evaluator.accepts(omega, Phase.EXPAND, f"+{element}"):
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
    found = _expand(evaluator, start, priority_list(scores, start, ranks), keep_losses=False)
    if found is None:
        return None
    # weakest first: lowest score, then least evidence; but first the removals that can make
    # no difference on Q_v (Evaluator.inert_removal), which cost nothing to check
    order = sorted(found.elements, key=lambda e: e)
    order.sort(key=lambda e: ranks.get(e, (0, 0.0)), reverse=True)
    order.sort(key=lambda e: scores.get(e, 0.5))
    order.sort(key=lambda e: not evaluator.inert_removal(found.without(e), found))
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
    if not evaluator.accepts(full, Phase.START, "start"):
        return None
    return _contract(evaluator, full, full.sorted())


def search_hill_climbing(
    evaluator: Evaluator, scores: Mapping[Element, float], rng: np.random.Generator
) -> DomainSet | None:
    """Blind hill-climbing from ∅: add the element that solves most of Q_v, then contract."""
    omega = DomainSet()
    best = evaluator.solved_count(omega, Phase.START, "start")
    total = len(evaluator.validator.problems)
    while best < total or not evaluator.accepts(omega, Phase.CLIMB, "accept"):
        options = [e for e in sorted(scores) if e not in omega]
        if not options:
            return None
        counts = [
            (evaluator.solved_count(omega.with_(e), Phase.CLIMB, f"+{e}"), e) for e in options
        ]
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
    probes: int = 3,
    learn: LearnConfig | None = None,
) -> SearchResult:
    """Search a domain with ``method``; the result's domain is D_ω of the final ω (or of the
    last ω tried, with ``success`` False, when nothing solved Q_v). ``probes`` bounds the
    claims of each contraction tested in simulation per validation problem (0: none)."""
    try:
        search = SEARCHES[method]
    except KeyError:
        raise UnknownNameError("search method", method, SEARCHES) from None
    started = time.perf_counter()
    evaluator = Evaluator(vocabulary, transitions, validator, on_candidate, probes, learn)
    found = search(evaluator, scores, np.random.default_rng(seed))
    tried = [c for c in evaluator.trace if c.phase is not Phase.PROBE]
    omega = found if found is not None else tried[-1].omega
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
    "Phase",
    "SearchResult",
    "run_search",
]
