"""``prepared.json``: what a preparation left in its folder, written last, read by its cases.

A preparation gets a method ready for a task (:mod:`dominfer.eval.cases`): a domain method
infers a domain from one demonstration (``domain.pddl`` beside it), a policy method trains a
behaviour-cloning policy (``policy/``), and a given domain is copied in
(:func:`dominfer.eval.experiments.given_domain`). The file says which method and task it was,
what the inference or the training gave, and the error when it failed; a folder holding it is
prepared, and its cases fail with that error rather than running.

Files written before the ``format`` field existed (the committed ``results/eval/prepared/``)
hold the same keys and read as version 1.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from dominfer.atomic import atomic_write_text
from dominfer.errors import EvalError
from dominfer.json_record import check_format, json_object

PREPARED = "prepared.json"
PREPARED_FORMAT = "dominfer.eval-prepared/1"


@dataclass(frozen=True)
class InferenceSummary:
    """What a domain method's inference gave."""

    success: bool  # the domain found solved every validation problem
    candidates: int  # candidate domains the search tried
    queries: int  # motion-planner queries issued
    requested: int  # motion-planner queries asked for (issued + answered from the cache)
    search_s: float


@dataclass(frozen=True)
class TrainingSummary:
    """What a policy method's training gave (also the policy card's ``training``)."""

    dataset: str  # the training set, ``NAME@VERSION``
    train_pairs: int
    train_accuracy: float
    validation_accuracy: float | None  # None without held-out pairs
    epochs: int
    train_s: float

    def to_dict(self) -> dict[str, Any]:
        """The summary as a JSON value."""
        return {
            "dataset": self.dataset,
            "train_pairs": self.train_pairs,
            "train_accuracy": self.train_accuracy,
            "validation_accuracy": self.validation_accuracy,
            "epochs": self.epochs,
            "train_s": self.train_s,
        }


@dataclass(frozen=True)
class PreparationRecord:
    """A finished preparation (module docstring): at most one of ``inference``, ``training``
    and ``source`` is set, by the method's kind, and none when ``error`` says why it failed."""

    method: str
    task: str
    error: str = ""  # why the preparation failed ("" when it did not)
    time_s: float | None = None  # the preparation's wall time (None: a given domain)
    omega: tuple[str, ...] = ()  # the domain's elements (``predicate:on``, ``action:pick``)
    inference: InferenceSummary | None = None  # domain methods
    training: TrainingSummary | None = None  # policy methods
    source: str = ""  # a given domain: the file it was copied from
    format: str = PREPARED_FORMAT

    def __post_init__(self) -> None:
        made = [x for x in (self.inference, self.training, self.source or None) if x is not None]
        if len(made) > 1:
            raise EvalError(
                f"a preparation of {self.method} on {self.task} is of one kind: an inference, "
                "a training or a given domain",
                file=PREPARED,
            )

    def to_json(self) -> str:
        """The record as JSON text, flat (the keys of its kind only), keys in a fixed order."""
        data: dict[str, Any] = {"format": self.format, "method": self.method, "task": self.task}
        if self.source:
            data |= {"source": self.source, "omega": list(self.omega)}
        elif self.inference is not None:
            i = self.inference
            data |= {
                "success": i.success,
                "omega": list(self.omega),
                "candidates": i.candidates,
                "queries": i.queries,
                "requested": i.requested,
                "search_s": i.search_s,
            }
        elif self.training is not None:
            data |= self.training.to_dict()
        data["error"] = self.error
        if self.time_s is not None:
            data["time_s"] = self.time_s
        return json.dumps(data, indent=2) + "\n"

    @classmethod
    def from_json(cls, text: str, source: str | Path = PREPARED) -> PreparationRecord:
        """A record from its JSON; EvalError naming ``source`` otherwise."""
        data = json_object(text, source, EvalError)
        check_format(  # files before the field are version 1
            data.get("format", PREPARED_FORMAT),
            (PREPARED_FORMAT,),
            EvalError,
            source=source,
            what="preparation",
            hint="prepare it again",
        )
        try:
            inference = training = None
            if "candidates" in data:
                inference = InferenceSummary(
                    bool(data["success"]),
                    int(data["candidates"]),
                    int(data["queries"]),
                    int(data["requested"]),
                    float(data["search_s"]),
                )
            if "train_pairs" in data:
                validation = data["validation_accuracy"]
                training = TrainingSummary(
                    str(data["dataset"]),
                    int(data["train_pairs"]),
                    float(data["train_accuracy"]),
                    None if validation is None else float(validation),
                    int(data["epochs"]),
                    float(data["train_s"]),
                )
            time_s = data.get("time_s")
            return cls(
                method=str(data["method"]),
                task=str(data["task"]),
                error=str(data["error"]),
                time_s=None if time_s is None else float(time_s),
                omega=tuple(str(e) for e in data.get("omega", ())),
                inference=inference,
                training=training,
                source=str(data.get("source", "")),
            )
        except KeyError as exc:
            raise EvalError(f"missing key {exc}", file=source) from None
        except (TypeError, ValueError) as exc:
            if isinstance(exc, EvalError):
                raise
            raise EvalError(f"malformed preparation record: {exc}", file=source) from None

    def write(self, folder: str | Path) -> None:
        """Write ``prepared.json`` into ``folder`` (atomically: the folder is then prepared)."""
        atomic_write_text(Path(folder) / PREPARED, self.to_json())

    @classmethod
    def read(cls, folder: str | Path) -> PreparationRecord:
        """The record in the preparation's ``folder``."""
        path = Path(folder) / PREPARED
        try:
            text = path.read_text(encoding="utf-8")
        except OSError as exc:
            raise EvalError(f"cannot read the preparation: {exc.strerror}", file=path) from None
        return cls.from_json(text, path)


def is_prepared(folder: str | Path) -> bool:
    """Whether a preparation finished in ``folder``."""
    return (Path(folder) / PREPARED).is_file()
