"""``dominfer run``: run a trained policy closed-loop in simulation (``bc`` now)."""

from __future__ import annotations

from pathlib import Path

import typer
from rich.console import Console
from rich.table import Table

from dominfer.cli.options import parse_fidelity
from dominfer.cli.output import reports_errors

app = typer.Typer(
    help="Run trained policies closed-loop in simulation.",
    no_args_is_help=True,
)


@app.command("bc")
@reports_errors
def bc(
    model: Path = typer.Argument(..., help="Policy folder written by `dominfer train bc`."),
    problem: list[Path] = typer.Option(
        [], "--problem", "-p", help="Problem JSON file (repeatable); else a sampled problem."
    ),
    objects: int = typer.Option(2, "--objects", "-n", help="Movable objects of a sampled problem."),
    seed: int = typer.Option(0, "--seed", "-s", help="Seed of the first sampled problem."),
    count: int = typer.Option(1, "--count", "-k", min=1, help="Sample K problems, seeds S..S+K-1."),
    max_steps: int = typer.Option(
        0, "--max-steps", min=0, help="Step budget (0: 10 per movable object + 20)."
    ),
    timeout: float = typer.Option(30.0, "--timeout", help="Wall-clock limit per problem, s."),
    fidelity: str = typer.Option(
        "kinematic", "--fidelity", help="kinematic (IK at key poses) or full (planned paths)."
    ),
    skill_seed: int = typer.Option(0, "--skill-seed", help="Seed of the skills' random choices."),
    show_actions: bool = typer.Option(
        False, "--actions", help="Print the actions each run executed."
    ),
) -> None:
    """Observe the simulated state, let the policy choose an action, run its skill; until the
    goal holds in simulation, a skill fails, or the step budget or time limit runs out.

    Problems are sampled from the policy's own task unless --problem files are given (they must
    be of that task). Exit code 0 when every problem is solved, 1 otherwise.
    """
    from dominfer.logic.task_problem import read_task_problems
    from dominfer.logic.tasks import sample_problem
    from dominfer.models.bc.checkpoint import load_policy
    from dominfer.rollout.policy_run import RunConfig, run_policy

    mode = parse_fidelity(fidelity)
    if not timeout > 0:
        raise typer.BadParameter("must be positive", param_hint="--timeout")
    policy = load_policy(model)
    config = RunConfig(mode, max_steps or None, timeout, skill_seed)
    problems = (
        list(read_task_problems(problem))
        if problem
        else [sample_problem(policy.task, objects, s) for s in range(seed, seed + count)]
    )
    table = Table(
        title=f"dominfer run bc: {policy.task}, {policy.layout.variant} policy",
        title_justify="left",
    )
    for column in ("problem", "result", "steps", "skills", "time s", "reason"):
        table.add_column(column)
    failed = 0
    console = Console(width=140)
    for p in problems:
        outcome = run_policy(policy, p, config)
        failed += not outcome.success
        table.add_row(
            outcome.problem,
            "solved" if outcome.success else "[red]failed",
            f"{outcome.steps}/{outcome.budget}",
            str(outcome.skills),
            f"{outcome.time_s:.2f}",
            "" if outcome.success else outcome.describe(),
        )
        if show_actions:
            console.print(f"{outcome.problem}: {' '.join(str(a) for a in outcome.executed)}")
    console.print(table)
    typer.echo(f"{len(problems) - failed} of {len(problems)} solved")
    if failed:
        raise typer.Exit(1)
