"""``dominfer learn``: action models from symbolic trajectory files, printed or written as PDDL."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import typer

from dominfer.cli.output import failure, print_warning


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
            help="A reference domain: print precision and recall of positive and negative "
            "preconditions, add and delete effects, per action and averaged, with the counts "
            "learned/true/correct (an action never demonstrated is listed, not scored).",
        ),
    ] = None,
    negatives: Annotated[
        str,
        typer.Option(
            "--negatives",
            help="Negative preconditions: 'needed' (those the rest of the precondition does not "
            "already rule out in the observed states), 'effects' (every negated add effect), "
            "'observed' (also atoms seen to hold but never just before the action) or 'none'.",
        ),
    ] = "needed",
    support: Annotated[
        float,
        typer.Option(
            "--support",
            help="Share of an action's instances a literal must hold in, in (0.5, 1]; below 1 "
            "tolerates an image that missed a true atom (exact below 3 instances).",
        ),
    ] = 1.0,
    keep_implied: Annotated[
        bool,
        typer.Option(
            "--keep-implied",
            help="Keep positive preconditions that the rest implies in every observed state.",
        ),
    ] = False,
    observability: Annotated[
        str,
        typer.Option(
            "--observability",
            help="How a literal that a state lists neither as true nor as (not …) reads: 'full' "
            "(false: the closed world) or 'partial' (not observed: it neither confirms nor "
            "refutes a precondition or an effect).",
        ),
    ] = "full",
    chances: Annotated[
        str,
        typer.Option(
            "--chances",
            help="How an action not taken where it applied counts: 'uniform' (random walks: as "
            "evidence) or 'purposeful' (plans: only where it would have changed something, and "
            "no negative precondition on an atom the action does not add).",
        ),
    ] = "uniform",
) -> None:
    """Learn the preconditions and effects of DOMAIN's actions from TRAJECTORIES.

    Every trajectory is read and checked against DOMAIN first; then dominfer's
    generator (lifted intersection of pre-images, effects from what changed)
    learns each action from all of them and keeps a literal only where the
    rest of the precondition does not already decide it in every observed
    state (no (not (holding ?x)) beside (handempty)). The learned domain is PDDL that Fast
    Downward accepts: printed on standard output, or written to --out (never
    half-written). A summary per action goes to standard error (standard output
    with --out).

    With --observability partial, a literal a state lists neither way is
    unknown: the learner fills in what the traces decide by inertia, learns
    from what was seen, and reports how many kept literals rest on instances
    that did not observe them (uncertain) beside those every instance saw.

    Example:

      dominfer learn domain.pddl walk1.traj walk2.traj --out learned.pddl --report report.json

    Exit status: 0 when the domain was learned; 1 when an input is malformed
    or does not fit the domain, with the file, line and column on standard
    error; 2 for a usage error.
    """
    from dominfer.atomic import atomic_write_text
    from dominfer.inference.learn import (
        compare,
        learn_from_trajectories,
        learn_report,
        learn_summary,
    )
    from dominfer.inference.necessity import CHANCE_MODELS
    from dominfer.inference.operators import NEGATIVE_RULES, LearnConfig
    from dominfer.logic.pddl_io import domain_to_pddl, read_domain
    from dominfer.logic.trajectory_file import OBSERVABILITY, read_trajectory

    if negatives not in NEGATIVE_RULES:
        raise typer.BadParameter(f"choose {', '.join(NEGATIVE_RULES)}", param_hint="--negatives")
    if not 0.5 < support <= 1.0:
        raise typer.BadParameter("choose a share in (0.5, 1]", param_hint="--support")
    if observability not in OBSERVABILITY:
        raise typer.BadParameter(f"choose {', '.join(OBSERVABILITY)}", param_hint="--observability")
    if chances not in CHANCE_MODELS:
        raise typer.BadParameter(f"choose {', '.join(CHANCE_MODELS)}", param_hint="--chances")
    config = LearnConfig(
        negatives=negatives, support=support, drop_implied=not keep_implied, chances=chances
    )
    signatures = read_domain(domain)
    traces = [read_trajectory(path, signatures, observability) for path in trajectories]
    reference = read_domain(truth) if truth is not None else None
    result = learn_from_trajectories(signatures, traces, config=config)
    score = None if reference is None else compare(result.domain, reference, result.unseen)
    text = domain_to_pddl(result.domain)
    # everything is computed before anything is written: a failure writes neither file
    writes: list[tuple[Path, str]] = [] if out is None else [(out, text)]
    if report is not None:
        value = learn_report(result, [str(p) for p in trajectories], score)
        writes.append((report, json.dumps(value, indent=2) + "\n"))
    try:
        for path, content in writes:
            atomic_write_text(path, content)
    except OSError as exc:
        raise failure(f"cannot write {exc.filename}: {exc.strerror}") from exc
    if out is None:
        typer.echo(text, nl=False)
    for line in learn_summary(result, score):  # beside a domain on standard output: standard error
        typer.echo(line, err=out is None)
    for name in result.unseen:
        print_warning(f"{name} was never demonstrated; it keeps its bare signature", lead="; ")
    if out is not None:
        typer.echo(f"; wrote {out}" + (f" and {report}" if report is not None else ""))
