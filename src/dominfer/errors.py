"""The one exception tree of dominfer.

Every error raised on purpose by dominfer derives from :class:`DominferError`. Each stage has its
own subclass, and each class builds its message from the facts it is given: what was wrong, where
(file, line, topic, timestamp) and, where there is one, what the user can do about it.
"""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path


class DominferError(Exception):
    """Root of every error dominfer raises on purpose."""


# --- logic -------------------------------------------------------------------------------------


class LogicError(DominferError, ValueError):
    """A symbolic value (type, predicate, atom, action, domain, problem, plan) is malformed."""

    def __init__(
        self, what: str, where: str | None = None, hint: str | None = None, subject: str = ""
    ) -> None:
        self.what = what
        self.where = where
        self.hint = hint
        self.subject = subject  # the name the error is about, to point at it in a source file
        message = what if where is None else f"{where}: {what}"
        if hint:
            message += f" ({hint})"
        super().__init__(message)


class UnknownNameError(LogicError, KeyError):
    """A name was looked up in a registry or a domain that does not hold it."""

    def __init__(self, kind: str, name: str, known: Iterable[str]) -> None:
        self.kind = kind
        self.name = name
        self.known = tuple(sorted(known))
        listed = ", ".join(self.known) if self.known else "none"
        super().__init__(f"unknown {kind} {name!r}", hint=f"known {kind}s: {listed}", subject=name)

    def __str__(self) -> str:  # KeyError would otherwise quote the message
        return str(self.args[0])


class PlanValidationError(LogicError):
    """A plan step is not applicable in the state it is executed in, or the goal does not hold."""

    def __init__(self, what: str, step: int | None = None) -> None:
        self.step = step
        super().__init__(what, where=None if step is None else f"plan step {step}")


class PDDLError(DominferError, ValueError):
    """A PDDL text does not parse, or parses into something dominfer cannot represent."""

    def __init__(
        self,
        what: str,
        source: str | Path = "<string>",
        line: int | None = None,
        column: int | None = None,
        context: str | None = None,
    ) -> None:
        self.what = what
        self.source = str(source)
        self.line = line
        self.column = column
        where = self.source
        if line is not None:
            where += f":{line}"
            if column is not None:
                where += f":{column}"
        message = f"{where}: {what}"
        if context:
            message += f"\n{context}"
        super().__init__(message)


# --- planning ----------------------------------------------------------------------------------


class PlannerError(DominferError, RuntimeError):
    """The task planner could not be run, or failed in a way that is not an answer."""

    def __init__(self, what: str, hint: str | None = None) -> None:
        self.what = what
        self.hint = hint
        super().__init__(what if hint is None else f"{what} ({hint})")


# --- stages that later work fills in -----------------------------------------------------------


class SimError(DominferError, RuntimeError):
    """The simulator could not build a world or run a skill."""


class IngestError(DominferError, ValueError):
    """A log could not be read into poses, atoms or a logical trajectory."""


class DatasetError(DominferError, ValueError):
    """A dataset is missing, malformed or would be overwritten."""


class ModelError(DominferError, RuntimeError):
    """A model could not be built, trained, saved or loaded."""


class InferenceError(DominferError, RuntimeError):
    """Domain inference could not run on the given inputs."""


class VizError(DominferError, RuntimeError):
    """A Rerun recording could not be written from the given log or inference report."""

    def __init__(self, what: str, where: str | Path | None = None, hint: str | None = None):
        self.what = what
        self.where = None if where is None else str(where)
        self.hint = hint
        message = what if self.where is None else f"{self.where}: {what}"
        if hint:
            message += f" ({hint})"
        super().__init__(message)


class MissingExtraError(DominferError, ImportError):
    """An optional dependency is needed for this feature and is not installed."""

    def __init__(self, module: str, extra: str) -> None:
        self.module = module
        self.extra = extra
        super().__init__(
            f"{module!r} is needed for this and is not installed; "
            f"install it with: pip install 'dominfer[{extra}]'"
        )
