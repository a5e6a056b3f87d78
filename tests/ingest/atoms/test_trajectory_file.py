"""An ingested simulation demo, exported as a trajectory file and read back, is the same."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import pytest

from dominfer.errors import IngestError
from dominfer.ingest import IngestResult, ingest
from dominfer.ingest.atoms.trajectory import LogicalTrajectory, TrajectoryStep
from dominfer.ingest.atoms.trajectory_file import from_symbolic, scene_objects, to_symbolic
from dominfer.logic import Atom, GroundAction
from dominfer.logic.trajectory_file import read_trajectory, write_trajectory
from dominfer.logic.vocabulary import Vocabulary
from dominfer.rollout.demonstrator import record_demo

VOCAB = Vocabulary.default()


@pytest.fixture(scope="module")
def ingested(tmp_path_factory: pytest.TempPathFactory) -> Iterator[IngestResult]:
    demo = record_demo("stacking", 3, 0, tmp_path_factory.mktemp("demo") / "stacking.mcap")
    yield ingest(demo.path)


def same_logical(a: LogicalTrajectory, b: LogicalTrajectory) -> None:
    assert a.actions == b.actions
    assert [(s.pre, s.post) for s in a.steps] == [(s.pre, s.post) for s in b.steps]
    assert (a.initial_state, a.final_state) == (b.initial_state, b.final_state)


@pytest.mark.parametrize("with_objects", [True, False])
def test_an_exported_demo_reads_back_as_the_same_trajectory(
    ingested: IngestResult, tmp_path: Path, with_objects: bool
) -> None:
    trajectory = ingested.trajectory
    assert len(trajectory) >= 2
    exported = to_symbolic(trajectory, scene_objects(ingested.log.scene))
    path = tmp_path / "demo.traj"
    write_trajectory(path, exported, with_objects=with_objects)
    text = path.read_text()
    assert ("(:objects" in text) == with_objects
    assert "(:action (stack " in text
    back = from_symbolic(read_trajectory(path, VOCAB.domain()), str(path))
    same_logical(back, trajectory)
    assert back.source == str(path)
    assert [(s.start_ns, s.end_ns) for s in back.steps][:2] == [(0, 10**9), (10**9, 2 * 10**9)]


def test_objects_can_be_typed_by_the_vocabulary(ingested: IngestResult) -> None:
    exported = to_symbolic(ingested.trajectory, domain=VOCAB.domain())
    scene_types = {o.name: o.type for o in ingested.log.scene.objects}
    for o in exported.objects:
        assert VOCAB.types.is_subtype(scene_types[o.name], o.type)
    with pytest.raises(IngestError, match="give the objects or a domain"):
        to_symbolic(ingested.trajectory)


def test_states_that_do_not_chain_are_refused() -> None:
    a, b = Atom("holding", ("x",)), Atom("hand_empty")
    pick = TrajectoryStep(GroundAction("pick", ("x",)), 0, 10, {b}, {a})
    place = TrajectoryStep(GroundAction("place", ("x", "y")), 20, 30, {a, b}, {b})
    gap = LogicalTrajectory("log.mcap", (pick, place), {b}, {b})
    with pytest.raises(IngestError, match=r"pre-image of step 1 \(place\(x,y\)\).*\+hand_empty"):
        to_symbolic(gap, domain=VOCAB.domain())
    late = LogicalTrajectory("log.mcap", (pick,), {b}, {b})
    with pytest.raises(IngestError, match="final state differs"):
        to_symbolic(late, domain=VOCAB.domain())


def test_objects_must_cover_the_trajectory_and_steps_have_a_length(
    ingested: IngestResult,
) -> None:
    objects = [o for o in scene_objects(ingested.log.scene) if o.name != "block0"]
    with pytest.raises(IngestError, match="undeclared object 'block0'"):
        to_symbolic(ingested.trajectory, objects)
    exported = to_symbolic(ingested.trajectory, scene_objects(ingested.log.scene))
    with pytest.raises(IngestError, match="step_ns must be a positive"):
        from_symbolic(exported, "x", step_ns=0)
    back = from_symbolic(exported, "x", step_ns=5)
    assert back.steps[-1].end_ns == 5 * len(exported)
