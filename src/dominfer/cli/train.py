"""``dominfer train``: models learned from datasets (``estimator``, ``bc``)."""

from __future__ import annotations

from pathlib import Path

import typer
from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn
from rich.table import Table

from dominfer.cli.output import reports_errors

FEW_TRAINING_PROBLEMS = 50
"""Fewer problems trained on than this get a warning: a model of so few is not to be trusted."""
FEW_VALIDATION_PROBLEMS = 10
"""Fewer validation problems than this get a warning: early stopping and calibration read them."""
READING = (
    "How to read it, all on the validation problems: T is the temperature the network's "
    "logits are divided by so that its scores are calibrated (1 leaves them as they are, "
    "below 1 sharpens them, above 1 softens them); Brier is the mean squared difference "
    "between the scores and the 0/1 labels (0 is perfect, 0.25 a coin toss), before and "
    "after T; ECE is how far the scores are from the share of labels that are 1 at each "
    "score (0 is perfect); AP is the average precision of the scores ranking the needed "
    "predicates and actions first (1 is perfect); val loss is the binary cross-entropy."
)
"""What the figures of ``train estimator``'s summary mean."""


def too_few(trained: int, validated: int) -> str | None:
    """The warning for a model trained on ``trained`` problems and validated on ``validated``,
    or None when they are enough."""
    if trained >= FEW_TRAINING_PROBLEMS and validated >= FEW_VALIDATION_PROBLEMS:
        return None
    return (
        f"{trained} problem(s) trained on, {validated} validated on: too few for a model to "
        f"trust. The weights are the best epoch's on those {validated}, and the temperature, "
        "Brier, ECE and AP below are measured on them, so they say little (the model that "
        "ships was trained on 270 problems of 9 tasks: README, Learned prior)"
    )


app = typer.Typer(
    help="Train models from versioned datasets (dominfer dataset generate/build).",
    no_args_is_help=True,
)


@app.command("estimator")
@reports_errors
def estimator(
    dataset: str = typer.Option(
        ..., "--dataset", "-d", help="Dataset to train on: NAME@VERSION, or NAME for its latest."
    ),
    out: Path = typer.Option(..., "--out", "-o", help="Model folder to write."),
    root: Path = typer.Option(Path("datasets"), "--root", help="Folder of the datasets."),
    holdout: list[str] = typer.Option(
        [], "--holdout-task", help="A basic task to leave out of training (repeatable)."
    ),
    epochs: int = typer.Option(300, "--epochs", min=1, help="Most epochs (early stopping)."),
    patience: int = typer.Option(
        20, "--patience", min=1, help="Epochs without a lower validation loss before stopping."
    ),
    batch_size: int = typer.Option(32, "--batch-size", min=1, help="Problems per step."),
    lr: float = typer.Option(3e-3, "--lr", min=0.0, help="AdamW learning rate."),
    seed: int = typer.Option(0, "--seed", help="Seed of the weights, the order, the split."),
    threads: int = typer.Option(
        1, "--threads", min=1, help="CPU threads of torch (small graphs: one is fastest)."
    ),
    kind: str = typer.Option(
        "elements",
        "--kind",
        help="elements: score each predicate and action from its own features (any "
        "vocabulary); paper: Huang et al.'s, one output per element of this vocabulary.",
    ),
) -> None:
    """Train the GAT predicate and action estimators on a dataset's labelled problems (composed
    tasks and --holdout-task tasks left out) and write model.safetensors and config.json.

    The weights are the best epoch's on the validation split; the temperatures that calibrate
    the scores are fitted on that split. The same dataset, options and seed give the same model.
    """
    from dominfer.models.estimator import KINDS, EstimatorConfig
    from dominfer.models.fit import EpochStats
    from dominfer.models.training import TrainConfig, train_on_dataset

    if kind not in KINDS:
        raise typer.BadParameter(f"choose {' or '.join(KINDS)}", param_hint="--kind")
    config = TrainConfig(
        epochs=epochs,
        batch_size=batch_size,
        lr=lr,
        patience=patience,
        seed=seed,
        threads=threads,
        model=EstimatorConfig.paper() if kind == "paper" else EstimatorConfig(),
    )
    console = Console(stderr=True)
    progress = Progress(
        TextColumn("[bold]training"),
        BarColumn(),
        MofNCompleteColumn(),
        TextColumn("{task.fields[losses]}"),
        TimeElapsedColumn(),
        console=console,
    )
    with progress:
        bar = progress.add_task("epochs", total=epochs, losses="")

        def show(stats: EpochStats) -> None:
            mark = " *" if stats.best else ""
            val = "" if stats.val_loss is None else f"  val {stats.val_loss:.4f}"
            losses = f"train {stats.train_loss:.4f}{val}{mark}"
            progress.update(bar, completed=stats.epoch, losses=losses)

        result = train_on_dataset(root, dataset, config, holdout_tasks=holdout, on_epoch=show)
        progress.update(bar, total=len(result.history))
    written = result.estimator.save(out)
    card = result.estimator.card
    trained, validated = len(result.train_problems), len(result.val_problems)
    warning = too_few(trained, validated)
    if warning:
        console.print(f"warning: {warning}", markup=False)
    table = Table(title=f"dominfer train estimator: {card.dataset}", title_justify="left")
    for column in ("estimator", "T", "Brier before", "after", "ECE before", "after"):
        table.add_column(column)
    for name, cal in (
        ("predicates", result.calibration_predicates),
        ("actions", result.calibration_actions),
    ):
        table.add_row(
            name,
            f"{cal.temperature:.3g}",
            f"{cal.before.brier:.4f}",
            f"{cal.after.brier:.4f}",
            f"{cal.before.ece:.4f}",
            f"{cal.after.ece:.4f}",
        )
    Console(width=120).print(table)
    metrics = card.metrics
    typer.echo(
        f"{trained} problems trained on, {validated} validated "
        f"on; best epoch {result.best_epoch} of {len(result.history)}; "
        f"val loss {metrics['val_loss']:.4f}, val AP {metrics['val_average_precision']:.3f}; "
        f"{result.time_s:.1f} s"
    )
    typer.echo(READING)
    typer.echo(f"wrote {written}")


@app.command("bc")
@reports_errors
def bc(
    dataset: str = typer.Option(
        ..., "--dataset", "-d", help="Dataset to train on: NAME@VERSION, or NAME for its latest."
    ),
    task: str = typer.Option(..., "--task", "-t", help="Task whose demonstrations to imitate."),
    variant: str = typer.Option(
        "logical", "--variant", help="logical, continuous or hybrid: what the policy reads."
    ),
    out: Path = typer.Option(..., "--out", "-o", help="Policy folder to write."),
    root: Path = typer.Option(Path("datasets"), "--root", help="Folder of the datasets."),
    epochs: int = typer.Option(300, "--epochs", min=1, help="Most epochs (early stopping)."),
    patience: int = typer.Option(
        40, "--patience", min=1, help="Epochs without a better validation score before stopping."
    ),
    batch_size: int = typer.Option(32, "--batch-size", min=1, help="State–action pairs per step."),
    lr: float = typer.Option(3e-3, "--lr", min=0.0, help="Adam learning rate."),
    seed: int = typer.Option(0, "--seed", help="Seed of the weights, the order, the split."),
    threads: int = typer.Option(
        1, "--threads", min=1, help="CPU threads of torch (small graphs: one is fastest)."
    ),
) -> None:
    """Train a behaviour-cloning policy (BC-logical, BC-continuous or BC-hybrid) on one task's
    demonstrations in a dataset, and write model.safetensors and config.json.

    The state–action pairs are the steps of the task's episodes; a fifth of the episodes is
    held out for validation and early stopping. The same dataset, options and seed give the
    same policy. `dominfer run bc` runs it closed-loop in simulation.
    """
    from dominfer.models.bc import BCTrainConfig, Variant, save_policy, train_bc
    from dominfer.models.fit import EpochStats

    try:
        chosen = Variant(variant)
    except ValueError:
        raise typer.BadParameter(
            "choose logical, continuous or hybrid", param_hint="--variant"
        ) from None
    config = BCTrainConfig(
        task,
        chosen,
        epochs=epochs,
        patience=patience,
        batch_size=batch_size,
        lr=lr,
        seed=seed,
        threads=threads,
    )
    progress = Progress(
        TextColumn(f"[bold]training BC-{chosen} {task}"),
        BarColumn(),
        MofNCompleteColumn(),
        TextColumn("{task.fields[scores]}"),
        TimeElapsedColumn(),
        console=Console(stderr=True),
    )
    with progress:
        bar = progress.add_task("epochs", total=epochs, scores="")

        def show(stats: EpochStats) -> None:
            fits = "" if stats.train_accuracy is None else f"  acc {stats.train_accuracy:.3f}"
            held = "" if stats.val_accuracy is None else f"  val acc {stats.val_accuracy:.3f}"
            scores = f"loss {stats.train_loss:.4f}{fits}{held}"
            progress.update(bar, completed=stats.epoch, scores=scores)

        result = train_bc(root, dataset, config, on_epoch=show)
        progress.update(bar, total=result.epochs)
    written = save_policy(result.policy, out, result.summary(), dataset=result.dataset)
    held = (
        "no held-out pairs"
        if result.validation_accuracy is None
        else f"held-out accuracy {result.validation_accuracy:.3f} on {result.validation_pairs} "
        f"pairs of {len(result.validation_episodes)} episodes"
    )
    typer.echo(
        f"BC-{chosen} {task} on {result.dataset}: training accuracy {result.train_accuracy:.3f} "
        f"on {result.train_pairs} pairs of {len(result.train_episodes)} episodes, {held}; "
        f"best epoch {result.best_epoch} of {result.epochs}; {result.time_s:.1f} s"
    )
    typer.echo(f"wrote {written}")
