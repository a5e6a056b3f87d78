"""``dominfer vocab``: list the full predicate set P and action set A."""

from __future__ import annotations

import json

import typer
from rich.console import Console
from rich.table import Table

from dominfer.logic.vocabulary import Vocabulary


def vocab(
    as_json: bool = typer.Option(False, "--json", help="Print machine-readable JSON instead."),
) -> None:
    """List every predicate (with its classifier's parameters) and every action signature."""
    vocabulary = Vocabulary.default()
    if as_json:
        payload = {
            "fingerprint": vocabulary.fingerprint(),
            "types": {t.name: t.parent for t in vocabulary.types.sorted()},
            "predicates": [
                {
                    "name": s.name,
                    "parameters": [[p.name, p.type] for p in s.predicate.parameters],
                    "params": dict(s.params),
                    "description": s.description,
                }
                for s in vocabulary.specs
            ],
            "actions": [
                {"name": a.name, "parameters": [[p.name, p.type] for p in a.parameters]}
                for a in vocabulary.actions
            ],
        }
        typer.echo(json.dumps(payload, indent=2))
        return
    console = Console(width=120)
    preds = Table(title=f"Predicates P ({len(vocabulary.specs)})", title_justify="left")
    preds.add_column("predicate", style="bold")
    preds.add_column("classifier parameters")
    preds.add_column("holds when")
    for s in vocabulary.specs:
        params = ", ".join(f"{k}={v:g}" for k, v in s.params.items())
        preds.add_row(str(s.predicate), params, s.description)
    console.print(preds)
    acts = Table(title=f"Actions A ({len(vocabulary.actions)})", title_justify="left")
    acts.add_column("action", style="bold")
    for a in vocabulary.actions:
        acts.add_row(str(a))
    console.print(acts)
    console.print(f"vocabulary fingerprint: {vocabulary.fingerprint()}")
