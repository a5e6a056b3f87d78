"""One human demonstration is enough: a domain inferred from one generated human stacking demo
(a person's hands, a pose tracker's noise and lost frames, no gripper, no labels) and three
validation problems made from recorded scenes solves fresh problems of 2 to 9 objects.

The fresh problems are those of seeds 7000, 7001, … that the task's reference domain solves in
simulation: the sampler checks reach with workspace bounds, not IK, and now and then builds a
goal tower no arm reaches the top of (stacking-9-7009: no IK for the last block, whatever the
domain)."""

from __future__ import annotations

from pathlib import Path

import pytest

from dominfer.inference.pipeline import InferConfig, infer
from dominfer.ingest import IngestConfig, ingest
from dominfer.ingest.scene.problem_from_logs import problem_from_logs
from dominfer.ingest.scene.scene_file import read_scene, reader_config
from dominfer.logic.task_problem import TaskProblem
from dominfer.logic.tasks import sample_problem, task
from dominfer.logic.vocabulary import Vocabulary
from dominfer.planning.execute import TampConfig
from dominfer.planning.tamp import TampValidator
from dominfer.rollout.human import HumanConfig, TrackerConfig, place_objects, record_human_demo

VOCAB = Vocabulary.default()
FRESH = (2, 3, 4, 5, 6, 7, 8, 9, 5, 9)  # objects of the ten fresh problems


@pytest.mark.slow
def test_one_human_stacking_demo_gives_a_domain_that_solves_fresh_problems(
    tmp_path: Path,
) -> None:
    tracker = TrackerConfig(noise_mm=2.0, noise_deg=2.0, drop_rate=0.05)
    config = HumanConfig(tracker=tracker)
    demo = record_human_demo("stacking", 3, 0, tmp_path / "demo.mcap", config, format="ros2")
    ingested = ingest(demo.path, IngestConfig(reader=reader_config(read_scene(demo.scene_file))))
    assert ingested.method == "segmented" and ingested.trajectory.actions == demo.actions
    problems = []
    for k, n in enumerate((2, 3, 3)):
        placements = place_objects("stacking", n, 100 + k)
        scenes = [
            record_human_demo(
                "stacking", n, 100 + k, tmp_path / f"{still}-{k}.mcap", config,
                placements=placements, still=still,
            ).path
            for still in ("initial", "final")
        ]  # fmt: skip
        problems.append(problem_from_logs(*scenes, seed=100 + k))
    inferred = infer([ingested], InferConfig(prior="uniform", problems=tuple(problems)))
    assert inferred.success, f"no domain solved the problems made from logs: {inferred.report}"
    fresh = _solvable(FRESH, 7000)
    with TampValidator(fresh, VOCAB, TampConfig(timeout_s=300.0)) as judge:
        outcome = judge.validate(inferred.domain)
    failures = [f"{p.problem}: {p.describe()}" for p in outcome.problems if not p.success]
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
