"""Plans: sequences of ground actions, and their replay on the symbolic state."""

from __future__ import annotations

from collections.abc import Iterable, Iterator
from dataclasses import dataclass

from dominfer.errors import LogicError, PlanValidationError
from dominfer.logic.action import GroundAction, GroundOperator, State
from dominfer.logic.domain import Domain
from dominfer.logic.problem import Problem


@dataclass(frozen=True, order=True)
class Plan:
    """A sequence of ground actions."""

    steps: tuple[GroundAction, ...] = ()

    def __init__(self, steps: Iterable[GroundAction] = ()) -> None:
        object.__setattr__(self, "steps", tuple(steps))

    def __len__(self) -> int:
        return len(self.steps)

    def __iter__(self) -> Iterator[GroundAction]:
        return iter(self.steps)

    def __getitem__(self, index: int) -> GroundAction:
        return self.steps[index]

    def __str__(self) -> str:
        return "\n".join(f"{i:3d}: {s}" for i, s in enumerate(self.steps))

    def to_text(self) -> str:
        """The plan in Fast Downward's ``sas_plan`` format."""
        lines = [s.to_pddl() for s in self.steps]
        lines.append(f"; cost = {len(self.steps)} (unit cost)")
        return "\n".join(lines) + "\n"

    @classmethod
    def from_text(cls, text: str, source: str = "<plan>") -> Plan:
        """Parse Fast Downward's ``sas_plan`` text: a ``(name arg …)`` per line, ``;`` comments."""
        steps = []
        for lineno, raw in enumerate(text.splitlines(), start=1):
            line = raw.split(";", 1)[0].strip()
            if not line:
                continue
            if not (line.startswith("(") and line.endswith(")")):
                raise LogicError(f"cannot read plan step {raw!r}", where=f"{source}:{lineno}")
            parts = line[1:-1].split()
            if not parts:
                raise LogicError("empty plan step", where=f"{source}:{lineno}")
            steps.append(GroundAction(parts[0].lower(), tuple(p.lower() for p in parts[1:])))
        return cls(steps)

    def operators(self, domain: Domain, problem: Problem) -> tuple[GroundOperator, ...]:
        """Ground every step, checking action names, arity and argument types."""
        ops = []
        for i, step in enumerate(self.steps):
            action = domain.action(step.name)
            if len(step.objects) != action.arity:
                raise PlanValidationError(
                    f"{step}: {action.name} takes {action.arity} arguments", step=i
                )
            for obj, param in zip(step.objects, action.parameters, strict=True):
                otype = problem.object(obj).type
                if not domain.types.is_subtype(otype, param.type):
                    raise PlanValidationError(
                        f"{step}: {obj} is a {otype}, ?{param.name} must be a {param.type}", step=i
                    )
            ops.append(action.instantiate(step.objects))
        return tuple(ops)

    def replay(
        self, domain: Domain, problem: Problem, check_goal: bool = True
    ) -> tuple[State, ...]:
        """Execute the plan from the problem's initial state.

        Returns the states visited, the initial one first. Raises :class:`PlanValidationError` at
        the first inapplicable step, or when the goal does not hold at the end.
        """
        state = problem.init
        states = [state]
        for i, op in enumerate(self.operators(domain, problem)):
            if not op.applicable(state):
                missing = sorted(op.preconditions - state)
                present = sorted(op.negative_preconditions & state)
                detail = "; ".join(
                    part
                    for part in (
                        "missing " + ", ".join(map(str, missing)) if missing else "",
                        "must not hold: " + ", ".join(map(str, present)) if present else "",
                    )
                    if part
                )
                raise PlanValidationError(f"{op.action} is not applicable: {detail}", step=i)
            state = op.apply(state)
            states.append(state)
        if check_goal and not problem.goal_holds(state):
            unmet = sorted(problem.goal - state) + sorted(problem.negative_goal & state)
            raise PlanValidationError(
                "goal does not hold at the end of the plan: " + ", ".join(map(str, unmet))
            )
        return tuple(states)
