"""Priors: where the domain search takes its scores u_p, u_a from.

The learned graph-attention estimator is one prior (it lands with the models stage). Two exist
without a model: ``uniform`` (every element 0.5: the search knows nothing) and ``oracle`` (scores
read off the task's hand-written reference domain: for tests and as the best case of a prior).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol

from dominfer.errors import InferenceError, UnknownNameError
from dominfer.inference.scoring import Element, action, predicate
from dominfer.logic.action import State
from dominfer.logic.action_names import skill_name
from dominfer.logic.domain import Domain
from dominfer.logic.vocabulary import Vocabulary


@dataclass(frozen=True)
class DemoStates:
    """What a prior may read of one demonstration: its objects, first and last logical state."""

    objects: tuple[tuple[str, str], ...]  # (name, type)
    initial: State
    final: State


@dataclass(frozen=True)
class PriorQuery:
    """What a prior scores a task from: its name (when known) and its demonstrations."""

    task: str | None
    demos: tuple[DemoStates, ...] = ()


class Prior(Protocol):
    """Scores every predicate and action of the vocabulary for a task."""

    name: str

    def scores(self, vocabulary: Vocabulary, query: PriorQuery) -> dict[Element, float]:
        """u_e ∈ [0, 1] for every element e of P ∪ A."""
        ...


def _all(vocabulary: Vocabulary) -> list[Element]:
    return [*map(predicate, vocabulary.predicate_names), *map(action, vocabulary.action_names)]


class UniformPrior:
    """Every element scores 0.5: ω_top is empty and L runs through P ∪ A by name."""

    name = "uniform"

    def scores(self, vocabulary: Vocabulary, query: PriorQuery) -> dict[Element, float]:
        """0.5 for every element."""
        return dict.fromkeys(_all(vocabulary), 0.5)


class OraclePrior:
    """Scores from a reference domain: ``high`` for its predicates and actions, ``low`` otherwise.

    An action ``skill__variant`` of a reference domain counts as the vocabulary's ``skill``.
    """

    name = "oracle"

    def __init__(
        self,
        reference: Callable[[str], Domain] | None = None,
        high: float = 0.9,
        low: float = 0.1,
    ) -> None:
        self._reference = reference
        self.high = high
        self.low = low

    def scores(self, vocabulary: Vocabulary, query: PriorQuery) -> dict[Element, float]:
        """``high`` for the elements of the task's reference domain, ``low`` for the others."""
        if query.task is None:
            raise InferenceError(
                "the oracle prior needs the task", hint="name it (--task) or use another prior"
            )
        domain = self._domain(query.task)
        wanted = {predicate(p) for p in domain.predicate_names}
        wanted |= {action(skill_name(a)) for a in domain.action_names}
        return {e: self.high if e in wanted else self.low for e in _all(vocabulary)}

    def _domain(self, task: str) -> Domain:
        if self._reference is not None:
            return self._reference(task)
        from dominfer.sim.tasks import task as find_task  # the oracle needs the simulator's tasks

        return find_task(task).reference_domain()


PRIORS: dict[str, Callable[[], Prior]] = {"uniform": UniformPrior, "oracle": OraclePrior}


def make_prior(name: str) -> Prior:
    """The prior called ``name``."""
    try:
        return PRIORS[name]()
    except KeyError:
        raise UnknownNameError("prior", name, PRIORS) from None
