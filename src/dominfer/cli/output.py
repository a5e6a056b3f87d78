"""How the CLI reports errors: one place turns a failure into a message and exit code 1.

Library code raises errors that carry their facts (file, topic, frame, time, field, hint); the
commands let them through, and :func:`reports_errors` prints them as ``error: …`` on standard
error with exit code 1. A batch command that goes on past a bad input prints that input's error
with :func:`print_error` and exits 1 at the end with :func:`failure`; so does a command whose
work ran but failed (no plan, no domain). Warnings (``warning: …``) go the same way through
:func:`print_warning`. Usage errors stay click's (``typer.BadParameter``, exit code 2).
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from typing import TYPE_CHECKING, ParamSpec, TypeVar

import typer

from dominfer.errors import DominferError

if TYPE_CHECKING:
    from rich.console import Console

P = ParamSpec("P")
R = TypeVar("R")


def _print(text: str, colour: str, console: Console | None) -> None:
    if console is None:
        typer.secho(text, fg=colour, err=True)
    else:  # a console with a live progress bar: print above it, unwrapped and literal
        console.print(text, style=colour, markup=False, highlight=False, soft_wrap=True)


def print_error(
    error: DominferError | str, prefix: str = "", console: Console | None = None
) -> None:
    """``error: <prefix><what happened, where, and what to do>`` in red on standard error, or
    through ``console`` (a standard-error console that shows a progress bar)."""
    _print(f"error: {prefix}{error}", typer.colors.RED, console)


def print_warning(message: str, console: Console | None = None, lead: str = "") -> None:
    """``warning: <message>`` in yellow on standard error (or through ``console``), after
    ``lead`` (``"; "`` keeps the line a PDDL comment among PDDL output)."""
    _print(f"{lead}warning: {message}", typer.colors.YELLOW, console)


def failure(error: DominferError | str, prefix: str = "") -> typer.Exit:
    """Print ``error`` as :func:`print_error` does and return the exit (code 1) to raise:
    ``raise failure("no plan: …")``."""
    print_error(error, prefix)
    return typer.Exit(1)


def reports_errors(command: Callable[P, R]) -> Callable[P, R]:
    """``command`` with every :class:`DominferError` printed and turned into exit code 1."""

    @functools.wraps(command)
    def run(*args: P.args, **kwargs: P.kwargs) -> R:
        try:
            return command(*args, **kwargs)
        except DominferError as exc:
            raise failure(exc) from None

    return run
