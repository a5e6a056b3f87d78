"""``dominfer train``: models learned from datasets (``estimator`` now; more to come)."""

from __future__ import annotations

from pathlib import Path

import typer
from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn
from rich.table import Table

from dominfer.cli.output import reports_errors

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
        0, "--threads", min=0, help="CPU threads for torch (0: torch's default)."
    ),
) -> None:
    """Train the GAT predicate and action estimators on a dataset's labelled problems (composed
    tasks and --holdout-task tasks left out) and write model.safetensors and config.json.

    The weights are the best epoch's on the validation split; the temperatures that calibrate
    the scores are fitted on that split. The same dataset, options and seed give the same model.
    """
    import torch

    from dominfer.models.training import EpochStats, TrainConfig, train_on_dataset

    if threads:
        torch.set_num_threads(threads)
    config = TrainConfig(epochs=epochs, batch_size=batch_size, lr=lr, patience=patience, seed=seed)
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
            losses = f"train {stats.train_loss:.4f}  val {stats.val_loss:.4f}{mark}"
            progress.update(bar, completed=stats.epoch, losses=losses)

        result = train_on_dataset(root, dataset, config, holdout_tasks=holdout, on_epoch=show)
        progress.update(bar, total=len(result.history))
    written = result.estimator.save(out)
    card = result.estimator.card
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
        f"{len(result.train_problems)} problems trained on, {len(result.val_problems)} validated "
        f"on; best epoch {result.best_epoch} of {len(result.history)}; "
        f"val loss {metrics['val_loss']:.4f}, val AP {metrics['val_average_precision']:.3f}; "
        f"{result.time_s:.1f} s"
    )
    typer.echo(f"wrote {written}")
