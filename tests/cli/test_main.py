"""The console entry point: one list grammar across every command."""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

import typer

from dominfer.cli.main import app


def commands(command: Any, path: str = "dominfer") -> Iterator[tuple[str, Any]]:
    """Every command under ``command`` (a click group or command), with its name path."""
    sub = getattr(command, "commands", None)
    if sub is None:
        yield path, command
        return
    for name, child in sorted(sub.items()):
        yield from commands(child, f"{path} {name}")


def test_every_list_option_is_the_option_repeated_and_its_help_says_so() -> None:
    found = list(commands(typer.main.get_command(app)))
    assert len(found) > 20
    lists = []
    for path, command in found:
        for param in command.params:
            if param.param_type_name != "option":
                continue
            assert param.nargs == 1, f"{path} {param.opts}: one value per flag"
            if param.multiple:
                lists.append(f"{path} {param.opts[0]}")
                assert "repeat" in (param.help or ""), f"{path} {param.opts}: say it repeats"
            assert "--tasks" not in param.opts, f"{path}: --task, repeated"
    assert "dominfer dataset generate --task" in lists
    assert "dominfer dataset generate --objects" in lists
    assert "dominfer eval success --task" in lists and "dominfer infer --objects" in lists
