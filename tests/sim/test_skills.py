from __future__ import annotations

from collections.abc import Iterator
from typing import Any

import numpy as np
import pytest

from dominfer.errors import SimError
from dominfer.logic import Atom, GroundAction
from dominfer.logic.registry import registry
from dominfer.logic.tasks import sample_problem, task
from dominfer.logic.vocabulary import Vocabulary
from dominfer.planning import solve
from dominfer.sim import primitives
from dominfer.sim.motion import MotionResult, plan_path
from dominfer.sim.skills import SkillFailure, SkillRunner
from dominfer.sim.world import Fidelity, World

VOCAB = Vocabulary.default()


def act(text: str) -> GroundAction:
    name, _, rest = text.partition("(")
    return GroundAction(name, tuple(a for a in rest.rstrip(")").split(",") if a))


@pytest.fixture
def stacking() -> Iterator[tuple[World, SkillRunner]]:
    with World(sample_problem("stacking", 3, seed=1)) as world:
        yield world, SkillRunner(world, np.random.default_rng(0))


def snapshot(world: World) -> dict[str, tuple[list[float], list[float]]]:
    return {n: (p.round(6).tolist(), q.round(6).tolist()) for n, (p, q) in world.poses().items()}


def test_every_vocabulary_action_has_a_skill() -> None:
    assert set(registry().skills) == set(VOCAB.action_names)


def test_pick_and_stack_change_the_classified_state(stacking: tuple[World, SkillRunner]) -> None:
    world, runner = stacking
    assert runner.execute(act("pick(block0)")).success
    state = world.state(VOCAB)
    assert Atom("holding", ("block0",)) in state
    assert Atom("hand_empty") not in state
    assert Atom("on_table", ("block0",)) not in state
    assert runner.execute(act("stack(block0,block1)")).success
    state = world.state(VOCAB)
    assert Atom("on", ("block0", "block1")) in state
    assert Atom("clear", ("block1",)) not in state
    assert Atom("hand_empty") in state
    assert runner.queries == 2
    assert [r.action.name for r in runner.results] == ["pick", "stack"]
    assert runner.results[1].start_ns == runner.results[0].end_ns
    assert world.clock_ns == runner.results[1].end_ns > 0


def test_pick_while_holding_is_a_typed_failure(stacking: tuple[World, SkillRunner]) -> None:
    world, runner = stacking
    assert runner.execute(act("pick(block0)")).success
    before = snapshot(world)
    result = runner.execute(act("pick(block1)"))
    assert result.failure is SkillFailure.PRECONDITION
    assert "already holds block0" in result.message
    assert snapshot(world) == before  # a failed skill changes nothing
    assert world.held == "block0"
    assert runner.queries == 2  # the failed call still counts as a query


def test_stack_onto_a_covered_cube_is_a_typed_failure(
    stacking: tuple[World, SkillRunner],
) -> None:
    world, runner = stacking
    for step in ("pick(block0)", "stack(block0,block1)", "pick(block2)"):
        assert runner.execute(act(step)).success, step
    result = runner.execute(act("stack(block2,block1)"))
    assert result.failure is SkillFailure.PRECONDITION
    assert "block1 is not clear: block0 rests on it" in result.message
    # picking the covered cube fails the same way
    assert runner.execute(act("put_down(block2)")).success
    result = runner.execute(act("pick(block1)"))
    assert result.failure is SkillFailure.PRECONDITION
    assert Atom("on", ("block0", "block1")) in world.state(VOCAB)


def test_place_without_holding_and_wrong_fixtures(stacking: tuple[World, SkillRunner]) -> None:
    _, runner = stacking
    result = runner.execute(act("put_down(block0)"))
    assert result.failure is SkillFailure.PRECONDITION
    assert "holds nothing, not block0" in result.message
    result = runner.execute(act("wash(block0)"))
    assert result.failure is SkillFailure.PRECONDITION
    assert "no sink" in result.message
    result = runner.execute(act("pick(table)"))
    assert result.failure is SkillFailure.PRECONDITION


def test_an_unreachable_object_gives_no_ik(stacking: tuple[World, SkillRunner]) -> None:
    world, runner = stacking
    world.set_pose("block2", (1.6, 0.0, 0.02), (0, 0, 0, 1))
    result = runner.execute(act("pick(block2)"))
    assert result.failure is SkillFailure.NO_IK
    assert world.held is None


def test_unknown_action_is_an_error(stacking: tuple[World, SkillRunner]) -> None:
    with pytest.raises(SimError, match="no skill for action 'juggle'"):
        stacking[1].execute(act("juggle(block0)"))


def test_wash_and_cook_change_properties_over_time() -> None:
    with World(sample_problem("cooking", 2, seed=0)) as world:
        runner = SkillRunner(world, np.random.default_rng(0))
        seen: list[float] = []
        runner.on_frame = lambda w: seen.append(w.property("food0", "dirt") or 0.0)
        for step in ("pick(food0)", "put_in_sink(food0)"):
            assert runner.execute(act(step)).success
        assert runner.execute(act("cook(food0)")).failure is SkillFailure.PRECONDITION
        assert runner.execute(act("wash(food0)")).success
        assert world.property("food0", "dirt") == 0.0
        assert Atom("cleaned", ("food0",)) in world.state(VOCAB)
        ramp = [d for d in seen if 0.0 < d < 1.0]
        assert len(ramp) > 10  # dirt fell gradually, frame by frame
        assert ramp == sorted(ramp, reverse=True)
        for step in ("pick(food0)", "put_on_stove(food0)", "cook(food0)"):
            assert runner.execute(act(step)).success, step
        assert Atom("cooked", ("food0",)) in world.state(VOCAB)


def test_pen_skills_draw_and_label() -> None:
    with World(sample_problem("painting", 2, seed=0)) as world:
        runner = SkillRunner(world, np.random.default_rng(0))
        assert runner.execute(act("draw(pen,paper0)")).failure is SkillFailure.PRECONDITION
        assert runner.execute(act("pick(pen)")).success
        assert runner.execute(act("draw(pen,paper0)")).success
        assert Atom("drawn", ("paper0",)) in world.state(VOCAB)
        assert Atom("holding", ("pen",)) in world.state(VOCAB)


def test_distractor_skills_run() -> None:
    with World(sample_problem("stacking", 2, seed=0)) as world:
        runner = SkillRunner(world, np.random.default_rng(0))
        before, _ = world.pose("block0")
        assert runner.execute(act("push(block0)")).success
        after, _ = world.pose("block0")
        assert after[0] == pytest.approx(before[0] + 0.05)
        assert runner.execute(act("inspect(block1)")).success
        assert runner.execute(act("rotate(block1)")).success
        assert Atom("on_table", ("block1",)) in world.state(VOCAB)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["unstacking", "hanoi"])
def test_both_fidelities_reach_the_same_logical_outcome(name: str) -> None:
    sample = sample_problem(name, 3, seed=2)
    domain = task(name).reference_domain()
    plan = solve(domain, sample.problem(domain, VOCAB)).plan
    assert plan is not None
    finals = []
    for fidelity in (Fidelity.KINEMATIC, Fidelity.FULL):
        with World(sample, fidelity) as world:
            runner = SkillRunner(world, np.random.default_rng(0))
            for step in plan:
                assert runner.execute(step).success, (fidelity, step)
            finals.append({a for a in world.state(VOCAB) if a.predicate in domain.predicate_names})
    assert finals[0] == finals[1]
    assert sample.goal <= finals[0]


def test_the_runner_names_the_motion_planner(monkeypatch: pytest.MonkeyPatch) -> None:
    """FULL-fidelity moves are planned by the runner's planner; an unknown one is an error."""
    asked: list[str] = []

    def spy(*args: object, **kwargs: Any) -> MotionResult:
        asked.append(kwargs["planner"])
        return plan_path(*args, **kwargs)

    monkeypatch.setattr(primitives, "plan_path", spy)
    with World(sample_problem("stacking", 3, seed=1), Fidelity.FULL) as world:
        runner = SkillRunner(world, np.random.default_rng(0), motion_planner="bitstar")
        assert runner.execute(act("pick(block0)")).success
        assert asked and set(asked) == {"bitstar"}
        with pytest.raises(SimError, match=r"unknown motion planner 'prm' \(known: rrtconnect"):
            SkillRunner(world, np.random.default_rng(0), motion_planner="prm")


def test_a_disk_does_not_rest_on_a_smaller_one() -> None:
    with World(sample_problem("hanoi", 3, seed=0)) as world:
        runner = SkillRunner(world, np.random.default_rng(0))
        for step in ("unstack(disk0,disk1)", "stack(disk0,peg_b)", "unstack(disk1,disk2)"):
            assert runner.execute(act(step)).success, step
        result = runner.execute(act("stack(disk1,disk0)"))
        assert result.failure is SkillFailure.PRECONDITION
        assert "would overhang disk0" in result.message
        assert runner.execute(act("stack(disk1,peg_c)")).success


# --- a plugin's skills -------------------------------------------------------------------------


@pytest.mark.usefixtures("isolated_registry")
def test_a_plugin_skill_composes_the_primitives_and_fails_through_them(
    stacking: tuple[World, SkillRunner],
) -> None:
    from dominfer.plugins import Motion, Plugin

    p = Plugin("zz_skills", version="1")
    p.action("zz_lift", [("o", "movable")])
    p.action("zz_refuse", [("o", "movable")])

    @p.skill("zz_lift")
    def zz_lift(m: Motion, o: str) -> None:
        m.pick(o)
        m.place_on_table(o)

    @p.skill("zz_refuse")
    def zz_refuse(m: Motion, o: str) -> None:
        m.fail(SkillFailure.NO_PLACEMENT, f"nowhere to put {o}")

    world, runner = stacking
    before = snapshot(world)
    assert runner.execute(act("zz_lift(block0)")).success
    assert snapshot(world)["block0"] != before["block0"]
    refused = runner.execute(act("zz_refuse(block1)"))
    assert (
        refused.failure is SkillFailure.NO_PLACEMENT and refused.message == "nowhere to put block1"
    )


@pytest.mark.usefixtures("isolated_registry")
def test_a_plugin_skill_that_raises_something_else_names_the_plugin(
    stacking: tuple[World, SkillRunner],
) -> None:
    from dominfer.plugins import Motion, Plugin

    p = Plugin("zz_broken", version="1")
    p.action("zz_oops", [("o", "movable")])

    @p.skill("zz_oops")
    def zz_oops(m: Motion, o: str) -> None:
        raise ValueError(f"cannot reach {o}")

    world, runner = stacking
    before = snapshot(world)
    with pytest.raises(SimError, match=r"the skill of zz_oops\(block0\) \(plugin 'zz_broken'\) "
                       r"raised ValueError: cannot reach block0; a skill that cannot run calls "
                       r"motion.fail"):  # fmt: skip
        runner.execute(act("zz_oops(block0)"))
    assert snapshot(world) == before  # the world is as it was
