from __future__ import annotations

from pathlib import Path

import pytest

from dominfer.errors import UnknownNameError
from dominfer.inference.priors import OraclePrior, PriorQuery, UniformPrior, make_prior
from dominfer.inference.scoring import DomainSet, action, predicate
from dominfer.inference.search import Evaluator, Phase, run_search
from dominfer.inference.validation import sample_validation
from dominfer.logic.tasks import sample_problem, task
from dominfer.logic.vocabulary import Vocabulary
from dominfer.planning.tamp import TampValidator
from dominfer.rollout.demonstrator import record_demo

VOCAB = Vocabulary.default()


def test_priors() -> None:
    uniform = UniformPrior().scores(VOCAB, PriorQuery("stacking"))
    assert set(uniform.values()) == {0.5}
    assert len(uniform) == len(VOCAB.predicate_names) + len(VOCAB.action_names)
    oracle = OraclePrior().scores(VOCAB, PriorQuery("cooking"))
    assert oracle[action("pick")] == 0.9  # pick__from_sink counts as pick
    assert oracle[predicate("cleaned")] == 0.9
    assert oracle[predicate("near")] == 0.1
    assert make_prior("oracle").name == "oracle"
    with pytest.raises(UnknownNameError, match="known priors: gat, oracle, uniform"):
        make_prior("learned")


@pytest.mark.parametrize("name", ["stacking", "hanoi"])
def test_ours_with_the_oracle_prior_finds_a_small_domain_that_solves_q_v(
    name: str, tmp_path: Path
) -> None:
    demo = record_demo(name, 3, 0, tmp_path / "demo.mcap")
    problems = sample_validation(name, 3, objects=(3,))
    scores = OraclePrior().scores(VOCAB, PriorQuery(name))
    with TampValidator(problems, VOCAB) as validator:
        result = run_search("ours", VOCAB, demo.transitions, validator, scores)
    assert result.success
    reference = task(name).reference_domain()
    assert result.omega.actions <= {a.split("__")[0] for a in reference.action_names}
    assert result.omega.predicates <= reference.predicate_names
    assert result.trace[0].phase == "start"
    assert result.trace[0].omega.predicates == reference.predicate_names
    assert any(c.phase == "contract" for c in result.trace)
    assert result.queries > 0
    assert result.task_planner_calls >= len(problems)
    # the result generalises: it solves fresh, bigger problems in simulation
    fresh = [sample_problem(name, 4, 5000 + i) for i in range(2)]
    with TampValidator(fresh, VOCAB) as validator:
        assert validator.validate(result.domain).success


def test_unknown_method_lists_the_known_ones() -> None:
    with pytest.raises(UnknownNameError, match="contraction, hill-climbing, ours, rib"):
        run_search("magic", VOCAB, [], None, {})  # type: ignore[arg-type]


@pytest.mark.slow
@pytest.mark.parametrize("name", ["stacking", "hanoi"])
def test_four_methods_solve_q_v_and_ours_asks_the_fewest_motion_queries(
    name: str, tmp_path: Path
) -> None:
    from dominfer.inference.report import InferenceReport

    steps = [
        t
        for seed in range(3)
        for t in record_demo(name, 3, seed, tmp_path / f"{seed}.mcap").transitions
    ]
    problems = sample_validation(name, 3, objects=(3,))
    scores = OraclePrior().scores(VOCAB, PriorQuery(name))
    requested = {}
    for method in ("ours", "rib", "contraction", "hill-climbing"):
        with TampValidator(problems, VOCAB) as validator:
            result = run_search(method, VOCAB, steps, validator, scores)
        assert result.success, method
        report = InferenceReport.from_search(
            result, task=name, prior="oracle", scores=scores, demos=[], problems=problems
        )
        assert report.totals.queries == result.queries > 0
        assert report.totals.cached_queries == result.cached_queries
        requested[method] = result.queries + result.cached_queries
    # what the searches asked of the motion planners (the cache answers identical queries)
    assert all(requested["ours"] < requested[m] for m in requested if m != "ours"), requested


def test_probes_make_ours_keep_what_luck_validated(tmp_path: Path) -> None:
    """Three 3-cube towers are unstacked top-down by any plan, so Q_v alone cannot show that
    unstack needs ``clear``; the probes try unstacking a covered cube and the simulator refuses."""
    demo = record_demo("unstacking", 3, 0, tmp_path / "demo.mcap")
    problems = sample_validation("unstacking", 3, objects=(3,))
    scores = UniformPrior().scores(VOCAB, PriorQuery("unstacking"))
    found = {}
    for probes in (0, 3):
        with TampValidator(problems, VOCAB) as validator:
            found[probes] = run_search(
                "ours", VOCAB, demo.transitions, validator, scores, probes=probes
            )
        assert found[probes].success
    assert "clear" not in found[0].omega.predicates
    assert {"clear", "hand_empty", "on"} <= found[3].omega.predicates
    refuted = [c for c in found[3].trace if c.phase is Phase.PROBE and "refuted" in c.change]
    assert refuted and "unstack(" in refuted[0].change


def test_a_refutation_seen_once_refutes_later_candidates_without_running_them(
    tmp_path: Path,
) -> None:
    """A probe's refutation is a fact about the world: a later candidate whose domain still
    allows the refused action in the state it was refused in is refuted without a check."""
    demo = record_demo("unstacking", 3, 0, tmp_path / "demo.mcap")
    problems = sample_validation("unstacking", 3, objects=(3,))
    scores = UniformPrior().scores(VOCAB, PriorQuery("unstacking"))
    with TampValidator(problems, VOCAB) as validator:
        lucky = run_search("ours", VOCAB, demo.transitions, validator, scores, probes=0).omega
        assert "clear" not in lucky.predicates
        evaluator = Evaluator(VOCAB, demo.transitions, validator)
        assert not evaluator.accepts(lucky, Phase.EXPAND, "lucky")
        assert "refuted by unstack(" in evaluator.trace[-1].change
        checked = len(evaluator.trace)

        # near forbids no unstacking: the same refutation holds, and nothing is run for it
        unhelped = lucky.with_(predicate("near"))
        assert not evaluator.accepts(unhelped, Phase.EXPAND, "+near")
        seen = evaluator.trace[checked:]
        assert len(seen) == 1 and seen[0].phase is Phase.PROBE
        assert "seen before" in seen[0].change and "unstack(" in seen[0].change
        assert (seen[0].queries, seen[0].cached_queries) == (0, 0)
        assert evaluator.outcome(unhelped) is None
        # the expansion's losses still see what the task planner finds for it
        assert seen[0].task_planner_calls == len(problems)
        planned = validator.validate(evaluator.domain(unhelped)[0]).planned
        assert evaluator.planned(unhelped) == planned == len(problems)

        # clear forbids unstacking a covered cube: that candidate is checked in simulation
        cured = lucky.with_(predicate("clear"))
        before = len(evaluator.trace)
        evaluator.accepts(cured, Phase.EXPAND, "+clear")
        assert evaluator.outcome(cured) is not None
        assert evaluator.trace[before].phase is Phase.EXPAND
        assert "seen before" not in " ".join(c.change for c in evaluator.trace[before:])


def test_removing_a_predicate_that_holds_throughout_q_v_is_accepted_without_running(
    tmp_path: Path,
) -> None:
    """Grilled food is clean in every problem and nothing changes ``cleaned``: a domain without
    it allows exactly what the domain with it allows on Q_v, so its parent's check answers."""
    demo = record_demo("grilling", 3, 0, tmp_path / "demo.mcap")
    problems = sample_validation("grilling", 3, objects=(3,))
    names = ["cook", "pick", "put_on_stove"], ["cooked", "hand_empty", "holding", "on_table"]
    needed = DomainSet([*map(action, names[0]), *map(predicate, names[1])])
    with TampValidator(problems, VOCAB) as validator:
        evaluator = Evaluator(VOCAB, demo.transitions, validator)
        clean = needed.with_(predicate("cleaned"))
        domain = evaluator.domain(clean)[0]
        assert any(a.predicate == "cleaned" for x in domain.actions for a in x.preconditions)
        assert validator.inert(domain, "cleaned")
        assert not validator.inert(domain, "on_table")  # pick deletes it
        assert not validator.inert(domain, "cooked")  # the goal states it
        assert evaluator.accepts(clean, Phase.EXPAND, "+cleaned")
        before = len(evaluator.trace)
        assert evaluator.inert_removal(needed, clean)
        assert evaluator.accepts(needed, Phase.CONTRACT, "-predicate:cleaned", tighter=clean)
        (record,) = evaluator.trace[before:]
        assert record.change.endswith("equivalent on Q_v") and record.success
        assert (record.queries, record.cached_queries, record.task_planner_calls) == (0, 0, 0)
        # a removal that changes what the domain allows is checked in simulation
        assert not evaluator.inert_removal(clean.without(predicate("on_table")), clean)
