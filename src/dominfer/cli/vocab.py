"""``dominfer vocab``: list the object types a scene may use, the full predicate set P and the
action set A."""

from __future__ import annotations

import json

import typer
from rich.console import Console
from rich.table import Table

from dominfer.logic.registry import ObjectType, registry
from dominfer.logic.vocabulary import Vocabulary


def _object_types() -> list[ObjectType]:
    """Every registered object type, by name."""
    return sorted(registry().object_types.values(), key=lambda t: t.name)


def vocab(
    as_json: bool = typer.Option(False, "--json", help="Print machine-readable JSON instead."),
) -> None:
    """List the object types a scene file may use (and the plugin that registered each), every
    predicate (with its classifier's parameters) and every action signature."""
    vocabulary = Vocabulary.default()
    object_types = _object_types()
    if as_json:
        payload = {
            "fingerprint": vocabulary.fingerprint(),
            "object_types": [
                {
                    "name": t.name,
                    "parent": t.parent,
                    "fixture": t.fixture,
                    "size": list(t.model.size),
                    "plugin": registry().plugin_of("type", t.name),
                }
                for t in object_types
            ],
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
    types = Table(
        title=f"Object types ({len(object_types)}): a scene object's `type`",
        title_justify="left",
    )
    for column in ("type", "kind", "size (m), by default", "plugin"):
        types.add_column(column, style="bold" if column == "type" else None)
    for t in object_types:
        kind = "fixture" if t.fixture else "movable"
        kind += "" if t.parent in ("fixture", "movable") else f" (a {t.parent})"
        size = " × ".join(f"{v:g}" for v in t.model.size)
        types.add_row(t.name, kind, size, registry().plugin_of("type", t.name))
    console.print(types)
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
