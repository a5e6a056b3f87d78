from __future__ import annotations

from dataclasses import dataclass, replace

import pytest

from dominfer.errors import InferenceError
from dominfer.inference.operators import PARTS, LearnConfig, learn_domain, learn_operator
from dominfer.logic import Atom, GroundAction, LiftedAtom, State
from dominfer.logic.pddl_io import domain_from_pddl, domain_to_pddl
from dominfer.logic.tasks import sample_problem, task
from dominfer.logic.vocabulary import Vocabulary
from dominfer.planning import PlanStatus, solve

VOCAB = Vocabulary.default()
RAW = LearnConfig(negatives="effects", drop_implied=False)  # the images, nothing pruned


@dataclass(frozen=True)
class Step:
    action: GroundAction
    pre: State
    post: State
    pre_unknown: State = frozenset()
    post_unknown: State = frozenset()


def atoms(*texts: str) -> State:
    return frozenset(Atom.parse(t) for t in texts)


def lifted(text: str) -> LiftedAtom:
    name, _, rest = text.partition("(")
    return LiftedAtom(name, tuple(a.strip().lstrip("?") for a in rest.rstrip(")").split(",") if a))


PICKS = [
    Step(
        GroundAction("pick", ("a",)),
        atoms("clear(a)", "clear(b)", "on_table(a)", "on_table(b)", "hand_empty()"),
        atoms("clear(a)", "clear(b)", "on_table(b)", "holding(a)"),
    ),
    Step(
        GroundAction("pick", ("b",)),
        atoms("clear(b)", "on_table(b)", "hand_empty()", "on(a,c)", "near(b,c)"),
        atoms("clear(b)", "holding(b)", "on(a,c)", "near(b,c)"),
    ),
]


def test_lifted_intersection_of_pre_and_post_images() -> None:
    keep = {"clear", "on_table", "hand_empty", "holding", "on", "near"}
    evidence = learn_operator(VOCAB.action("pick"), PICKS, keep, RAW)
    pick = evidence.learned
    assert evidence.instances == 2
    assert pick.preconditions == {
        lifted("clear(?o)"),
        lifted("on_table(?o)"),
        lifted("hand_empty()"),
    }
    assert pick.add_effects == {lifted("holding(?o)")}
    assert pick.delete_effects == {lifted("on_table(?o)"), lifted("hand_empty()")}
    assert pick.negative_preconditions == {lifted("holding(?o)")}  # supported: it was added


def test_only_predicates_of_omega_are_kept() -> None:
    pick = learn_operator(VOCAB.action("pick"), PICKS, {"holding", "on_table"}, RAW).learned
    assert pick.preconditions == {lifted("on_table(?o)")}
    assert pick.delete_effects == {lifted("on_table(?o)")}


def test_undemonstrated_actions_keep_their_signature() -> None:
    evidence = learn_operator(VOCAB.action("stack"), PICKS, {"on"})
    assert evidence.instances == 0
    assert evidence.learned == VOCAB.action("stack")


def test_repeated_arguments_are_skipped_and_wrong_arity_refused() -> None:
    bad = Step(GroundAction("stack", ("a", "a")), atoms("holding(a)"), atoms("on(a,a)"))
    assert learn_operator(VOCAB.action("stack"), [bad], {"on"}).skipped == 1
    wrong = Step(GroundAction("pick", ("a", "b")), atoms(), atoms())
    with pytest.raises(InferenceError, match="takes 1"):
        learn_operator(VOCAB.action("pick"), [wrong], {"on"})


def test_static_relations_survive_as_preconditions() -> None:
    step = Step(
        GroundAction("stack", ("d0", "d1")),
        atoms("holding(d0)", "clear(d1)", "smaller(d0,d1)"),
        atoms("on(d0,d1)", "hand_empty()", "smaller(d0,d1)"),
    )
    stack = learn_operator(
        VOCAB.action("stack"), [step], {"holding", "clear", "smaller", "on", "hand_empty"}
    )
    # one state and one instance: nothing shows the rest implies it apart from the instance
    assert not stack.redundant
    assert lifted("smaller(?o,?u)") in stack.learned.preconditions
    assert lifted("smaller(?o,?u)") not in stack.learned.add_effects | stack.learned.delete_effects


def test_a_demo_learns_a_domain_fast_downward_solves_fresh_problems_with(
    tmp_path: object,
) -> None:
    """Learn blocksworld from a simulated stacking and an unstacking demo, then plan bigger ones."""
    from pathlib import Path

    from dominfer.rollout.demonstrator import record_demo

    out = Path(str(tmp_path))
    steps = [
        *record_demo("stacking", 3, 0, out / "s.mcap").transitions,
        *record_demo("unstacking", 4, 1, out / "u.mcap").transitions,
    ]
    reference = task("stacking").reference_domain()
    domain, evidence = learn_domain(VOCAB, reference.predicate_names, reference.action_names, steps)
    assert all(e.instances > 0 for e in evidence.values())
    assert domain_from_pddl(domain_to_pddl(domain)) == domain
    for action in reference.actions:
        learned = domain.action(action.name)
        assert action.preconditions <= learned.preconditions
        assert learned.add_effects == action.add_effects
        assert learned.delete_effects == action.delete_effects
    sample = sample_problem("stacking", 6, seed=11)
    result = solve(domain, sample.problem(domain, VOCAB))
    assert result.status is PlanStatus.SOLVED
    assert result.plan is not None
    result.plan.replay(reference, sample.problem(reference, VOCAB))


STACKS = [  # two stacks in which the held cube happened to be left of its target both times
    Step(
        GroundAction("stack", ("a", "b")),
        atoms("holding(a)", "clear(a)", "clear(b)", "left_of(a,b)", "touching(a,b)"),
        atoms("hand_empty()", "clear(a)", "on(a,b)", "left_of(a,b)", "touching(a,b)"),
    ),
    Step(
        GroundAction("stack", ("c", "a")),
        atoms("holding(c)", "clear(c)", "clear(a)", "left_of(c,a)", "left_of(b,c)"),
        atoms("hand_empty()", "clear(c)", "on(c,a)", "left_of(c,a)", "touching(c,a)"),
    ),
]


def test_incidental_preconditions_are_dropped_and_static_ones_kept() -> None:
    keep = ["holding", "clear", "hand_empty", "on", "left_of", "touching"]
    plain = learn_operator(VOCAB.action("stack"), STACKS, keep, RAW).learned
    assert lifted("left_of(?o,?u)") in plain.preconditions  # the coincidence, before pruning
    domain, evidence = learn_domain(VOCAB, keep, ["stack"], STACKS, config=RAW)
    stack = domain.action("stack")
    # left_of changes in the demos (b moved from right to left of c) but no action changes it
    assert lifted("left_of(?o,?u)") not in stack.preconditions
    assert evidence["stack"].dropped == {lifted("left_of(?o,?u)")}
    assert {lifted("holding(?o)"), lifted("clear(?u)")} <= stack.preconditions
    # on(?o,?u) is added but nothing deletes it: `not on` cannot be planned for, so it goes
    assert lifted("on(?o,?u)") not in stack.negative_preconditions
    assert lifted("on(?o,?u)") in evidence["stack"].dropped_negative
    assert lifted("holding(?o)") in stack.delete_effects


def test_preconditions_over_predicates_that_never_change_survive_pruning() -> None:
    steps = [
        Step(
            GroundAction("stack", (o, u)),
            atoms("holding(" + o + ")", f"smaller({o},{u})"),
            atoms(f"on({o},{u})", f"smaller({o},{u})"),
        )
        for o, u in (("a", "b"), ("b", "c"))
    ]
    domain, evidence = learn_domain(VOCAB, ["holding", "on", "smaller"], ["stack"], steps)
    assert lifted("smaller(?o,?u)") in domain.action("stack").preconditions
    assert not evidence["stack"].dropped


def test_needed_negatives_drop_what_the_rest_rules_out() -> None:
    keep = {"clear", "on_table", "hand_empty", "holding", "on", "near"}
    needed = learn_operator(VOCAB.action("pick"), PICKS, keep)
    # no state had the hand empty while holding o: (not (holding ?o)) would change nothing
    assert needed.learned.negative_preconditions == frozenset()
    assert needed.redundant_negative == {lifted("holding(?o)")}
    assert needed.learned.add_effects == {lifted("holding(?o)")}
    effects = learn_operator(VOCAB.action("pick"), PICKS, keep, LearnConfig(negatives="effects"))
    assert effects.learned.negative_preconditions == {lifted("holding(?o)")}
    none = learn_operator(VOCAB.action("pick"), PICKS, keep, LearnConfig(negatives="none"))
    assert none.learned.negative_preconditions == frozenset()
    assert not none.redundant_negative


def test_every_kept_literal_reports_its_support() -> None:
    keep = {"clear", "on_table", "hand_empty", "holding", "on", "near"}
    evidence = learn_operator(VOCAB.action("pick"), PICKS, keep, RAW)
    assert evidence.support_of("preconditions", lifted("hand_empty()")) == 2
    assert evidence.support_of("negative_preconditions", lifted("holding(?o)")) == 2
    assert evidence.support_of("add_effects", lifted("holding(?o)")) == 2
    assert evidence.support_of("preconditions", lifted("near(?o)")) == 0  # not learned
    literals = {(s.part, s.atom) for s in evidence.support}
    learned = evidence.learned
    assert literals == {(part, a) for part in PARTS for a in getattr(learned, part)}


def _pick(obj: str, *pre: str) -> Step:
    state = atoms(*pre)
    return Step(GroundAction("pick", (obj,)), state, (state - atoms("hand_empty()")))


def test_a_share_of_the_instances_keeps_a_precondition_one_image_missed() -> None:
    # five picks of which one pre-image missed clear(o) for a tick
    picks = [_pick(o, f"clear({o})", "hand_empty()") for o in "abcd"]
    picks.append(_pick("e", "hand_empty()"))
    keep = {"clear", "hand_empty"}
    exact = learn_operator(VOCAB.action("pick"), picks, keep, RAW).learned
    assert lifted("clear(?o)") not in exact.preconditions
    tolerant = learn_operator(VOCAB.action("pick"), picks, keep, replace(RAW, support=0.8))
    assert lifted("clear(?o)") in tolerant.learned.preconditions
    assert tolerant.support_of("preconditions", lifted("clear(?o)")) == 4
    # below tolerant_from instances, the intersection stays exact whatever the share
    few = learn_operator(VOCAB.action("pick"), picks[3:], keep, replace(RAW, support=0.8))
    assert lifted("clear(?o)") not in few.learned.preconditions
    assert LearnConfig(support=0.8).required(2) == 2
    assert LearnConfig(support=0.8).required(5) == 4
    assert LearnConfig(support=0.8).required(10) == 8


@pytest.mark.parametrize(
    ("field", "value", "message"),
    [
        ("negatives", "all", "use needed, effects, observed, none"),
        ("support", 0.5, r"support must be in \(0.5, 1\]"),
        ("support", 1.5, r"support must be in \(0.5, 1\]"),
        ("tolerant_from", 0, "at least 1"),
        ("significance", 1.0, r"significance must be in \(0, 1\)"),
    ],
)
def test_a_bad_config_is_refused(field: str, value: object, message: str) -> None:
    with pytest.raises(InferenceError, match=message):
        LearnConfig(**{field: value})  # type: ignore[arg-type]


def test_too_many_views_keep_what_the_images_say(monkeypatch: pytest.MonkeyPatch) -> None:
    keep = {"clear", "on_table", "hand_empty", "holding", "on", "near"}
    monkeypatch.setattr("dominfer.inference.necessity.MAX_VIEWS", 1)
    evidence = learn_operator(VOCAB.action("pick"), PICKS, keep)
    raw = learn_operator(VOCAB.action("pick"), PICKS, keep, RAW)
    assert evidence.learned == raw.learned  # the negated add effects, nothing implied dropped
    assert not evidence.redundant and not evidence.redundant_negative


def test_a_precondition_unknown_in_one_demonstration_is_kept_as_uncertain() -> None:
    # the second pick did not see clear(b) (the tracker lost the top of b): that neither
    # confirms nor refutes clear(?o), so the pick that saw it keeps it; read closed-world, the
    # unlisted atom is false and the intersection drops it
    seen, blind = PICKS
    hidden = replace(
        blind, pre=blind.pre - atoms("clear(b)"), pre_unknown=atoms("clear(b)", "near(b,c)")
    )
    keep = {"clear", "on_table", "hand_empty", "holding"}
    evidence = learn_operator(VOCAB.action("pick"), [seen, hidden], keep, RAW)
    assert lifted("clear(?o)") in evidence.learned.preconditions
    assert evidence.uncertain("preconditions") == {lifted("clear(?o)")}
    certain = {s.atom for s in evidence.support if s.part == "preconditions" and s.certain}
    assert certain == {lifted("on_table(?o)"), lifted("hand_empty()")}
    assert evidence.support_of("preconditions", lifted("clear(?o)")) == 1
    closed = learn_operator(
        VOCAB.action("pick"), [seen, replace(hidden, pre_unknown=frozenset())], keep, RAW
    )
    assert lifted("clear(?o)") not in closed.learned.preconditions


def test_an_effect_seen_once_and_never_contradicted_is_kept() -> None:
    # a STRIPS add effect: holding(a) changed at the first pick; at the second it was not seen
    # before, and true after: consistent, so kept, and uncertain
    seen, other = PICKS
    blind = replace(other, pre=other.pre - atoms("hand_empty()"), pre_unknown=atoms("hand_empty()"))
    keep = {"clear", "on_table", "hand_empty", "holding"}
    evidence = learn_operator(VOCAB.action("pick"), [seen, blind], keep, RAW)
    assert evidence.learned.delete_effects == {lifted("on_table(?o)"), lifted("hand_empty()")}
    assert evidence.uncertain("delete_effects") == {lifted("hand_empty()")}
    assert evidence.learned.add_effects == {lifted("holding(?o)")}
    assert not evidence.uncertain("add_effects")
