"""plan(D, Q_v): does a domain solve validation problems in simulation, not only on paper?

For each validation problem :func:`~dominfer.planning.execute.plan_and_execute` grounds the
initial continuous state with the vocabulary's classifiers, plans with Fast Downward on the
candidate domain, refines every step with the skills (the motion planners), replans around motion
failures, and checks the goal in the simulated continuous state.

Every skill call is a motion-planner query. Identical queries (the same ground action from the same
world state) are answered from a cache shared by all checks of one :class:`TampValidator`, and
counted apart: the domain search tries many candidates whose plans share prefixes.
"""

from __future__ import annotations

import itertools
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field, replace

import numpy as np

from dominfer.errors import PlannerError
from dominfer.logic.action import GroundAction, State
from dominfer.logic.atoms import Atom
from dominfer.logic.domain import Domain
from dominfer.logic.task_problem import TaskProblem
from dominfer.logic.vocabulary import Vocabulary
from dominfer.planning.execute import (
    ProblemOutcome,
    TampConfig,
    pddl_problem,
    plan_and_execute,
    symbolic,
    unstated_goal,
)
from dominfer.planning.fast_downward import PlannerConfig, PlanStatus, solve
from dominfer.sim.skills import SkillFailure, SkillResult, SkillRunner
from dominfer.sim.world import World, WorldState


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
    queries: int  # motion-planner queries issued by the probes
    cached_queries: int
    time_s: float
    refuted: GroundAction | None = None
    where: str = ""  # the validation problem and plan step where the refutation happened
    # the logical state (every vocabulary predicate) observed where the refuted action failed
    state: State = frozenset()

    @property
    def success(self) -> bool:
        """True when no probe refuted the looser domain."""
        return self.refuted is None


def allows(domain: Domain, step: GroundAction, state: State) -> bool:
    """Whether ``domain`` finds ``step`` applicable in ``state`` (seeing only its own
    predicates): a refuted probe's action and state say that a domain that allows it is wrong."""
    if step.name not in domain.action_names:
        return False
    return domain.action(step.name).instantiate(step.objects).applicable(symbolic(state, domain))


GoalReader = Callable[[Domain, TaskProblem], frozenset[Atom]]
"""``goal(domain, problem)``: the goal a problem is planned for with a candidate domain."""


@dataclass
class _Episode:
    problem: TaskProblem
    world: World
    initial: WorldState
    initial_state: State  # the logical state of ``initial`` (every vocabulary predicate)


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
    # The goal each problem is planned for with a domain; None: the problem's own. (Goals read
    # off goal scenes with invented predicates, dominfer.inference.scene_goals, depend on the
    # predicates of the domain.)
    goals: GoalReader | None = None
    _episodes: list[_Episode] = field(init=False, default_factory=list)
    _cache: dict[tuple[object, ...], tuple[SkillResult, WorldState]] = field(
        init=False, default_factory=dict
    )

    def __post_init__(self) -> None:
        for problem in self.problems:
            world = World(problem, self.config.fidelity)
            self._episodes.append(
                _Episode(problem, world, world.snapshot(), world.state(self.vocabulary))
            )

    def close(self) -> None:
        """Release the simulated worlds."""
        for episode in self._episodes:
            episode.world.close()
        self._episodes.clear()

    def __enter__(self) -> TampValidator:
        return self

    def __exit__(self, *_: object) -> None:
        self.close()

    def problem_for(self, domain: Domain, problem: TaskProblem) -> TaskProblem:
        """``problem`` with the goal it has for ``domain`` (see :attr:`goals`)."""
        if self.goals is None:
            return problem
        goal = self.goals(domain, problem)
        return problem if goal == problem.goal else replace(problem, goal=goal)

    def validate(self, domain: Domain) -> ValidationOutcome:
        """plan(D, Q_v): run the TAMP loop on every validation problem."""
        return ValidationOutcome(tuple(self._run(domain, e) for e in self._episodes))

    def plannable(self, domain: Domain) -> tuple[int, int, float]:
        """For how many validation problems the task planner finds a plan with ``domain`` from
        the initial state, running no skill (what :attr:`ValidationOutcome.planned` counts):
        the count, the task planner calls and the seconds they took."""
        started = time.perf_counter()
        count = calls = 0
        for episode in self._episodes:
            problem = self.problem_for(domain, episode.problem)
            if unstated_goal(domain, problem):
                continue  # the goal cannot be stated: no plan, as in plan_and_execute
            here = symbolic(episode.initial_state, domain)
            calls += 1
            result = solve(
                domain,
                pddl_problem(domain, problem, here),
                PlannerConfig(timeout_s=self.config.planner_timeout_s),
            )
            count += result.status is PlanStatus.SOLVED
        return count, calls, time.perf_counter() - started

    def inert(self, domain: Domain, predicate: str, unseen: Iterable[str] = ()) -> bool:
        """Whether ``predicate`` can make no difference to ``domain`` on these validation
        problems: no goal states it, no action of ``domain`` changes it, and every precondition
        literal over it holds in each problem's initial state for every grounding of its
        action's parameters. It then holds so in every state the task planner can reach, and
        ``domain`` without it allows exactly what ``domain`` allows there.

        A predicate in ``unseen`` is never inert: an action may change it where the
        demonstrations ``domain`` was learned from did not observe it, so that no action of
        ``domain`` changes it rests on what nobody saw."""
        if predicate in set(unseen):
            return False
        for action in domain.sorted_actions():
            if any(a.predicate == predicate for a in action.add_effects | action.delete_effects):
                return False
        for episode in self._episodes:
            if any(
                a.predicate == predicate for a in self.problem_for(domain, episode.problem).goal
            ):
                return False
            state = episode.initial_state
            objects = [(o.name, o.type) for o in episode.problem.objects]
            for action in domain.sorted_actions():
                types = {p.name: p.type for p in action.parameters}
                literals = [(a, True) for a in action.preconditions]
                literals += [(a, False) for a in action.negative_preconditions]
                for literal, positive in literals:
                    if literal.predicate != predicate:
                        continue
                    choices = [
                        [n for n, t in objects if domain.types.is_subtype(t, types[v])]
                        for v in literal.variables
                    ]
                    for args in itertools.product(*choices):
                        if (Atom(predicate, args) in state) != positive:
                            return False
        return True

    def probe(
        self, looser: Domain, tighter: Domain, validated: ValidationOutcome, limit: int = 3
    ) -> ProbeOutcome:
        """Test in simulation what ``looser`` claims beyond ``tighter``.

        Along each validation problem's plan executed with ``tighter`` (``validated``), every
        ground action that ``looser`` finds applicable in the observed state and ``tighter`` does
        not is a claim the plans never tested. Up to ``limit`` such claims per problem are run as
        skills from that state; a violated physical precondition refutes ``looser``. Motion
        failures are no evidence against a precondition and are ignored.

        The states are the ones the validation observed (:attr:`ProblemOutcome.states`), so the
        plans are not run again: only the claims cost motion-planner queries.
        """
        started = time.perf_counter()
        probes = queries = cached = 0
        for episode, outcome in zip(self._episodes, validated.problems, strict=True):
            if len(outcome.states) != len(outcome.plan) + 1:
                raise PlannerError(
                    f"the outcome of {outcome.problem} keeps {len(outcome.states)} world states "
                    f"for a plan of {len(outcome.plan)} steps; probing needs one before each "
                    "step and one after the last (an outcome of TampValidator.validate)"
                )
            world = episode.world
            runner = self._runner(world)
            objects = [(o.name, o.type) for o in episode.problem.objects]
            tried: set[GroundAction] = set()
            for index, here in enumerate(outcome.states):
                if len(tried) >= limit:
                    break
                world.restore(here)
                state = world.state(self.vocabulary)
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
                            state,
                        )
        return ProbeOutcome(probes, queries, cached, time.perf_counter() - started)

    def _runner(self, world: World) -> SkillRunner:
        rng = np.random.default_rng(self.config.seed)
        return SkillRunner(world, rng, motion_planner=self.config.motion_planner)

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

    def _run(self, domain: Domain, episode: _Episode) -> ProblemOutcome:
        episode.world.restore(episode.initial)
        runner = self._runner(episode.world)
        problem = self.problem_for(domain, episode.problem)
        return plan_and_execute(
            domain, problem, runner, self.vocabulary, self.config, query=self._query
        )


def _new_claims(
    looser: Domain, tighter: Domain, state: State, objects: Sequence[tuple[str, str]]
) -> list[GroundAction]:
    """Ground actions with distinct arguments applicable in ``looser`` but not in ``tighter`` in
    the observed ``state`` (each domain seeing only its own predicates), sorted."""
    loose_state, tight_state = symbolic(state, looser), symbolic(state, tighter)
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
