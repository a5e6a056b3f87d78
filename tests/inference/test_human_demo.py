"""One human demonstration is enough: a domain inferred from one generated human stacking demo
(a person's hands, a pose tracker's noise and lost frames, no gripper, no labels) and three
validation problems made from recorded scenes solves fresh problems of 2 to 9 objects — and so
does the one inferred from the same demo with each carried cube hidden by the hand for its whole
carry, seen only where it rests: the same domain.

The fresh problems are those of seeds 7000, 7001, … that the task's reference domain solves in
simulation: the sampler checks reach with workspace bounds, not IK, and now and then builds a
goal tower no arm reaches the top of (stacking-9-7009: no IK for the last block, whatever the
domain)."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import pytest

from dominfer.inference.pipeline import InferConfig, InferenceResult, infer
from dominfer.ingest import IngestConfig, IngestResult, ingest
from dominfer.ingest.scene.problem_from_logs import problem_from_logs
from dominfer.ingest.scene.scene_file import read_scene, reader_config
from dominfer.logic.domain import Domain
from dominfer.logic.task_problem import TaskProblem
from dominfer.logic.tasks import sample_problem, task
from dominfer.logic.vocabulary import Vocabulary
from dominfer.planning.execute import TampConfig
from dominfer.planning.tamp import TampValidator
from dominfer.rollout.human import HumanConfig, TrackerConfig, place_objects, record_human_demo

VOCAB = Vocabulary.default()
FRESH = (2, 3, 4, 5, 6, 7, 8, 9, 5, 9)  # objects of the ten fresh problems
TRACKER = TrackerConfig(noise_mm=2.0, noise_deg=2.0, drop_rate=0.05)


@pytest.fixture(scope="module")
def folder(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("human")


@pytest.fixture(scope="module")
def problems(folder: Path) -> tuple[TaskProblem, ...]:
    """Three validation problems made from recorded initial and goal scenes."""
    config = HumanConfig(tracker=TRACKER)
    made = []
    for k, n in enumerate((2, 3, 3)):
        placements = place_objects("stacking", n, 100 + k)
        scenes = [
            record_human_demo(
                "stacking", n, 100 + k, folder / f"{still}-{k}.mcap", config,
                placements=placements, still=still,
            ).path
            for still in ("initial", "final")
        ]  # fmt: skip
        made.append(problem_from_logs(*scenes, seed=100 + k))
    return tuple(made)


def _infer(
    folder: Path, problems: tuple[TaskProblem, ...], tracker: TrackerConfig
) -> tuple[IngestResult, InferenceResult]:
    """The human stacking demo of seed 0 seen by ``tracker``, ingested, and the domain inferred
    from it."""
    out = folder / f"demo-{tracker.hide_carried:g}.mcap"
    demo = record_human_demo("stacking", 3, 0, out, HumanConfig(tracker=tracker), format="ros2")
    ingested = ingest(demo.path, IngestConfig(reader=reader_config(read_scene(demo.scene_file))))
    assert ingested.method == "segmented" and ingested.trajectory.actions == demo.actions
    inferred = infer([ingested], InferConfig(prior="uniform", problems=problems))
    assert inferred.success, f"no domain solved the problems made from logs: {inferred.report}"
    return ingested, inferred


@pytest.fixture(scope="module")
def seen(folder: Path, problems: tuple[TaskProblem, ...]) -> InferenceResult:
    """The domain inferred from the demo as the tracker saw it: every carry in view."""
    return _infer(folder, problems, TRACKER)[1]


@pytest.fixture(scope="module")
def solves_fresh() -> Callable[[Domain], list[str]]:
    """The failures of a domain on the ten fresh problems, each domain validated once."""
    fresh = _solvable(FRESH, 7000)
    done: dict[Domain, list[str]] = {}

    def failures(domain: Domain) -> list[str]:
        if domain not in done:
            with TampValidator(fresh, VOCAB, TampConfig(timeout_s=300.0)) as judge:
                outcome = judge.validate(domain)
            done[domain] = [
                f"{p.problem}: {p.describe()}" for p in outcome.problems if not p.success
            ]
        return done[domain]

    return failures


@pytest.mark.slow
def test_one_human_stacking_demo_gives_a_domain_that_solves_fresh_problems(
    seen: InferenceResult, solves_fresh: Callable[[Domain], list[str]]
) -> None:
    failures = solves_fresh(seen.domain)
    assert not failures, f"ω = {seen.search.omega}: {failures}"


@pytest.mark.slow
def test_the_demo_with_every_carry_hidden_gives_the_same_domain(
    folder: Path,
    problems: tuple[TaskProblem, ...],
    seen: InferenceResult,
    solves_fresh: Callable[[Domain], list[str]],
) -> None:
    hidden = TrackerConfig(noise_mm=2.0, noise_deg=2.0, drop_rate=0.05, hide_carried=1.0)
    ingested, inferred = _infer(folder, problems, hidden)
    steps = ingested.trajectory.steps
    assert all(s.confidence < 0.6 for s in steps)  # each carry seen only at its ends
    assert all(s.post_unknown for s in steps[::2]) and all(s.pre_unknown for s in steps[1::2])
    assert inferred.domain == seen.domain and inferred.search.omega == seen.search.omega
    failures = solves_fresh(inferred.domain)
    assert not failures, f"ω = {inferred.search.omega}: {failures}"


def _solvable(sizes: tuple[int, ...], first_seed: int) -> list[TaskProblem]:
    """One fresh stacking problem per size, each the first from ``first_seed`` on that the
    reference domain solves in simulation."""
    reference = task("stacking").reference_domain()
    out: list[TaskProblem] = []
    seed = first_seed
    for n in sizes:
        while True:
            candidate = sample_problem("stacking", n, seed)
            seed += 1
            with TampValidator([candidate], VOCAB, TampConfig(timeout_s=300.0)) as check:
                if check.validate(reference).success:
                    out.append(candidate)
                    break
    return out
