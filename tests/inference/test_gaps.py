"""The steps no atom explains: none with the whole vocabulary; with a predicate left out, the
step that needed it, of the kind that shows it, naming its objects (and in an unlabelled demo,
the change no step covers)."""

from __future__ import annotations

from pathlib import Path

from dominfer.inference.gaps import GapKind, find_gaps, search_gap, unstated_predicates
from dominfer.inference.invention import invent
from dominfer.ingest import ingest
from dominfer.logic.tasks import sample_problem
from dominfer.logic.vocabulary import Vocabulary
from dominfer.rollout.demonstrator import DemoConfig, record_demo

from .conftest import without


def test_the_whole_vocabulary_explains_every_step(demo_logs: dict[str, Path]) -> None:
    vocab = Vocabulary.default()
    demos = [ingest(path, vocabulary=vocab) for path in demo_logs.values()]
    assert find_gaps(demos, vocab) == ()


def test_a_stacked_block_rests_nowhere_without_on(demo_logs: dict[str, Path]) -> None:
    vocab = without("on")
    demo = ingest(demo_logs["stacking"], vocabulary=vocab)
    gaps = find_gaps([demo], vocab)
    stacks = [s for s in demo.trajectory.steps if s.action.name == "stack"]
    assert [g.action for g in gaps] == [str(s.action) for s in stacks]
    assert {g.kind for g in gaps} == {GapKind.UNPLACED}
    for gap, step in zip(gaps, stacks, strict=True):
        assert gap.objects == step.action.objects  # the moved block is the first argument
        assert gap.objects[0] in gap.detail
        assert (gap.start_ns, gap.end_ns) == (step.start_ns, step.end_ns)
    assert gaps[0].to_value()["kind"] == "unplaced"


def test_cooking_changes_nothing_without_cooked(demo_logs: dict[str, Path]) -> None:
    vocab = without("cooked")
    gaps = find_gaps([ingest(demo_logs["grilling"], vocabulary=vocab)], vocab)
    assert [(g.name, g.kind) for g in gaps] == [("cook", GapKind.UNCHANGED)] * 2


def test_a_region_no_atom_mentions_without_in_region(demo_logs: dict[str, Path]) -> None:
    vocab = without("in_region")
    gaps = find_gaps([ingest(demo_logs["sorting"], vocabulary=vocab)], vocab)
    assert gaps and {(g.name, g.kind) for g in gaps} == {("place", GapKind.UNNAMED)}
    assert all(g.objects[1].startswith("region_") and g.objects[1] in g.detail for g in gaps)


def test_the_search_gap_names_the_goal_predicates_the_vocabulary_lacks() -> None:
    problems = [sample_problem("stacking", 3, 1000), sample_problem("grilling", 2, 1000)]
    assert unstated_predicates(problems, Vocabulary.default()) == ()
    vocab = without("cooked", without("on"))
    gap = search_gap(problems, vocab, ["no plan"])
    assert gap.unstated == ("cooked", "on")
    assert "cooked, on" in gap.describe()
    assert gap.to_value() == {"unstated_goal_predicates": ["cooked", "on"], "reasons": ["no plan"]}


def test_an_unsegmented_change_is_a_gap_between_steps(tmp_path: Path) -> None:
    # unlabelled, cooking is no step without cooked: the temperature rises between steps
    path = record_demo("grilling", 2, 0, tmp_path / "g.mcap", DemoConfig(labels=False)).path
    vocab = without("cooked")
    demo = ingest(path, vocabulary=vocab)
    assert "cook" not in {s.action.name for s in demo.trajectory.steps}
    gaps = find_gaps([demo], vocab)
    assert gaps and {g.kind for g in gaps} == {GapKind.UNSEGMENTED}
    assert {g.objects for g in gaps} <= {("food0",), ("food1",)}
    assert all(g.step == -1 and "temperature of food" in g.describe() for g in gaps)
    assert invent([demo], gaps, vocab).candidates == ()  # no action to explain
    assert find_gaps([ingest(path)], Vocabulary.default()) == ()
