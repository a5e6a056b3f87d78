"""Options that several commands share and what they parse into: ``--fidelity`` (a
:class:`~dominfer.sim.fidelity.Fidelity`) and ``--executor``/``--workers``/``--ray-address`` (an
:class:`~dominfer.executor.ExecutorConfig`). A bad value is a usage error (exit 2) that lists
the choices."""

from __future__ import annotations

import typer

from dominfer.errors import ExecutorError, UnknownNameError
from dominfer.executor import ALIASES, ExecutorConfig, executor_kind
from dominfer.sim.fidelity import Fidelity

EXECUTOR = typer.Option(
    "local",
    "--executor",
    help=(
        "local (this process, or a pool of --workers processes) or ray; "
        f"{', '.join(ALIASES)} is accepted for local."
    ),
)
RAY_ADDRESS = typer.Option(
    None,
    "--ray-address",
    help="Join this Ray cluster (ray.init(address=...), with --executor ray); default: start one.",
)


def parse_fidelity(text: str) -> Fidelity:
    """``--fidelity``'s value (:meth:`Fidelity.parse`), or a usage error."""
    try:
        return Fidelity.parse(text)
    except UnknownNameError as exc:
        raise typer.BadParameter(str(exc), param_hint="--fidelity") from None


def executor_config(kind: str, workers: int, ray_address: str | None) -> ExecutorConfig:
    """The executor that ``--executor``, ``--workers`` and ``--ray-address`` name, or a usage
    error. An old name of an executor is accepted with a note on standard error."""
    try:
        chosen = executor_kind(kind)
    except ExecutorError as exc:
        raise typer.BadParameter(str(exc), param_hint="--executor") from None
    try:
        config = ExecutorConfig(chosen, workers, ray_address)
    except ExecutorError as exc:
        raise typer.BadParameter(str(exc), param_hint="--workers/--ray-address") from None
    if kind != chosen:
        typer.echo(f"note: --executor {kind} is now called {chosen}", err=True)
    return config
