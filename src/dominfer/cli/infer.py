"""``dominfer infer``: a planning domain from demonstrations, validated in simulation."""

from __future__ import annotations

from pathlib import Path

import typer
from rich.console import Console
from rich.table import Table

from dominfer.cli.options import parse_fidelity
from dominfer.cli.output import failure
from dominfer.cli.scene_option import FRAME_NAME, GRIPPER_FRAME, POSE_TOPIC, SCENE, log_reader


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
        [],
        "--problem",
        help="A validation problem file (JSON; repeatable) instead of sampling: problems of "
        "your own setup (dominfer problem from-log makes one from two still scenes).",
    ),
    from_scene: bool = typer.Option(
        False,
        "--validation-from-scene",
        help="Sample the validation problems with the demos' table size and object sizes "
        "instead of the simulator's (0.9 × 1.2 m table, 4 cm cubes).",
    ),
    prior: str = typer.Option(
        "gat",
        "--prior",
        help="gat (the learned estimators), uniform or oracle (the reference domain: tests only).",
    ),
    model: Path | None = typer.Option(
        None,
        "--model",
        help="The gat prior's model folder (dominfer train estimator); default: the shipped one.",
        exists=True,
        file_okay=False,
    ),
    search: str = typer.Option("ours", "--search", help="ours, rib, contraction or hill-climbing."),
    probes: int = typer.Option(
        3, "--probes", min=0, help="Probes per validation problem (0: none)."
    ),
    negatives: str = typer.Option(
        "needed", "--negatives", help="Negative preconditions: needed, effects, observed or none."
    ),
    support: float = typer.Option(
        1.0, "--support", help="Share of instances a literal must hold in (noisy demos: 0.9)."
    ),
    fidelity: str = typer.Option("kinematic", "--fidelity", help="kinematic or full skills."),
    motion_planner: str = typer.Option(
        "rrtconnect",
        "--motion-planner",
        help="OMPL planner of full-fidelity paths: rrtconnect or bitstar.",
    ),
    seed: int = typer.Option(0, "--seed", help="Seed of the validation sampler and the search."),
    out: Path = typer.Option(..., "--out", "-o", help="Output folder: domain.pddl, report.json."),
    scene: Path | None = SCENE,
    pose_topic: list[str] = POSE_TOPIC,
    frame_name: list[str] = FRAME_NAME,
    gripper_frame: str | None = GRIPPER_FRAME,
) -> None:
    """Ingest the demos, search the smallest domain that solves the validation problems with
    Fast Downward and the motion planners, and write domain.pddl and report.json.

    Before the search it says which model the gat prior loaded and where the validation
    problems come from: sampled by the task's sampler in the simulator's setting (its table,
    its object sizes) unless --validation-from-scene samples them in the demos' own, or
    --problem gives them. A demo in which no action is found stops it, with why.
    """
    from dominfer.inference.operators import LearnConfig
    from dominfer.inference.pipeline import InferConfig
    from dominfer.inference.pipeline import infer as run
    from dominfer.inference.priors import PRIORS
    from dominfer.inference.search import SEARCHES, Candidate
    from dominfer.inference.validation import ValidationSource
    from dominfer.ingest import IngestConfig, IngestResult
    from dominfer.logic.task_problem import read_task_problems
    from dominfer.planning.execute import TampConfig

    if search not in SEARCHES:
        raise typer.BadParameter(f"choose one of {', '.join(SEARCHES)}", param_hint="--search")
    if prior not in PRIORS:
        raise typer.BadParameter(f"choose one of {', '.join(sorted(PRIORS))}", param_hint="--prior")
    mode = parse_fidelity(fidelity)
    config = InferConfig(
        search=search,
        prior=prior,
        model=model,
        task=task,
        problems=read_task_problems(problems),
        validation=validation,
        objects=tuple(objects),
        validation_from_scene=from_scene,
        seed=seed,
        probes=probes,
        learn=LearnConfig(negatives=negatives, support=support),
        tamp=TampConfig(fidelity=mode, motion_planner=motion_planner),
        ingest=IngestConfig(reader=log_reader(scene, pose_topic, frame_name, gripper_frame)),
    )
    console = Console(stderr=True)

    def loaded(record: dict[str, str]) -> None:
        folder = (
            "the model shipped with dominfer"
            if record["folder"] == "default"
            else (record["folder"])
        )
        trained = f", trained on {record['dataset']}" if record.get("dataset") else ""
        console.print(f"gat prior: {folder}{trained} (weights {record['weights_sha256'][:12]}…)")

    def shown(result: IngestResult) -> None:
        console.print(
            f"{result.trajectory.source}: {len(result.trajectory)} actions ({result.method})"
        )

    def sourced(source: ValidationSource) -> None:
        console.print(f"validation: {source.describe()}")
        console.print(f"searching ({search}, {prior} prior) …")

    def show(candidate: Candidate) -> None:
        mark = "solved" if candidate.success else f"{candidate.solved}/{candidate.total}"
        requested = candidate.queries + candidate.cached_queries
        console.print(
            f"  candidate {candidate.index:3d} {candidate.phase:8s} {candidate.change:28s} "
            f"|ω|={len(candidate.omega):2d} {mark:7s} queries requested {requested}, "
            f"issued {candidate.queries}"
        )

    found = run(
        demos, config, on_demo=shown, on_candidate=show, on_validation=sourced, on_model=loaded
    )
    written = found.write(out)
    totals = found.report.totals
    table = Table(title=f"dominfer infer: {found.task or 'custom'}", title_justify="left")
    columns = ("method", "solved Q_v", "|ω|", "candidates", "queries requested", "issued")
    for column in (*columns, "FD calls", "time s"):
        table.add_column(column)
    table.add_row(
        found.search.method,
        "yes" if found.success else "no",
        str(len(found.search.omega)),
        str(totals.candidates),
        str(totals.requested_queries),
        str(totals.queries),
        str(totals.task_planner_calls),
        f"{totals.time_s:.1f}",
    )
    Console(width=120).print(table)
    typer.echo(
        "queries: motion-planner queries the TAMP checks requested; issued: those left "
        "after the cache of identical ones"
    )
    typer.echo(f"ω = {found.search.omega}")
    typer.echo(f"wrote {', '.join(map(str, written))}")
    if not found.success:
        raise failure("no domain set solved the validation problems")
