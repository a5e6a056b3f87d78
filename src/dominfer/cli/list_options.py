"""One grammar for options that take several values: the option repeated, singular names.

Every command writes a list as ``--task a --task b`` (``-t a -t b``), ``--objects 2 --objects 3``
(``-n 2 -n 3``), as typer users expect. Earlier releases of ``dominfer dataset generate`` took
several values after one flag instead (``--tasks a b``, ``--objects 2 3 4``); that spelling is
still accepted for one release through a :class:`ListAlias`: rewritten into the repeated option
before the arguments are parsed, so it shows nowhere in ``--help``, with a one-line note on
standard error that says what to write instead.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

from typer.core import TyperCommand

from dominfer.cli.output import print_warning


def not_an_option(arg: str) -> bool:
    """Any argument not starting with ``-`` is a value (so positional arguments go before)."""
    return not arg.startswith("-")


def whole_number(arg: str) -> bool:
    """Digits only: ``--objects 2 3 NAME`` leaves NAME a positional argument."""
    return arg.isdigit()


@dataclass(frozen=True)
class ListAlias:
    """An earlier spelling of a repeatable option: ``old`` followed by several values.

    ``old`` may be the option itself (``--objects``, once greedy, now repeated): one value after
    it is then the current grammar, two or more the old one.
    """

    old: str  # the flag as earlier releases wrote it: "--tasks"
    new: str  # the repeatable option it stands for: "--task"
    is_value: Callable[[str], bool] = not_an_option  # which arguments after ``old`` are its values


def expand(args: Sequence[str], aliases: Sequence[ListAlias]) -> tuple[list[str], list[str]]:
    """``args`` in the one grammar (``--tasks a b`` → ``--task a --task b``), and a deprecation
    note for each old spelling found. Nothing after ``--`` is touched; ``--tasks=a`` takes only
    ``a``; an alias without values becomes the bare option, for click to report."""
    by_flag = {a.old: a for a in aliases}
    out: list[str] = []
    notes: list[str] = []
    i = 0
    while i < len(args):
        arg = args[i]
        if arg == "--":
            out += args[i:]
            break
        flag, equals, inline = arg.partition("=")
        alias = by_flag.get(flag)
        start, i = i, i + 1
        if alias is None:
            out.append(arg)
            continue
        values = [inline] if equals else []
        while not equals and i < len(args) and args[i] not in by_flag and alias.is_value(args[i]):
            values.append(args[i])
            i += 1
        if alias.old == alias.new and len(values) <= 1:  # the one grammar already: as written
            out += args[start:i]
            continue
        if not values:
            out.append(alias.new)
            continue
        repeated = [word for value in values for word in (alias.new, value)]
        out += repeated
        notes.append(
            f"'{alias.old} {' '.join(values)}' is the spelling of earlier releases and goes "
            f"in the next one: write {' '.join(repeated)}"
        )
    return out, notes


def accepting(*aliases: ListAlias) -> type[TyperCommand]:
    """A command class (``@app.command(cls=accepting(...))``) that also takes ``aliases``."""

    class Command(TyperCommand):
        def parse_args(self, ctx: Any, args: list[str]) -> list[str]:  # typer's own click Context
            rewritten, notes = expand(args, aliases)
            for note in notes:
                print_warning(note)
            return super().parse_args(ctx, rewritten)

    return Command
