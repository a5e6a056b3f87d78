"""Errors and warnings printed in one place: ``error: …`` on standard error, exit code 1."""

from __future__ import annotations

import io

import typer
from rich.console import Console
from typer.testing import CliRunner

from dominfer.cli.output import failure, print_error, print_warning, reports_errors
from dominfer.errors import IngestError

app = typer.Typer()


@app.command()
@reports_errors
def run(mode: str) -> None:
    """Fail in the way ``mode`` names."""
    if mode == "raise":
        raise IngestError("no poses", file="a.mcap", hint="record some")
    if mode == "fail":
        print_error("b.mcap: broken")
        raise failure("1 of 2 logs failed")
    if mode == "warn":
        print_warning("a note", lead="; ")
    typer.echo("done")


def test_a_dominfer_error_is_one_line_on_standard_error_and_exit_1() -> None:
    result = CliRunner().invoke(app, ["raise"])
    assert result.exit_code == 1 and result.stdout == ""
    assert result.stderr == "error: a.mcap: no poses; record some\n"


def test_a_batch_prints_each_error_then_fails() -> None:
    result = CliRunner().invoke(app, ["fail"])
    assert result.exit_code == 1
    assert result.stderr == "error: b.mcap: broken\nerror: 1 of 2 logs failed\n"


def test_a_warning_goes_to_standard_error_and_the_command_goes_on() -> None:
    result = CliRunner().invoke(app, ["warn"])
    assert result.exit_code == 0 and result.stdout == "done\n"
    assert result.stderr == "; warning: a note\n"


def test_through_a_console_the_message_is_literal_and_unwrapped() -> None:
    file = io.StringIO()
    console = Console(file=file, width=20)
    text = "[bold]x.mcap[/bold]: " + "a long reason " * 5
    print_error(IngestError(text), prefix="seed 3: ", console=console)
    assert file.getvalue() == f"error: seed 3: {text}\n"
