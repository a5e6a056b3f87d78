"""How the CLI reports errors: one place turns a :class:`DominferError` into a message and exit 1.

Library code raises errors that carry their facts (file, topic, frame, time, field, hint); the
commands let them through, and :func:`reports_errors` prints them as ``error: …`` on standard
error with exit code 1. A batch command that goes on past a bad input prints that input's error
with :func:`print_error` and exits 1 at the end.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from typing import ParamSpec, TypeVar

import typer

from dominfer.errors import DominferError

P = ParamSpec("P")
R = TypeVar("R")


def print_error(exc: DominferError, prefix: str = "") -> None:
    """``error: <what happened, where, and what to do>`` on standard error."""
    typer.secho(f"error: {prefix}{exc}", fg=typer.colors.RED, err=True)


def reports_errors(command: Callable[P, R]) -> Callable[P, R]:
    """``command`` with every :class:`DominferError` printed and turned into exit code 1."""

    @functools.wraps(command)
    def run(*args: P.args, **kwargs: P.kwargs) -> R:
        try:
            return command(*args, **kwargs)
        except DominferError as exc:
            print_error(exc)
            raise typer.Exit(1) from None

    return run
