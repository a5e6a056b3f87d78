"""Reading a JSON file that one typed owner writes: an object, with a format field it checks.

Every versioned file of dominfer (a dataset's manifest, a build worker's episode record, an
evaluation's ``prepared.json``, a model card) starts the same way: the text must be JSON, the
JSON an object, and its format one this dominfer reads. :func:`json_object` and
:func:`check_format` say so in the owning stage's error, naming the file and the field.
"""

from __future__ import annotations

import json
from collections.abc import Collection
from pathlib import Path
from typing import Any

from dominfer.errors import StageError


def json_object(text: str, source: str | Path, error: type[StageError]) -> dict[str, Any]:
    """``text`` parsed as a JSON object; ``error`` naming ``source`` when it is not one."""
    try:
        data = json.loads(text)
    except (json.JSONDecodeError, RecursionError) as exc:
        raise error(f"not JSON: {exc}", file=source) from None
    if not isinstance(data, dict):
        raise error("expected a JSON object", file=source)
    return data


def check_format(
    value: object,
    readable: Collection[str],
    error: type[StageError],
    *,
    source: str | Path,
    what: str,
    field: str = "format",
    hint: str | None = None,
) -> str:
    """``value`` when it is one of the ``readable`` formats; ``error`` naming ``source``,
    ``field`` and the formats this dominfer reads otherwise (``what`` names the kind of file,
    ``hint`` what to do)."""
    if isinstance(value, str) and value in readable:
        return value
    raise error(
        f"unknown {what} format {value!r}",
        file=source,
        field=field,
        hint=f"this dominfer reads {', '.join(readable)}" + (f"; {hint}" if hint else ""),
    )
