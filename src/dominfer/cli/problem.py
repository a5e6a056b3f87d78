"""``dominfer problem``: validation problems from observed scenes."""

from __future__ import annotations

from pathlib import Path

import typer

from dominfer.cli.output import reports_errors
from dominfer.cli.scene_option import FRAME_NAME, GRIPPER_FRAME, POSE_TOPIC, SCENE, log_reader

app = typer.Typer(
    help="Validation problems: made from recordings of an initial and a goal scene.",
    no_args_is_help=True,
)


@app.command("from-log")
@reports_errors
def from_log(
    init: Path = typer.Argument(
        ..., help="Log of the initial scene (its objects, where they rest)."
    ),
    goal: Path = typer.Argument(..., help="Log of the goal scene (the goal atoms)."),
    out: Path = typer.Option(..., "--out", "-o", help="The problem file to write (JSON)."),
    scene: Path | None = SCENE,
    pose_topic: list[str] = POSE_TOPIC,
    frame_name: list[str] = FRAME_NAME,
    gripper_frame: str | None = GRIPPER_FRAME,
    task: str | None = typer.Option(
        None, "--task", "-t", help="The problem's task (default: the one the logs' scene names)."
    ),
    seed: int = typer.Option(0, "--seed", help="The problem's seed, a name for reports."),
    predicates: list[str] = typer.Option(
        [],
        "--predicate",
        "-p",
        help="A goal predicate (repeatable; default: each where-it-rests or what-was-done "
        "predicate with an atom the goal scene has and the initial one has not).",
    ),
) -> None:
    """Write the validation problem whose initial state INIT shows and whose goal GOAL shows.

    The objects (types, sizes, colours) and their poses come from where they first rest in INIT
    (a still scene, or the start of a demonstration), with their properties at its start; the
    goal is the atoms of the goal predicates where the objects last rest in GOAL. The file is
    the validation-problem JSON that `dominfer infer --problem` reads.
    """
    from dominfer.ingest.pipeline import IngestConfig
    from dominfer.ingest.scene.problem_from_logs import problem_from_logs
    from dominfer.logic.task_problem import write_task_problem

    for path, hint in ((init, "INIT"), (goal, "GOAL")):
        if not path.is_file():
            raise typer.BadParameter(f"{path}: no such log", param_hint=hint)
    config = IngestConfig(reader=log_reader(scene, pose_topic, frame_name, gripper_frame))
    problem = problem_from_logs(
        init, goal, config, task=task, seed=seed, predicates=predicates or None
    )
    write_task_problem(out, problem)
    goal_atoms = ", ".join(sorted(str(a) for a in problem.goal))
    typer.echo(
        f"{out}: {problem.task}, {problem.n_objects} movable objects of {len(problem.objects)}; "
        f"goal: {goal_atoms}"
    )
