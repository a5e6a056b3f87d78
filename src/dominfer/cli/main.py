"""``dominfer``: one console entry point with a command per stage.

Exit codes: 0 ok, 1 failure (bad input, no plan, a stage failed), 2 usage error. ``--plugin
FILE|MODULE`` (repeatable) loads a plugin before any command runs; it may stand anywhere on the
command line (:func:`plugin_first` moves it in front of the command).
"""

from __future__ import annotations

import sys
from collections.abc import Sequence

import typer

from dominfer import __version__
from dominfer.cli import (
    capture,
    dataset,
    infer,
    ingest,
    learn,
    plan,
    problem,
    run,
    sim,
    train,
    viz,
    vocab,
)
from dominfer.cli import eval as evaluate
from dominfer.cli.output import print_error, reports_errors
from dominfer.errors import DominferError

app = typer.Typer(
    name="dominfer",
    help="Infer PDDL planning domains for task and motion planning from recorded demonstrations."
    "\n\nAn option that takes several values is repeated (-t stacking -t hanoi). "
    "--plugin FILE.py|MODULE loads a plugin of your own object types, predicates, actions, "
    "skills and tasks (repeatable; before or after the command). "
    "Exit codes: 0 ok, 1 failure (an error: … line on standard error), 2 usage error.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)
app.command("plan")(reports_errors(plan.plan))
app.command("vocab")(reports_errors(vocab.vocab))
app.add_typer(sim.app, name="sim")
app.command("ingest")(reports_errors(ingest.ingest))
app.add_typer(capture.app, name="capture")
app.add_typer(dataset.app, name="dataset")
app.add_typer(train.app, name="train")
app.add_typer(run.app, name="run")
app.add_typer(evaluate.app, name="eval")
app.add_typer(problem.app, name="problem")
app.command("infer")(reports_errors(infer.infer))
app.command("learn")(reports_errors(learn.learn))
app.command("viz")(reports_errors(viz.viz))


def _version(value: bool) -> None:
    if value:
        typer.echo(f"dominfer {__version__}")
        raise typer.Exit()


@app.callback()
def _root(
    version: bool = typer.Option(
        False, "--version", callback=_version, is_eager=True, help="Print the version and exit."
    ),
    plugin: list[str] = typer.Option(
        [],
        "--plugin",
        help="A plugin to load: a .py file or an installed module (repeatable; also "
        "DOMINFER_PLUGINS and installed packages' dominfer.plugins entry points).",
    ),
) -> None:
    """Infer PDDL planning domains for task and motion planning from demonstrations."""
    if plugin:
        from dominfer.logic.plugin_loading import load_plugins

        load_plugins(plugin)


def plugin_first(argv: Sequence[str]) -> list[str]:
    """``argv`` with every ``--plugin X`` (or ``--plugin=X``) moved in front of the command, so
    that the option works on every command (everything after ``--`` is left as it is)."""
    head: list[str] = []
    rest: list[str] = []
    i = 0
    while i < len(argv):
        arg = argv[i]
        if arg == "--":
            rest += argv[i:]
            break
        if arg == "--plugin" and i + 1 < len(argv):
            head += [arg, argv[i + 1]]
            i += 2
            continue
        if arg.startswith("--plugin="):
            head.append(arg)
        else:
            rest.append(arg)
        i += 1
    return [*head, *rest]


def main() -> None:
    """Run the CLI; a :class:`DominferError` becomes a one-line message and exit code 1."""
    try:
        app(args=plugin_first(sys.argv[1:]), standalone_mode=True)
    except DominferError as exc:  # raised outside a command (a callback)
        print_error(exc)
        sys.exit(1)


if __name__ == "__main__":
    main()
