"""The one list grammar (the option repeated) and the earlier spelling kept as a hidden alias."""

from __future__ import annotations

import typer
from typer.testing import CliRunner

from dominfer.cli.list_options import ListAlias, accepting, expand, whole_number

TASKS = ListAlias("--tasks", "--task")
OBJECTS = ListAlias("--objects", "--objects", whole_number)
BOTH = (TASKS, OBJECTS)


def test_the_earlier_spelling_becomes_the_repeated_option_with_a_note() -> None:
    args = ["n", "--tasks", "a", "b", "--per-task", "3", "--objects", "2", "3", "4", "--seed", "1"]
    out, notes = expand(args, BOTH)
    assert out == [
        "n", "--task", "a", "--task", "b", "--per-task", "3",
        "--objects", "2", "--objects", "3", "--objects", "4", "--seed", "1",
    ]  # fmt: skip
    assert notes == [
        "'--tasks a b' is the spelling of earlier releases and goes in the next one: "
        "write --task a --task b",
        "'--objects 2 3 4' is the spelling of earlier releases and goes in the next one: "
        "write --objects 2 --objects 3 --objects 4",
    ]


def test_the_one_grammar_passes_unchanged_and_without_a_note() -> None:
    args = ["n", "--task", "a", "-t", "b", "--objects", "2", "-n", "3", "--objects=4"]
    assert expand(args, BOTH) == (args, [])


def test_an_option_now_repeated_takes_one_value_before_a_positional_argument() -> None:
    # once greedy, --objects now takes one value: NAME after it stays the positional argument
    assert expand(["--objects", "2", "NAME"], BOTH) == (["--objects", "2", "NAME"], [])
    out, notes = expand(["--objects", "2", "3", "NAME", "--tasks", "a"], BOTH)
    assert out == ["--objects", "2", "--objects", "3", "NAME", "--task", "a"]
    assert len(notes) == 2  # --tasks with one value is the earlier spelling too


def test_edge_cases_are_left_for_click_to_report() -> None:
    assert expand(["--tasks", "--seed", "1"], BOTH) == (["--task", "--seed", "1"], [])
    assert expand(["--tasks=a", "b"], BOTH)[0] == ["--task", "a", "b"]  # = takes one value
    assert expand(["--tasks", "a", "--tasks", "b"], BOTH)[0] == ["--task", "a", "--task", "b"]
    assert expand(["--", "--tasks", "a"], BOTH) == (["--", "--tasks", "a"], [])


app = typer.Typer()


@app.command(cls=accepting(TASKS))
def run(task: list[str] = typer.Option(..., "--task", "-t", help="A task (repeatable).")) -> None:
    """Print the tasks."""
    typer.echo(" ".join(task))


def test_a_command_accepts_the_alias_hides_it_and_notes_it_on_standard_error() -> None:
    runner = CliRunner()
    new = runner.invoke(app, ["-t", "a", "--task", "b"])
    old = runner.invoke(app, ["--tasks", "a", "b"])
    assert new.exit_code == old.exit_code == 0
    assert new.stdout == old.stdout == "a b\n"
    assert new.stderr == ""
    assert old.stderr.startswith("warning: '--tasks a b' is the spelling of earlier releases")
    assert old.stderr.count("\n") == 1  # one line
    shown = runner.invoke(app, ["--help"], terminal_width=200)
    assert "--task" in shown.stdout and "--tasks" not in shown.stdout
    assert runner.invoke(app, ["--tasks"]).exit_code == 2  # no value: a usage error
