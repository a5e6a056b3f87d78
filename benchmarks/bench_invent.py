"""Leave one predicate out: does dominfer invent it back from the demonstrations?

    .venv/bin/python benchmarks/bench_invent.py [--pairs stacking:on sorting:in_region ...]
        [--demos 1 3] [--fresh 10] [--human] [--json results/bench_invent.json]

For each (task, predicate) pair, the predicate and its classifier are removed from the
vocabulary. From 1 and from 3 labelled demonstrations of the task (3 objects, seeds 0, 1, 2),
``infer(..., InferConfig(invent=True))`` with the uniform prior (no network: the invention is
measured alone, the same for any vocabulary) searches a domain
on 3 validation problems of 3 objects; a validation goal the vocabulary cannot state (stacking's
``on``) is read off the problem's goal scene, the end of the problem solved with the task's
reference domain (as a user would record it, ``dominfer problem from-log``).

Then, on 10 fresh problems of 2 to 9 objects (the evaluation's seeds):

- **agreement**: the invented predicate (the one the final domain keeps; when it keeps none, the
  best candidate) against the removed one, on every grounding of the removed predicate in every
  state of the fresh problems solved with the reference domain (the initial state, the state
  after each step): the share of atoms on which they agree;
- **solved**: the inferred domain plans for each fresh problem's goal (read off its goal scene
  where the vocabulary cannot state it) and runs the skills; a problem counts as solved when its
  *original* goal, in the whole vocabulary, holds in the simulated end state;
- **queries**: motion-planner queries the search requested (issued + answered from the cache);
- **whole**: for comparison, how many of the same fresh problems the domain inferred from the same
  demonstrations with the whole vocabulary (same prior, same Q_v) solves.

``--human`` adds rows (demos ``1h``, ``3h``) from generated human demonstrations instead:
unlabelled, segmented, with the tracker's noise and lost frames (``dominfer sim human``).

A second table runs the whole vocabulary with ``invent`` on and off (default prior): nothing may
be invented, and the domains must be the same.
"""

from __future__ import annotations

import argparse
import itertools
import json
import tempfile
import time
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from dominfer.eval.cases import fresh_seed
from dominfer.inference.grammar import InventedPredicate
from dominfer.inference.pipeline import InferConfig, InferenceResult, infer
from dominfer.inference.scene_goals import SceneGoals
from dominfer.inference.validation import sample_validation
from dominfer.ingest import ingest
from dominfer.logic.domain import Domain
from dominfer.logic.scene import SceneArrays
from dominfer.logic.task_problem import TaskProblem
from dominfer.logic.tasks import sample_problem
from dominfer.logic.tasks import task as find_task
from dominfer.logic.vocabulary import Vocabulary
from dominfer.planning.execute import TampConfig, plan_and_execute
from dominfer.planning.tamp import TampValidator
from dominfer.rollout.demonstrator import record_demo
from dominfer.rollout.human import record_human_demo
from dominfer.sim.skills import SkillRunner
from dominfer.sim.world import World

PAIRS = (
    "stacking:on",
    "sorting:in_region",
    "table_cleaning:in_bin",
    "washing:in_sink",
    "washing:cleaned",
    "grilling:on_stove",
    "grilling:cooked",
    "cooking:on_stove",
)
FRESH = [(n, 0) for n in range(2, 10)] + [(5, 1), (9, 1)]  # (objects, index): 10 problems
JUDGE = TampConfig(timeout_s=600.0)  # the judge checks, it does not race


@dataclass(frozen=True)
class Solved:
    """A problem solved with the reference domain: the states it went through, its end."""

    problem: TaskProblem
    states: SceneArrays  # the initial state and the state after each step
    goal: SceneArrays  # the last of them


def solve_with_reference(problem: TaskProblem, vocabulary: Vocabulary) -> Solved:
    """``problem`` solved with its task's reference domain, every state it passed through."""
    reference = find_task(problem.task).reference_domain()
    with World(problem) as world:
        runner = SkillRunner(world, np.random.default_rng(0))
        outcome = plan_and_execute(reference, problem, runner, vocabulary, JUDGE)
        if not outcome.success:
            raise RuntimeError(f"{problem.name}: the reference domain failed: {outcome.describe()}")
        scenes = []
        for state in outcome.states:
            world.restore(state)
            scenes.append(world.scene())
    return Solved(problem, SceneArrays.concat(scenes), scenes[-1])


def without(vocabulary: Vocabulary, name: str) -> Vocabulary:
    """The vocabulary with predicate ``name`` and its classifier removed."""
    vocabulary.predicate(name)  # an unknown name lists the known ones
    specs = tuple(s for s in vocabulary.specs if s.name != name)
    return Vocabulary(vocabulary.types, specs, vocabulary.actions)


def judged(result: InferenceResult) -> InventedPredicate | None:
    """The invented predicate the benchmark judges: the final domain's, else the best one."""
    kept = [c for c in result.invention.candidates if c.name in result.search.omega.predicates]
    return (kept or list(result.invention.candidates) or [None])[0]


def agreement(
    removed: str, invented: InventedPredicate, solved: list[Solved], full: Vocabulary
) -> float:
    """The share of atoms of ``removed`` in the fresh problems' states on which ``invented``
    agrees with it."""
    spec, mine = full.spec(removed), invented.spec()
    if spec.predicate.arity != mine.predicate.arity:
        return float("nan")
    same = total = 0
    for s in solved:
        index = full.grounding_indices(removed, s.states)
        if not len(index):
            continue
        truth, guess = spec.evaluate(s.states, index), mine.evaluate(s.states, index)
        same += int((truth == guess).sum())
        total += truth.size
    return same / total if total else float("nan")


def solves(
    domain: Domain,
    kept: list[InventedPredicate],
    solved: list[Solved],
    vocabulary: Vocabulary,
    full: Vocabulary,
) -> int:
    """How many fresh problems ``domain`` solves: planned for the goal read off the goal scene
    with the kept predicates, judged by the original goal in the whole vocabulary."""
    specs = tuple(c.spec() for c in kept)
    both = Vocabulary(full.types, (*full.specs, *specs), full.actions)
    goals = SceneGoals.read(
        [s.problem for s in solved],
        {s.problem.name: s.goal for s in solved},
        vocabulary,
        Vocabulary(full.types, specs, ()),
    )
    count = 0
    for s in solved:
        problem = replace(s.problem, goal=goals(domain, s.problem))
        with World(problem) as world:
            runner = SkillRunner(world, np.random.default_rng(0))
            outcome = plan_and_execute(domain, problem, runner, both, JUDGE)
            count += outcome.success and s.problem.goal <= world.state(full)
    return count


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--pairs", nargs="+", default=list(PAIRS), help="task:predicate")
    parser.add_argument("--demos", nargs="+", type=int, default=[1, 3])
    parser.add_argument("--fresh", type=int, default=len(FRESH))
    parser.add_argument("--human", action="store_true", help="also from human demonstrations")
    parser.add_argument("--json", type=Path, default=None, help="write the rows here too")
    parser.add_argument("--no-full", action="store_true", help="skip the whole-vocabulary check")
    args = parser.parse_args()
    full = Vocabulary.default()
    rows: list[dict[str, object]] = []
    header = (
        f"{'task':15s} {'removed':10s} {'demos':>5s} {'Q_v':>4s} {'invented (kept?)':58s} "
        f"{'agree':>7s} {'solved':>6s} {'queries':>7s} {'time s':>7s} {'whole':>6s}"
    )
    print(header)
    print("-" * len(header))
    with tempfile.TemporaryDirectory() as tmp:
        for pair in args.pairs:
            task, removed = pair.split(":")
            vocab = without(full, removed)
            labelled = [
                record_demo(task, 3, seed, Path(tmp) / f"{task}-{seed}.mcap").path
                for seed in range(max(args.demos))
            ]
            sources = [("", labelled)]
            if args.human:
                human = [
                    record_human_demo(task, 3, seed, Path(tmp) / f"{task}-h{seed}.mcap").path
                    for seed in range(max(args.demos))
                ]
                sources.append(("h", human))
            validation = sample_validation(task, 3, (3,), seed=1000)
            scenes = tuple((p.name, solve_with_reference(p, full).goal) for p in validation)
            fresh = [
                solve_with_reference(sample_problem(task, n, fresh_seed(n, i)), full)
                for n, i in FRESH[: args.fresh]
            ]
            for (mark, logs), count in itertools.product(sources, args.demos):
                started = time.perf_counter()
                demos = [ingest(log, vocabulary=vocab) for log in logs[:count]]
                config = InferConfig(
                    prior="uniform", invent=True, problems=validation, goal_scenes=scenes
                )
                result = infer(demos, config, vocabulary=vocab)
                took = time.perf_counter() - started
                best = judged(result)
                kept = [
                    c
                    for c in result.invention.candidates
                    if c.name in result.search.omega.predicates
                ]
                agree = agreement(removed, best, fresh, full) if best else float("nan")
                ok = solves(result.domain, kept, fresh, vocab, full) if result.success else 0
                name = (
                    "(none)"
                    if best is None
                    else f"{best.name} ({'kept' if best in kept else 'not kept'})"
                )
                queries = result.report.totals.requested_queries
                whole = infer(
                    [ingest(log, vocabulary=full) for log in logs[:count]],
                    InferConfig(prior="uniform", problems=validation),
                    vocabulary=full,
                )
                with TampValidator([s.problem for s in fresh], full, JUDGE) as judge:
                    base = judge.validate(whole.domain).solved if whole.success else 0
                print(
                    f"{task:15s} {removed:10s} {f'{count}{mark}':>5s} "
                    f"{'yes' if result.success else 'no':>4s} "
                    f"{name:58s} {agree:7.2%} {ok:3d}/{len(fresh):<2d} {queries:7d} {took:7.1f} "
                    f"{base:3d}/{len(fresh):<2d}",
                    flush=True,
                )
                rows.append(
                    {
                        "task": task,
                        "removed": removed,
                        "demos": count,
                        "human": bool(mark),
                        "validation_solved": result.success,
                        "invented": None if best is None else best.to_value(),
                        "kept": [c.name for c in kept],
                        "candidates": [c.name for c in result.invention.candidates],
                        "agreement": agree,
                        "fresh_solved": ok,
                        "fresh": len(fresh),
                        "requested_queries": queries,
                        "omega": [str(e) for e in result.search.omega.sorted()],
                        "whole_vocabulary_solved": base,
                        "time_s": round(took, 2),
                    }
                )
        if not args.no_full:
            print()
            print("whole vocabulary, invent on vs off (default prior):")
            for task in dict.fromkeys(p.split(":")[0] for p in args.pairs):
                demos = [
                    ingest(Path(tmp) / f"{task}-{seed}.mcap", vocabulary=full) for seed in range(1)
                ]
                off = infer(demos, InferConfig(), vocabulary=full)
                on = infer(demos, InferConfig(invent=True), vocabulary=full)
                same = on.search.omega == off.search.omega and on.domain == off.domain
                print(
                    f"  {task:15s} gaps {len(on.invention.gaps)}  invented "
                    f"{len(on.invention.candidates)}  same ω and domain: {'yes' if same else 'NO'}"
                )
                rows.append(
                    {
                        "task": task,
                        "whole_vocabulary": True,
                        "gaps": len(on.invention.gaps),
                        "invented": len(on.invention.candidates),
                        "same": same,
                    }
                )
    if args.json is not None:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(rows, indent=2, default=str) + "\n", encoding="utf-8")


if __name__ == "__main__":
    main()
