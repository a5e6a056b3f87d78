"""``dominfer learn``: action models from symbolic trajectory files, printed or written as PDDL."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import typer

from dominfer.errors import DominferError


def _fail(message: str) -> typer.Exit:
    typer.secho(f"error: {message}", fg=typer.colors.RED, err=True)
    return typer.Exit(1)


def learn(
    domain: Annotated[
        Path,
        typer.Argument(
            help="PDDL domain: its types, predicates and action signatures (bodies are ignored).",
            show_default=False,
        ),
    ],
    trajectories: Annotated[
        list[Path],
        typer.Argument(
            help="Trajectory files: (:trajectory (:objects …) (:init …) (:action (…)) (:state …) …)"
            " or the variant that opens with (:state …) and lists no objects.",
            show_default=False,
        ),
    ],
    out: Annotated[
        Path | None,
        typer.Option("--out", "-o", help="Write the learned domain here instead of printing it."),
    ] = None,
    report: Annotated[
        Path | None,
        typer.Option(
            "--report", help="Write a JSON report: per action, instances seen and literals kept."
        ),
    ] = None,
    truth: Annotated[
        Path | None,
        typer.Option(
            "--truth",
            help="A reference domain: print precision and recall of every learned action.",
        ),
    ] = None,
    negatives: Annotated[
        str,
        typer.Option(
            "--negatives",
            help="Negative preconditions: 'effects' (negated add effects only) or 'observed' "
            "(also atoms seen to hold at times but never just before the action; for many traces).",
        ),
    ] = "effects",
) -> None:
    """Learn the preconditions and effects of DOMAIN's actions from TRAJECTORIES.

    Every trajectory is read and checked against DOMAIN first; then dominfer's
    generator (lifted intersection of pre-images, effects from what changed)
    learns each action from all of them. The learned domain is PDDL that Fast
    Downward accepts: printed on standard output, or written to --out (never
    half-written). A summary per action goes to standard error (standard output
    with --out).

    Example:

      dominfer learn domain.pddl walk1.traj walk2.traj --out learned.pddl --report report.json

    Exit status: 0 when the domain was learned; 1 when an input is malformed
    or does not fit the domain, with the file, line and column on standard
    error; 2 for a usage error.
    """
    from dominfer.atomic import atomic_write_text
    from dominfer.inference.learn import compare, learn_from_trajectories, learn_report
    from dominfer.inference.operators import NEGATIVE_RULES

    if negatives not in NEGATIVE_RULES:
        raise typer.BadParameter(f"choose {' or '.join(NEGATIVE_RULES)}", param_hint="--negatives")
    from dominfer.logic.pddl_io import domain_to_pddl, read_domain
    from dominfer.logic.trajectory_file import read_trajectory

    try:
        signatures = read_domain(domain)
        traces = [read_trajectory(path, signatures) for path in trajectories]
        reference = read_domain(truth) if truth is not None else None
        result = learn_from_trajectories(signatures, traces, negatives=negatives)
        scores = compare(result.domain, reference) if reference is not None else ()
        text = domain_to_pddl(result.domain)
    except DominferError as exc:
        raise _fail(str(exc)) from exc
    err = out is None  # the summary must not mix with a domain printed on standard output
    try:
        if out is not None:
            atomic_write_text(out, text)
        if report is not None:
            value = learn_report(result, [str(p) for p in trajectories], scores)
            atomic_write_text(report, json.dumps(value, indent=2) + "\n")
    except OSError as exc:
        raise _fail(f"cannot write {exc.filename}: {exc.strerror}") from exc
    if out is None:
        typer.echo(text, nl=False)
    typer.echo(
        f"; learned {len(result.evidence)} action(s) from {result.trajectories} "
        f"trajectory file(s), {result.transitions} step(s)",
        err=err,
    )
    by_name = {s.action: s for s in scores}
    for e in result.evidence:
        learned = e.learned
        line = (
            f";   {e.action}: {e.instances} instance(s)"
            + (f", {e.skipped} skipped (repeated arguments)" if e.skipped else "")
            + f"; pre {len(learned.preconditions)}, not-pre {len(learned.negative_preconditions)}"
            + f", add {len(learned.add_effects)}, del {len(learned.delete_effects)}"
        )
        score = by_name.get(e.action)
        if score is not None:
            line += (
                f"; precondition P {score.precondition.precision:.2f} "
                f"R {score.precondition.recall:.2f}, effect P {score.effect.precision:.2f} "
                f"R {score.effect.recall:.2f}"
            )
        typer.echo(line, err=err)
    for name in result.unseen:
        typer.secho(
            f"; warning: {name} was never demonstrated; it keeps its bare signature",
            fg=typer.colors.YELLOW,
            err=True,
        )
    if out is not None:
        typer.echo(f"; wrote {out}" + (f" and {report}" if report is not None else ""))
