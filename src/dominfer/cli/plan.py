"""``dominfer plan``: solve a PDDL problem with Fast Downward and print the plan."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from dominfer.cli.output import failure
from dominfer.errors import DominferError, LogicError
from dominfer.logic.pddl_io import read_domain, read_problem
from dominfer.planning import PlannerConfig, PlanStatus, solve

_FAILURE = {
    PlanStatus.UNSOLVABLE: "no plan: the problem is unsolvable in this domain",
    PlanStatus.TIMEOUT: "no plan: the planner ran out of time",
    PlanStatus.ERROR: "no plan: the planner failed",
}


def plan(
    domain: Annotated[
        Path,
        typer.Argument(
            help="PDDL domain file (STRIPS with typing and negative preconditions).",
            show_default=False,
        ),
    ],
    problem: Annotated[
        Path, typer.Argument(help="PDDL problem file for that domain.", show_default=False)
    ],
    optimal: Annotated[
        bool,
        typer.Option(
            "--optimal",
            help="Find a shortest plan (A* with LM-cut); slower. Default: the first plan of LAMA.",
        ),
    ] = False,
    timeout: Annotated[
        float,
        typer.Option("--timeout", help="Give up after this many seconds of wall-clock time."),
    ] = 60.0,
) -> None:
    """Solve PROBLEM in DOMAIN with Fast Downward and print the plan.

    Prints the plan one step per line, as Fast Downward writes it, then a
    '; solved: N steps in T s' comment line, so the output is a plan file.
    Each plan is checked step by step against the domain before it is printed.

    Example (a bundled 6-block problem):

      dominfer plan examples/blocksworld/domain.pddl examples/blocksworld/problem.pddl

    Exit status: 0 when a plan was found; 1 when there is none (unsolvable,
    out of time, planner error) or a file is malformed, with the reason on
    standard error; 2 for a usage error.
    """
    try:
        config = PlannerConfig(optimal=optimal, timeout_s=timeout)
    except DominferError as exc:
        raise typer.BadParameter(str(exc), param_hint="'--timeout'") from exc
    parsed_domain = read_domain(domain)
    parsed_problem = read_problem(problem)
    try:
        parsed_problem.check_against(parsed_domain)
    except LogicError as exc:
        raise failure(exc, prefix=f"{problem} does not fit the domain in {domain}: ") from exc
    result = solve(domain, problem, config)  # the planner reads the files as they are
    if result.plan is None:
        typer.echo(f"; {result.summary()}")
        raise failure(f"{_FAILURE[result.status]}: {result.message}")
    try:
        result.plan.replay(parsed_domain, parsed_problem)
    except LogicError as exc:  # Fast Downward and dominfer disagree about the domain
        raise failure(exc, prefix="the plan Fast Downward found does not check out: ") from exc
    for step in result.plan:
        typer.echo(step.to_pddl())
    typer.echo(f"; {result.summary()}")
