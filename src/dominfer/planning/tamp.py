"""plan(D, Q_v): does a domain solve validation problems in simulation, not only on paper?

For each validation problem the TAMP loop grounds the initial continuous state with the
vocabulary's classifiers, plans with Fast Downward on the candidate domain, and refines every step
with the skills (the motion planners). When a step fails physically, it replans from the state
where it failed with that step forbidden there, within a replanning budget and a wall-clock limit.
After execution the goal must hold in the simulated continuous state as the classifiers see it,
not only in the domain's symbolic state.

Every skill call is a motion-planner query. Identical queries (the same ground action from the same
world state) are answered from a cache shared by all checks of one :class:`TampValidator`, and
counted apart: the domain search tries many candidates whose plans share prefixes.
"""

from __future__ import annotations

import itertools
import time
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field

import numpy as np

from dominfer.errors import PlannerError
from dominfer.logic.action import Action, GroundAction, State
from dominfer.logic.atoms import Atom, LiftedAtom, Predicate
from dominfer.logic.domain import Domain
from dominfer.logic.problem import Problem
from dominfer.logic.terms import Object
from dominfer.logic.vocabulary import Vocabulary
from dominfer.planning.fast_downward import PlannerConfig, PlanStatus, solve
from dominfer.sim.skills import SkillFailure, SkillResult, SkillRunner
from dominfer.sim.tasks import TaskProblem
from dominfer.sim.world import Fidelity, World, WorldState

_AT_START = "dominfer_at_start"  # true until the first action: scopes a forbidden first step
_SPLITS = ("__first", "__later")  # the copies of an action with a forbidden first grounding

# Failures of the geometry that a symbolic domain cannot see: a replan may route around them.
MOTION_FAILURES = frozenset(f for f in SkillFailure if f is not SkillFailure.PRECONDITION)


@dataclass(frozen=True)
class TampConfig:
    """How plan(D, Q_v) runs."""

    # Skill execution: KINEMATIC for speed (tests, search), FULL for RRT-Connect paths.
    fidelity: Fidelity = Fidelity.KINEMATIC
    # Wall-clock limit per validation problem, seconds (task planning and motion together).
    timeout_s: float = 30.0
    # Replans allowed per problem after physical failures.
    max_replans: int = 5
    # Which skill failures are replanned around. By default only motion failures: a step whose
    # physical precondition is violated (drawing without holding the pen) shows that the domain
    # is wrong, and replanning around it would let an under-specified domain pass validation.
    replan_after: frozenset[SkillFailure] = MOTION_FAILURES
    # Wall-clock limit of one Fast Downward call, seconds (never beyond what the problem has left).
    planner_timeout_s: float = 10.0
    # Seed of the skills' random choices (IK restarts, placements).
    seed: int = 0

    def __post_init__(self) -> None:
        if not self.timeout_s > 0 or not self.planner_timeout_s > 0:
            raise PlannerError("timeouts must be positive")
        if self.max_replans < 0:
            raise PlannerError(f"max_replans must be >= 0, got {self.max_replans}")


@dataclass(frozen=True)
class ProblemOutcome:
    """What plan(D, q) did for one validation problem q."""

    problem: str
    success: bool
    reason: str  # "solved", or why not: "no plan", "goal not reached", "timeout", …
    task_planner_calls: int
    queries: int  # motion-planner queries issued (skills run)
    cached_queries: int  # identical queries answered from the cache
    time_s: float
    plan: tuple[GroundAction, ...] = ()  # the steps executed, in order
    planned: bool = False  # the task planner found a plan at least once


@dataclass(frozen=True)
class ValidationOutcome:
    """What plan(D, Q_v) did: one outcome per problem; success when every problem succeeded."""

    problems: tuple[ProblemOutcome, ...]

    @property
    def success(self) -> bool:
        """True when D solved every validation problem in simulation."""
        return all(p.success for p in self.problems)

    @property
    def solved(self) -> int:
        """How many validation problems were solved."""
        return sum(p.success for p in self.problems)

    @property
    def planned(self) -> int:
        """How many validation problems the task planner found a plan for (solved or not)."""
        return sum(p.planned for p in self.problems)

    @property
    def queries(self) -> int:
        """Motion-planner queries issued over all problems."""
        return sum(p.queries for p in self.problems)

    @property
    def cached_queries(self) -> int:
        """Queries answered from the cache over all problems."""
        return sum(p.cached_queries for p in self.problems)

    @property
    def task_planner_calls(self) -> int:
        """Fast Downward calls over all problems."""
        return sum(p.task_planner_calls for p in self.problems)

    @property
    def time_s(self) -> float:
        """Wall-clock time over all problems."""
        return sum(p.time_s for p in self.problems)


@dataclass(frozen=True)
class ProbeOutcome:
    """What probing a looser domain against a validated tighter one found.

    ``refuted`` names the first probed ground action that the looser domain allows, the tighter
    one forbids, and the simulator refused for a violated physical precondition.
    """

    probes: int  # ground actions tried in simulation
    queries: int  # motion-planner queries issued (probes and the replay of the plans)
    cached_queries: int
    time_s: float
    refuted: GroundAction | None = None
    where: str = ""  # the validation problem and plan step where the refutation happened

    @property
    def success(self) -> bool:
        """True when no probe refuted the looser domain."""
        return self.refuted is None


@dataclass
class _Episode:
    problem: TaskProblem
    world: World
    initial: WorldState


@dataclass
class TampValidator:
    """Runs plan(D, Q_v) for candidate domains on a fixed set of validation problems.

    One simulated world per validation problem is kept for the validator's lifetime and reset to
    the problem's initial state for each check; close the validator (or use it as a context
    manager) to release them.
    """

    problems: Sequence[TaskProblem]
    vocabulary: Vocabulary
    config: TampConfig = field(default_factory=TampConfig)
    _episodes: list[_Episode] = field(init=False, default_factory=list)
    _cache: dict[tuple[object, ...], tuple[SkillResult, WorldState]] = field(
        init=False, default_factory=dict
    )

    def __post_init__(self) -> None:
        for problem in self.problems:
            world = World(problem, self.config.fidelity)
            self._episodes.append(_Episode(problem, world, world.snapshot()))

    def close(self) -> None:
        """Release the simulated worlds."""
        for episode in self._episodes:
            episode.world.close()
        self._episodes.clear()

    def __enter__(self) -> TampValidator:
        return self

    def __exit__(self, *_: object) -> None:
        self.close()

    def validate(self, domain: Domain) -> ValidationOutcome:
        """plan(D, Q_v): run the TAMP loop on every validation problem."""
        return ValidationOutcome(tuple(self._run(domain, e) for e in self._episodes))

    def probe(
        self, looser: Domain, tighter: Domain, validated: ValidationOutcome, limit: int = 3
    ) -> ProbeOutcome:
        """Test in simulation what ``looser`` claims beyond ``tighter``.

        Along each validation problem's plan executed with ``tighter`` (``validated``), every
        ground action that ``looser`` finds applicable in the observed state and ``tighter`` does
        not is a claim the plans never tested. Up to ``limit`` such claims per problem are run as
        skills from that state; a violated physical precondition refutes ``looser``. Motion
        failures are no evidence against a precondition and are ignored.
        """
        started = time.perf_counter()
        probes = queries = cached = 0
        for episode, outcome in zip(self._episodes, validated.problems, strict=True):
            world = episode.world
            world.restore(episode.initial)
            runner = SkillRunner(world, np.random.default_rng(self.config.seed))
            objects = [(o.name, o.type) for o in episode.problem.objects]
            tried: set[GroundAction] = set()
            for index in range(len(outcome.plan) + 1):
                if len(tried) >= limit:
                    break
                state = world.state(self.vocabulary)
                here = world.snapshot()
                actions_here: set[str] = set()  # one claim per action and state: spread them
                for claim in _new_claims(looser, tighter, state, objects):
                    if claim in tried or claim.name in actions_here or len(tried) >= limit:
                        continue
                    tried.add(claim)
                    actions_here.add(claim.name)
                    probes += 1
                    skill, hit = self._query(runner, claim, here)
                    cached += hit
                    queries += not hit
                    world.restore(here)
                    if skill.failure is SkillFailure.PRECONDITION:
                        return ProbeOutcome(
                            probes,
                            queries,
                            cached,
                            time.perf_counter() - started,
                            claim,
                            f"{outcome.problem} before step {index}",
                        )
                if index < len(outcome.plan):
                    skill, hit = self._query(runner, outcome.plan[index], here)
                    cached += hit
                    queries += not hit
                    if not skill.success:  # the plan no longer replays: nothing more to probe
                        break
        return ProbeOutcome(probes, queries, cached, time.perf_counter() - started)

    def _query(
        self, runner: SkillRunner, step: GroundAction, before: WorldState
    ) -> tuple[SkillResult, bool]:
        """Run ``step`` from the world's current state ``before``, from the cache when it can;
        the world is left in the state after it. Returns the result and whether it was cached."""
        key = (step, before.key())
        hit = self._cache.get(key)
        if hit is not None:
            skill, after = hit
            if skill.success:
                runner.world.restore(after)
            return skill, True
        skill = runner.execute(step)
        self._cache[key] = (skill, runner.world.snapshot())
        return skill, False

    # --- one problem --------------------------------------------------------------------------

    def _run(self, domain: Domain, episode: _Episode) -> ProblemOutcome:
        cfg = self.config
        started = time.perf_counter()
        deadline = started + cfg.timeout_s
        world = episode.world
        world.restore(episode.initial)
        runner = SkillRunner(world, np.random.default_rng(cfg.seed))
        name = f"{episode.problem.task}-{episode.problem.n_objects}-{episode.problem.seed}"
        calls = queries = cached = 0
        found_plan = False
        executed: list[GroundAction] = []
        forbidden: dict[frozenset[object], set[GroundAction]] = {}

        def outcome(success: bool, reason: str) -> ProblemOutcome:
            return ProblemOutcome(
                name,
                success,
                reason,
                calls,
                queries,
                cached,
                time.perf_counter() - started,
                tuple(executed),
                found_plan,
            )

        missing = {a.predicate for a in episode.problem.goal} - domain.predicate_names
        if missing:
            return outcome(False, f"the goal needs predicates outside D: {sorted(missing)}")
        for _attempt in range(cfg.max_replans + 1):
            remaining = deadline - time.perf_counter()
            if remaining <= 0:
                return outcome(False, "timeout")
            here = _symbolic(world.state(self.vocabulary), domain)
            blocked = forbidden.get(here, set())
            problem = _problem(domain, episode.problem, here, blocked)
            planning_domain = _forbidding(domain, blocked) if blocked else domain
            calls += 1
            result = solve(
                planning_domain,
                problem,
                PlannerConfig(timeout_s=max(0.05, min(cfg.planner_timeout_s, remaining))),
            )
            if result.status is PlanStatus.TIMEOUT:
                return outcome(False, "timeout")
            if result.status is not PlanStatus.SOLVED or result.plan is None:
                return outcome(False, "no plan" if result.status is PlanStatus.UNSOLVABLE else
                               f"planner error: {result.message[:200]}")  # fmt: skip
            found_plan = True
            failed = False
            for planned in result.plan:
                step = _unsplit(planned)
                if time.perf_counter() > deadline:
                    return outcome(False, "timeout")
                skill, hit = self._query(runner, step, world.snapshot())
                cached += hit
                queries += not hit
                if not skill.success:
                    if skill.failure not in cfg.replan_after:
                        kind = skill.failure.value if skill.failure else "failed"
                        return outcome(False, f"{step}: {kind}")
                    where = _symbolic(world.state(self.vocabulary), domain)
                    forbidden.setdefault(where, set()).add(step)
                    failed = True
                    break
                executed.append(step)
            if failed:
                continue
            final = world.state(self.vocabulary)
            if episode.problem.goal <= final:
                return outcome(True, "solved")
            return outcome(False, "goal not reached in simulation")
        return outcome(False, "replanning budget spent")


def _new_claims(
    looser: Domain, tighter: Domain, state: State, objects: Sequence[tuple[str, str]]
) -> list[GroundAction]:
    """Ground actions with distinct arguments applicable in ``looser`` but not in ``tighter`` in
    the observed ``state`` (each domain seeing only its own predicates), sorted."""
    loose_state, tight_state = _symbolic(state, looser), _symbolic(state, tighter)
    claims = []
    for action in looser.sorted_actions():
        if action.name not in tighter.action_names:
            continue
        strict = tighter.action(action.name)
        choices = [
            [n for n, t in objects if looser.types.is_subtype(t, p.type)] for p in action.parameters
        ]
        for args in itertools.product(*choices):
            if len(set(args)) != len(args):
                continue
            if action.instantiate(args).applicable(loose_state) and not strict.instantiate(
                args
            ).applicable(tight_state):
                claims.append(GroundAction(action.name, args))
    return sorted(claims)


def _symbolic(state: State, domain: Domain) -> State:
    """The atoms of ``state`` that ``domain`` can speak of."""
    return frozenset(a for a in state if a.predicate in domain.predicate_names)


def _unsplit(step: GroundAction) -> GroundAction:
    """A step of a :func:`_forbidding` domain as the step of the domain it was made from."""
    for suffix in _SPLITS:
        if step.name.endswith(suffix):
            return GroundAction(step.name[: -len(suffix)], step.objects)
    return step


def _problem(
    domain: Domain, sample: TaskProblem, state: State, blocked: Iterable[GroundAction]
) -> Problem:
    init = set(state)
    blocked = tuple(blocked)
    if blocked:
        init.add(Atom(_AT_START))
        init |= {Atom(_forbid_name(g.name), g.objects) for g in blocked}
    return Problem(
        f"{sample.task}-{sample.n_objects}-{sample.seed}",
        domain.name,
        (Object(o.name, o.type) for o in sample.objects),
        init,
        sample.goal,
    )


def _forbid_name(action: str) -> str:
    return f"dominfer_forbid_{action}"


def _forbidding(domain: Domain, blocked: Iterable[GroundAction]) -> Domain:
    """D with the blocked ground actions impossible as the first step, and only there.

    Each action with a blocked grounding splits into ``a__first`` (needs ``at_start`` and not
    ``forbid_a(args)``) and ``a__later`` (needs not ``at_start``); every action ends ``at_start``.
    """
    names = {g.name for g in blocked}
    start = LiftedAtom(_AT_START)
    predicates = [*domain.predicates, Predicate(_AT_START)]
    actions: list[Action] = []
    for a in domain.sorted_actions():
        if a.name not in names:
            actions.append(
                Action(
                    a.name,
                    a.parameters,
                    a.preconditions,
                    a.negative_preconditions,
                    a.add_effects,
                    a.delete_effects | {start},
                )
            )
            continue
        forbid = LiftedAtom(_forbid_name(a.name), tuple(p.name for p in a.parameters))
        predicates.append(Predicate(_forbid_name(a.name), a.parameters))
        actions.append(
            Action(
                f"{a.name}{_SPLITS[0]}",
                a.parameters,
                a.preconditions | {start},
                a.negative_preconditions | {forbid},
                a.add_effects,
                a.delete_effects | {start},
            )
        )
        actions.append(
            Action(
                f"{a.name}{_SPLITS[1]}",
                a.parameters,
                a.preconditions,
                a.negative_preconditions | {start},
                a.add_effects,
                a.delete_effects,
            )
        )
    return Domain(domain.name, domain.types, predicates, actions)
