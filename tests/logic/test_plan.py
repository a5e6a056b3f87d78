from __future__ import annotations

import pytest

from dominfer.errors import LogicError, PlanValidationError
from dominfer.logic import GroundAction, Plan
from tests.conftest import gripper_domain, gripper_problem

GOOD = Plan(
    [
        GroundAction("pick", ("ball0", "a")),
        GroundAction("move", ("a", "b")),
        GroundAction("drop", ("ball0", "b")),
        GroundAction("move", ("b", "a")),
        GroundAction("pick", ("ball1", "a")),
        GroundAction("move", ("a", "b")),
        GroundAction("drop", ("ball1", "b")),
    ]
)


def test_replay_visits_every_state_and_reaches_the_goal() -> None:
    states = GOOD.replay(gripper_domain(), gripper_problem())
    assert len(states) == len(GOOD) + 1
    assert gripper_problem().goal <= states[-1]
    assert states[0] == gripper_problem().init


def test_replay_names_the_failing_step_and_missing_atoms() -> None:
    bad = Plan([GroundAction("pick", ("ball0", "a")), GroundAction("pick", ("ball1", "a"))])
    with pytest.raises(
        PlanValidationError, match=r"plan step 1: pick\(ball1,a\).*missing free\(\)"
    ) as e:
        bad.replay(gripper_domain(), gripper_problem())
    assert e.value.step == 1


def test_replay_checks_the_goal() -> None:
    short = Plan(GOOD.steps[:3])
    with pytest.raises(PlanValidationError, match=r"goal does not hold.*at\(ball1,b\)"):
        short.replay(gripper_domain(), gripper_problem())
    assert len(short.replay(gripper_domain(), gripper_problem(), check_goal=False)) == 4


def test_replay_checks_argument_types() -> None:
    bad = Plan([GroundAction("pick", ("a", "b"))])
    with pytest.raises(PlanValidationError, match=r"a is a room, \?b must be a ball"):
        bad.replay(gripper_domain(), gripper_problem())


def test_sas_plan_text_round_trip() -> None:
    text = GOOD.to_text()
    assert text.splitlines()[0] == "(pick ball0 a)"
    assert text.splitlines()[-1] == "; cost = 7 (unit cost)"
    assert Plan.from_text(text) == GOOD
    assert Plan.from_text("(PICK Ball0 A)\n") == Plan([GroundAction("pick", ("ball0", "a"))])


def test_sas_plan_parse_error_names_the_line() -> None:
    with pytest.raises(LogicError, match=r"plan\.txt:2"):
        Plan.from_text("(pick ball0 a)\npick ball1 a\n", source="plan.txt")
