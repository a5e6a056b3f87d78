"""``dominfer infer``: a planning domain from demonstrations, validated in simulation."""

from __future__ import annotations

from pathlib import Path

import typer
from rich.console import Console
from rich.table import Table

from dominfer.errors import DominferError


def infer(
    demos: list[Path] = typer.Argument(..., help="Demonstration logs (.mcap).", exists=True),
    task: str | None = typer.Option(
        None, "--task", "-t", help="The task (default: the one in the demos' scene metadata)."
    ),
    validation: int = typer.Option(3, "--validation", "-k", min=1, help="Validation problems."),
    objects: list[int] = typer.Option(
        [3], "--objects", "-n", help="Object counts of sampled validation problems (repeatable)."
    ),
    problems: list[Path] = typer.Option(
        [], "--problem", help="A validation problem file (JSON; repeatable) instead of sampling."
    ),
    prior: str = typer.Option("uniform", "--prior", help="uniform or oracle."),
    search: str = typer.Option("ours", "--search", help="ours, rib, contraction or hill-climbing."),
    fidelity: str = typer.Option("kinematic", "--fidelity", help="kinematic or full skills."),
    seed: int = typer.Option(0, "--seed", help="Seed of the validation sampler and the search."),
    out: Path = typer.Option(..., "--out", "-o", help="Output folder: domain.pddl, report.json."),
) -> None:
    """Ingest the demos, search the smallest domain that solves the validation problems with
    Fast Downward and the motion planners, and write domain.pddl and report.json."""
    from dominfer.atomic import atomic_write_text
    from dominfer.inference.priors import make_prior
    from dominfer.inference.report import report, report_json
    from dominfer.inference.search import SEARCHES, Candidate, run_search
    from dominfer.inference.validation import read_problems, sample_validation
    from dominfer.ingest import TrajectoryStep, ingest
    from dominfer.logic.pddl_io import write_domain
    from dominfer.logic.vocabulary import Vocabulary
    from dominfer.planning.tamp import TampConfig, TampValidator
    from dominfer.sim.world import Fidelity

    if search not in SEARCHES:
        raise typer.BadParameter(f"choose one of {', '.join(SEARCHES)}", param_hint="--search")
    try:
        mode = Fidelity(fidelity)
    except ValueError:
        raise typer.BadParameter("choose kinematic or full", param_hint="--fidelity") from None
    console = Console(stderr=True)
    vocabulary = Vocabulary.default()
    steps: list[TrajectoryStep] = []
    tasks: set[str] = set()
    for path in demos:
        result = ingest(path, vocabulary=vocabulary)
        steps.extend(result.trajectory.steps)
        if result.log.scene.task:
            tasks.add(result.log.scene.task)
        console.print(f"{path}: {len(result.trajectory)} actions ({result.method})")
    name = task or (tasks.pop() if len(tasks) == 1 else None)
    if problems:
        q_v = read_problems(problems)
    elif name is None:
        raise typer.BadParameter("name the task, or give --problem files", param_hint="--task")
    else:
        q_v = sample_validation(name, validation, tuple(objects), seed=1000 + seed)
    try:
        chosen = make_prior(prior)
        scores = chosen.scores(vocabulary, name)
    except DominferError as exc:
        raise typer.BadParameter(str(exc), param_hint="--prior") from None

    def show(candidate: Candidate) -> None:
        mark = "solved" if candidate.success else f"{candidate.solved}/{candidate.total}"
        console.print(
            f"  candidate {candidate.index:3d} {candidate.phase:8s} {candidate.change:28s} "
            f"|ω|={len(candidate.omega):2d} {mark:7s} queries {candidate.queries}"
        )

    console.print(f"searching ({search}, {prior} prior, {len(q_v)} validation problems) …")
    with TampValidator(q_v, vocabulary, TampConfig(fidelity=mode, seed=seed)) as validator:
        found = run_search(search, vocabulary, steps, validator, scores, seed, on_candidate=show)
    out.mkdir(parents=True, exist_ok=True)
    write_domain(out / "domain.pddl", found.domain)
    value = report(
        found,
        task=name,
        prior=prior,
        scores=scores,
        demos=[str(d) for d in demos],
        validation=[f"{p.task}-{p.n_objects}-{p.seed}" for p in q_v],
        problems=q_v,
    )
    atomic_write_text(out / "report.json", report_json(value))
    table = Table(title=f"dominfer infer: {name or 'custom'}", title_justify="left")
    for column in ("method", "solved Q_v", "|ω|", "candidates", "queries", "cached", "FD calls"):
        table.add_column(column)
    table.add_column("time s")
    table.add_row(
        found.method,
        "yes" if found.success else "no",
        str(len(found.omega)),
        str(len(found.trace)),
        str(found.queries),
        str(found.cached_queries),
        str(found.task_planner_calls),
        f"{found.time_s:.1f}",
    )
    Console(width=120).print(table)
    typer.echo(f"ω = {found.omega}")
    typer.echo(f"wrote {out / 'domain.pddl'}, {out / 'report.json'}")
    if not found.success:
        typer.secho("no domain set solved the validation problems", fg=typer.colors.RED, err=True)
        raise typer.Exit(1)
