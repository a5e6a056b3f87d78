"""The inference core end to end on every basic task: one labelled demonstration with three
objects, recorded to MCAP and ingested; three validation problems; the domain that ``ours``
finds (with the oracle and with the uniform prior) must solve fresh problems with 2, 5 and 9
objects in simulation."""

from __future__ import annotations

from pathlib import Path

import pytest

from dominfer.inference.pipeline import InferConfig, infer
from dominfer.ingest import ingest
from dominfer.logic.task_problem import TaskProblem
from dominfer.logic.tasks import TASKS, sample_problem
from dominfer.logic.vocabulary import Vocabulary
from dominfer.planning.execute import TampConfig
from dominfer.planning.tamp import TampValidator
from dominfer.rollout.demonstrator import DemoConfig, record_demo
from dominfer.sim.world import Fidelity

VOCAB = Vocabulary.default()
BASIC = [t.name for t in TASKS.values() if not t.composed]
SIZES = (2, 5, 9)


def fresh_problems(name: str, count: int = 10) -> list[TaskProblem]:
    """``count`` problems never seen by the search, their sizes cycling through 2, 5 and 9."""
    return [sample_problem(name, SIZES[i % 3], 7000 + i) for i in range(count)]


def check_task(name: str, folder: Path, fidelity: Fidelity, fresh: int) -> None:
    path = folder / f"{name}.mcap"
    record_demo(name, 3, 0, path, DemoConfig(fidelity=fidelity))
    demo = ingest(path, vocabulary=VOCAB)
    assert demo.method == "labels"
    config = TampConfig(fidelity=fidelity)
    # the judge has time for 9-disk Hanoi (1022 skills) at full fidelity: it checks, not races
    patient = TampConfig(fidelity=fidelity, timeout_s=600.0)
    with TampValidator(fresh_problems(name, fresh), VOCAB, patient) as judge:
        for prior in ("oracle", "uniform"):
            inferred = infer([demo], InferConfig(prior=prior, tamp=config), vocabulary=VOCAB)
            found = inferred.search
            assert len(inferred.problems) == 3 and inferred.task == name
            assert found.success, f"{name}, {prior} prior: no domain solved Q_v"
            outcome = judge.validate(found.domain)
            failures = [f"{p.problem}: {p.describe()}" for p in outcome.problems if not p.success]
            assert not failures, f"{name}, {prior} prior, ω = {found.omega}: {failures}"


@pytest.mark.slow
@pytest.mark.parametrize("name", BASIC)
def test_one_demo_gives_a_domain_that_solves_fresh_problems(name: str, tmp_path: Path) -> None:
    check_task(name, tmp_path, Fidelity.KINEMATIC, fresh=10)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["stacking", "hanoi"])
def test_the_same_holds_with_full_fidelity_skills(name: str, tmp_path: Path) -> None:
    check_task(name, tmp_path, Fidelity.FULL, fresh=3)  # one each of 2, 5 and 9 objects
