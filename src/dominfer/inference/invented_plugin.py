"""Invented predicates written out as a plugin file, for the user to read, rename and keep.

The file is an ordinary dominfer plugin (:mod:`dominfer.plugins`): a :class:`Plugin`, the
grammar's feature functions it uses, copied verbatim from :mod:`dominfer.inference.grammar` (so
that it computes exactly what the search tested), and one ``@plugin.predicate(...)`` classifier
per invented predicate, its thresholds as the registration's parameters. Load it with
``dominfer --plugin invented.py …`` (or :func:`dominfer.plugins.load_plugins`); a predicate
invented for a step that left an object resting nowhere the vocabulary could say is registered
``rests_on``, so that the gap it filled is no gap any more.
"""

from __future__ import annotations

import inspect
import json
import keyword
import re
import textwrap
from collections.abc import Sequence
from pathlib import PurePath

from dominfer.errors import InferenceError
from dominfer.inference.grammar import Feature, InventedPredicate
from dominfer.logic.terms import check_name

PLUGIN_FILE = "invented.py"
"""What :meth:`~dominfer.inference.pipeline.InferenceResult.write` calls the file."""

_HEADER = '''"""Predicates dominfer invented{task}{demos}.

Each is a threshold on features of the objects' poses and properties, placed between the values
the demonstrations showed before and after the steps that no predicate of the vocabulary
explained, and kept because the domain needed it to solve the validation problems in simulation.
Rename them (here and in the domain), tune the thresholds, and load the file on every command:

    dominfer --plugin {file} ...
"""

from __future__ import annotations

import numpy as np

from dominfer.plugins import BoolArray, FloatArray, IndexArray, Plugin, SceneArrays

plugin = Plugin(
    "{plugin}", version="1", description="Predicates invented by dominfer infer --invent."
)

# --- features (copied from dominfer.inference.grammar) -------------------------------------------
'''


def plugin_name(task: str | None) -> str:
    """The plugin's name: ``invented_<task>``."""
    base = re.sub(r"[^a-z0-9_]", "_", (task or "task").lower())
    return f"invented_{base}"


def plugin_source(
    predicates: Sequence[InventedPredicate],
    *,
    task: str | None = None,
    demos: Sequence[str] = (),
    name: str | None = None,
    file: str = PLUGIN_FILE,
) -> str:
    """The plugin file's text for ``predicates``; the plugin is called ``name`` (default
    :func:`plugin_name` of ``task``)."""
    if not predicates:
        raise InferenceError("no invented predicates to write", hint="nothing was kept")
    plugin = name or plugin_name(task)
    check_name(plugin, "plugin")
    names = [PurePath(d).name for d in demos]
    shown = ", ".join(names[:3]) + (" …" if len(names) > 3 else "")
    text = _HEADER.format(
        task=f" for {task}" if task else "",
        demos=f" from {shown}" if demos else "",
        file=file,
        plugin=plugin,
    )
    used: list[Feature] = []
    for p in predicates:
        for literal in p.literals:
            if literal.feature.function not in [f.function for f in used]:
                used.append(literal.feature)
    for feature in used:
        text += "\n\n" + inspect.getsource(feature.function).rstrip() + "\n"
    text += "\n\n# --- the invented predicates " + "-" * 67 + "\n"
    for p in predicates:
        text += "\n\n" + _predicate_source(p)
    return text


def _identifier(name: str) -> str:
    ident = re.sub(r"\W", "_", name)
    return f"{ident}_" if keyword.iskeyword(ident) else ident


def _predicate_source(p: InventedPredicate) -> str:
    params = p.params
    parameters = ", ".join(f"({_q(n)}, {_q(t)})" for n, t in p.parameters)
    lines = [
        "@plugin.predicate(",
        f"    {_q(p.name)},",
        f"    parameters=[{parameters}],",
    ]
    if p.rests:
        lines.append("    rests_on=True,")
    lines += [f"    {key}={value!r},  # {_unit(p, key)}" for key, value in params.items()]
    lines.append(")")
    lines.append(f"def {_identifier(p.name)}(")
    lines += ["    scene: SceneArrays,", "    args: IndexArray,", "    *,"]
    lines += [f"    {key}: float," for key in params]
    lines.append(") -> BoolArray:")
    doc = textwrap.wrap(_docstring(p), 92)
    lines.append(f'    """{doc[0]}' + ('"""' if len(doc) == 1 else ""))
    if len(doc) > 1:
        lines += [f"    {line}" for line in doc[1:]]
        lines[-1] += '"""'
    body = _body(p)
    return "\n".join(lines + body) + "\n"


def _q(text: str) -> str:
    """``text`` as a double-quoted Python string, as the formatter writes it."""
    return json.dumps(text)


def _unit(p: InventedPredicate, key: str) -> str:
    for literal in p.literals:
        if key.startswith(f"{literal.feature.key}_"):
            return f"{literal.feature.unit.value}, {literal.feature.key}"
    return ""


def _docstring(p: InventedPredicate) -> str:
    text = p.description().replace('"""', "'''").replace("\\", "\\\\")
    return text if text.endswith(")") else text + "."


def _condition(p: InventedPredicate) -> str:
    """The literal tests over values ``v0``, ``v1``…, as one expression."""
    parts = []
    for i, literal in enumerate(p.literals):
        key = literal.feature.key
        if literal.lo is not None:
            parts.append(f"v{i} >= {key}_min")
        if literal.hi is not None:
            parts.append(f"v{i} <= {key}_max")
    return parts[0] if len(parts) == 1 else " & ".join(f"({part})" for part in parts)


def _body(p: InventedPredicate) -> list[str]:
    values = [f"v{i} = {lit.feature.call}" for i, lit in enumerate(p.literals)]
    test = _condition(p)
    if p.over is None:
        names = ("a", "b")[: len(p.parameters)]
        head = [f"    {n} = args[:, {i}]" for i, n in enumerate(names)]
        return [
            *head,
            '    with np.errstate(invalid="ignore"):',
            *(f"        {v}" for v in values),
            f"        result: BoolArray = {test}",
            "    return result",
        ]
    return [
        "    a = args[:, 0]",
        "    out = np.zeros((scene.num_steps, len(a)), dtype=np.bool_)",
        f"    for fixture in scene.indices_of_type({_q(p.over)}):",
        "        b = np.full_like(a, fixture)",
        '        with np.errstate(invalid="ignore"):',
        *(f"            {v}" for v in values),
        f"            out |= {test}",
        "    return out",
    ]


__all__ = ["PLUGIN_FILE", "plugin_name", "plugin_source"]
