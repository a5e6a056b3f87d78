"""The error of the viz stage."""

from __future__ import annotations

from pathlib import Path

from dominfer.errors import DominferError


class VizError(DominferError, RuntimeError):
    """A Rerun recording could not be written from the given log or inference report.

    The message says what was wrong, where (the file, and the field or entry within it) and,
    where there is one, what the user can do about it.
    """

    def __init__(self, what: str, where: str | Path | None = None, hint: str | None = None):
        self.what = what
        self.where = None if where is None else str(where)
        self.hint = hint
        message = what if self.where is None else f"{self.where}: {what}"
        if hint:
            message += f" ({hint})"
        super().__init__(message)
