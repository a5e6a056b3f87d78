from __future__ import annotations

from itertools import combinations
from math import hypot

import pytest

from dominfer.errors import LogicError, UnknownNameError
from dominfer.logic import Atom
from dominfer.logic.object_models import WORKSPACE_RADIUS
from dominfer.logic.registry import registry
from dominfer.logic.tasks import (
    MAX_OBJECTS,
    PAPER_MAX_OBJECTS,
    TASKS,
    sample_problem,
    task,
)
from dominfer.logic.vocabulary import Vocabulary
from dominfer.planning import PlanStatus, solve

BASIC = {
    "stacking", "unstacking", "sorting", "washing", "grilling", "cooking", "table_cleaning",
    "painting", "hanoi",
}  # fmt: skip
COMPOSED = {"unpack_and_cook", "cook_and_plate", "labeling"}


def test_the_twelve_tasks() -> None:
    assert {t.name for t in TASKS.values() if not t.composed} == BASIC
    assert {t.name for t in TASKS.values() if t.composed} == COMPOSED
    with pytest.raises(UnknownNameError, match="known tasks: cook_and_plate"):
        task("juggling")


def test_every_task_is_the_registry_s_entry_of_dominfer_s_plugin() -> None:
    assert list(TASKS) == list(registry().tasks)
    for name, t in TASKS.items():
        assert t is registry().task(name) and t.description == t.info.description
        assert t.plugin == "dominfer" and t.reference_pddl is not None


def test_same_seed_same_problem_other_seed_other_problem() -> None:
    for name in TASKS:
        a, b = sample_problem(name, 4, 7), sample_problem(name, 4, 7)
        assert a == b
        if name in ("hanoi", "unpack_and_cook"):
            continue  # one tower on the first peg, food on the bin's grid: no choice to draw
        c = sample_problem(name, 4, 8)
        assert [o.position for o in a.movables] != [o.position for o in c.movables], name


@pytest.mark.parametrize("name", sorted(TASKS))
def test_problems_up_to_the_tasks_maximum_are_laid_out_collision_free(name: str) -> None:
    for n in range(task(name).min_objects, task(name).max_objects + 1):
        problem = sample_problem(name, n, seed=n)
        assert len(problem.movables) == n
        on_table = [o for o in problem.movables if abs(o.position[2] - o.size[2] / 2) < 1e-9]
        for o in problem.movables:
            assert hypot(o.position[0], o.position[1]) < WORKSPACE_RADIUS + 0.05, o
        for a, b in combinations(on_table, 2):
            apart_x = abs(a.position[0] - b.position[0]) >= (a.size[0] + b.size[0]) / 2
            apart_y = abs(a.position[1] - b.position[1]) >= (a.size[1] + b.size[1]) / 2
            assert apart_x or apart_y, (name, n, a.name, b.name)


@pytest.mark.parametrize("name", sorted(TASKS))
def test_every_sampled_problem_is_solvable_by_its_reference_domain(name: str) -> None:
    vocab = Vocabulary.default()
    domain = task(name).reference_domain()
    for n in (2, 5, PAPER_MAX_OBJECTS):
        sample = sample_problem(name, n, seed=3)
        problem = sample.problem(domain, vocab)
        problem.check_against(domain)
        result = solve(domain, problem)
        assert result.status is PlanStatus.SOLVED, (name, n, result.message)
        assert result.plan is not None
        result.plan.replay(domain, problem)  # raises unless the plan reaches the goal


def test_goals_are_vocabulary_atoms_not_yet_true() -> None:
    vocab = Vocabulary.default()
    for name in TASKS:
        sample = sample_problem(name, 3, seed=0)
        for atom in sample.goal:
            assert atom.predicate in vocab.predicate_names
        assert not sample.goal <= sample.initial_state(vocab), name


def test_initial_states_as_the_classifiers_see_them() -> None:
    vocab = Vocabulary.default()
    stacking = sample_problem("stacking", 3, seed=1).initial_state(vocab)
    for i in range(3):
        assert Atom("on_table", (f"block{i}",)) in stacking
        assert Atom("clear", (f"block{i}",)) in stacking
    assert Atom("hand_empty") in stacking
    hanoi = sample_problem("hanoi", 3, seed=1).initial_state(vocab)
    assert {Atom("on", ("disk0", "disk1")), Atom("on", ("disk2", "peg_a"))} <= hanoi
    assert Atom("smaller", ("disk0", "disk2")) in hanoi
    assert Atom("smaller", ("disk2", "peg_c")) in hanoi
    assert Atom("clear", ("peg_b",)) in hanoi
    unpack = sample_problem("unpack_and_cook", 4, seed=1).initial_state(vocab)
    assert all(Atom("in_bin", (f"food{i}",)) in unpack for i in range(4))
    assert not any(Atom("on_table", (f"food{i}",)) in unpack for i in range(4))


def test_object_count_is_checked() -> None:
    with pytest.raises(LogicError, match="2 to 12 objects, got 13"):
        sample_problem("stacking", 13, 0)
    with pytest.raises(LogicError, match="2 to 9 objects, got 10"):
        sample_problem("washing", 10, 0)  # the sink holds nine
    with pytest.raises(LogicError, match="got 1"):
        sample_problem("hanoi", 1, 0)


def test_reference_domains_use_the_vocabulary() -> None:
    vocab = Vocabulary.default()
    for t in TASKS.values():
        domain = t.reference_domain()
        assert domain.types == vocab.types
        for predicate in domain.predicates:
            assert predicate == vocab.predicate(predicate.name)
        for action in domain.actions:
            skill = vocab.action(action.name.split("__")[0])
            assert action.parameters == skill.parameters, action.name


def test_crowded_draws_are_drawn_again_so_every_seed_gives_a_problem() -> None:
    # painting's 9 objects (sheets of paper 9×12 cm) once left no room on some seeds
    for seed in range(7900, 7910):
        first = sample_problem("painting", 9, seed)
        assert first.n_objects == 9
        assert sample_problem("painting", 9, seed) == first  # still one problem per seed


def test_problems_up_to_nine_objects_are_those_sampled_before_the_limit_rose() -> None:
    """Raising the limit beyond the paper's nine must not change any existing problem: the
    same seed gives the same problem as before (a digest of problems sampled then)."""
    import hashlib
    import json

    digest = hashlib.sha256()
    for name in sorted(TASKS):
        for n in (2, 5, 9):
            for seed in (0, 7, 1000):
                value = json.loads(sample_problem(name, n, seed).to_json())
                value.pop("format"), value.pop("seed")  # fields the file format gained since
                digest.update(json.dumps(value, sort_keys=True).encode())
    assert digest.hexdigest() == "0bf3a0edd0f87fc22a4583fe1cbe84659a237410f518ca06cb8a4d458d4ac922"


def test_the_largest_task_takes_fifteen_objects() -> None:
    assert max(t.max_objects for t in TASKS.values()) == MAX_OBJECTS == 15
    assert sample_problem("labeling", 15, 0).n_objects == 15
