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


# --- the stages: errors that carry where they happened ---------------------------------------


class StageError(DominferError):
    """An error of a pipeline stage, built from its facts.

    ``what`` says what was wrong; ``file``, ``topic``, ``frame``, ``time_ns`` and ``field`` say
    where (any may be missing); ``hint`` what the user can do. The message reads
    ``file: /tf: frame 'a' at t=120 ns: what; hint``.
    """

    def __init__(
        self,
        what: str,
        *,
        file: str | Path | None = None,
        topic: str | None = None,
        frame: str | None = None,
        time_ns: int | None = None,
        field: str | None = None,
        hint: str | None = None,
    ) -> None:
        self.what = what
        self.file = None if file is None else str(file)
        self.topic = topic
        self.frame = frame
        self.time_ns = time_ns
        self.field = field
        self.hint = hint
        super().__init__(self._message())

    @property
    def where(self) -> str | None:
        """Where it happened, in words (``file: topic: frame 'a': field at t=120 ns``), or None."""
        parts = [
            self.file,
            self.topic,
            None if self.frame is None else f"frame {self.frame!r}",
            self.field,
        ]
        where = ": ".join(p for p in parts if p)
        if self.time_ns is not None:
            where = f"{where} at t={self.time_ns} ns".strip()
        return where or None

    def _message(self) -> str:
        where = self.where
        message = self.what if where is None else f"{where}: {self.what}"
        return f"{message}; {self.hint}" if self.hint else message


class SimError(StageError, RuntimeError):
    """The simulator could not build a world or run a skill."""


class IngestError(StageError, ValueError):
    """A log could not be read into poses, atoms or a logical trajectory."""


class DatasetError(StageError, ValueError):
    """A dataset is missing, malformed or would be overwritten."""


class ModelError(StageError, RuntimeError):
    """A model could not be built, trained, saved or loaded."""


class InferenceError(StageError, RuntimeError):
    """Domain inference could not run on the given inputs."""


class EvalError(StageError, RuntimeError):
    """An evaluation could not run, or its results folder is not what it should be."""


class ExecutorError(StageError, ValueError):
    """Jobs cannot run as asked: an unknown executor, no workers, a Ray address without Ray."""


class VizError(StageError, RuntimeError):
    """A Rerun recording could not be written from the given log or inference report."""

    def __init__(self, what: str, where: str | Path | None = None, hint: str | None = None):
        super().__init__(what, file=where, hint=hint)


class PluginError(StageError, ValueError):
    """A plugin could not be loaded or registers something wrong: a name registered twice, a
    type that does not exist, a classifier that breaks its contract, a skill that raises."""

    def __init__(
        self,
        what: str,
        *,
        plugin: str | None = None,
        file: str | Path | None = None,
        hint: str | None = None,
    ) -> None:
        self.plugin = plugin
        super().__init__(what, file=file, field=None if plugin is None else f"plugin {plugin!r}",
                         hint=hint)  # fmt: skip


class MissingExtraError(DominferError, ImportError):
    """An optional dependency is needed for this feature and is not installed."""

    def __init__(self, module: str, extra: str, install: str | None = None) -> None:
        self.module = module
        self.extra = extra
        # ``install``: the commands, where the extra alone does not install the module
        self.install = install or f"pip install 'dominfer[{extra}]'"
        super().__init__(
            f"{module!r} is needed for this and is not installed; install it with: {self.install}"
        )
