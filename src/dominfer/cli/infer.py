"""``dominfer infer``: a planning domain from demonstrations, validated in simulation."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import typer
from rich.console import Console
from rich.table import Table

from dominfer.cli.options import parse_fidelity
from dominfer.cli.output import failure
from dominfer.cli.scene_option import FRAME_NAME, GRIPPER_FRAME, POSE_TOPIC, SCENE, log_reader

if TYPE_CHECKING:
    from dominfer.inference.report import InferenceReport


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
    invent: bool = typer.Option(
        False,
        "--invent",
        help="Invent predicates for the demo steps no predicate of the vocabulary explains; "
        "the search keeps those the validation problems need (written to invented.py).",
    ),
    leave_out: list[str] = typer.Option(
        [],
        "--without",
        help="Leave a predicate out of the vocabulary (repeatable), to see what dominfer does "
        "without it (with --invent: whether it invents it back).",
    ),
    goal_scenes: list[Path] = typer.Option(
        [],
        "--goal-scene",
        help="A log whose end shows the goal of the --problem at the same position "
        "(repeatable): a goal the vocabulary cannot state is read off it with --invent.",
        exists=True,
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
    from dominfer.inference.scene_goals import goal_scene_of
    from dominfer.inference.search import SEARCHES, Candidate
    from dominfer.inference.validation import ValidationSource
    from dominfer.ingest import IngestConfig, IngestResult
    from dominfer.logic.task_problem import read_task_problems
    from dominfer.logic.vocabulary import Vocabulary
    from dominfer.planning.execute import TampConfig

    if search not in SEARCHES:
        raise typer.BadParameter(f"choose one of {', '.join(SEARCHES)}", param_hint="--search")
    if prior not in PRIORS:
        raise typer.BadParameter(f"choose one of {', '.join(sorted(PRIORS))}", param_hint="--prior")
    mode = parse_fidelity(fidelity)
    if len(goal_scenes) > len(problems):
        raise typer.BadParameter(
            f"{len(goal_scenes)} goal scenes for {len(problems)} problems: give one --goal-scene "
            "per --problem, in the same order",
            param_hint="--goal-scene",
        )
    vocabulary = Vocabulary.default()
    unknown = sorted(set(leave_out) - set(vocabulary.predicate_names))
    if unknown:
        raise typer.BadParameter(
            f"no predicate {', '.join(unknown)} (known: {', '.join(vocabulary.predicate_names)})",
            param_hint="--without",
        )
    if leave_out:
        kept = tuple(s for s in vocabulary.specs if s.name not in leave_out)
        vocabulary = Vocabulary(vocabulary.types, kept, vocabulary.actions)
    reader = log_reader(scene, pose_topic, frame_name, gripper_frame)
    read = read_task_problems(problems)
    ingesting = IngestConfig(reader=reader)
    scenes = tuple(
        (p.name, goal_scene_of(path, ingesting)) for p, path in zip(read, goal_scenes, strict=False)
    )
    config = InferConfig(
        search=search,
        prior=prior,
        model=model,
        task=task,
        problems=read,
        validation=validation,
        objects=tuple(objects),
        validation_from_scene=from_scene,
        seed=seed,
        probes=probes,
        learn=LearnConfig(negatives=negatives, support=support),
        tamp=TampConfig(fidelity=mode, motion_planner=motion_planner),
        ingest=ingesting,
        invent=invent,
        goal_scenes=scenes,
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
        demos,
        config,
        vocabulary=vocabulary,
        on_demo=shown,
        on_candidate=show,
        on_validation=sourced,
        on_model=loaded,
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
    for line in invention_lines(found.report, invent):
        typer.echo(line)
    typer.echo(f"wrote {', '.join(map(str, written))}")
    if not found.success:
        raise failure("no domain set solved the validation problems")


def invention_lines(report: InferenceReport, invent: bool) -> list[str]:
    """What the report says of the vocabulary's gaps and the predicates invented for them."""
    lines = []
    if report.gaps:
        lines.append(f"gaps: {len(report.gaps)} demo step(s) no predicate explains:")
        lines += [f"  {g.demo} {g.describe()}" for g in report.gaps]
        if not invent:
            lines.append("  (run with --invent to invent predicates for them)")
    for c in report.invented:
        params = ", ".join(f"{n} - {t}" for n, t in c.parameters)
        mark = "kept" if c.kept else "not kept"
        lines.append(f"invented: {c.name}({params}) [{mark}, u={c.score:.2f}]: {c.description}")
    unstated = report.search_gap.get("unstated_goal_predicates", [])
    if unstated:
        lines.append(
            "the validation goals name predicates the vocabulary lacks: "
            f"{', '.join(map(str, unstated))} (give each --problem its --goal-scene, with --invent)"
        )
    return lines
