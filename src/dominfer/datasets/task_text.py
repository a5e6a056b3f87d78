"""A problem's goal as one English sentence: the task of an episode for robot-learning tools.

LeRobot's datasets (and the language-conditioned policies trained on them) give each episode its
task in words. :func:`goal_sentence` says a goal's atoms that way, one clause per kind of
change, in the order of the sorted atoms::

    on(block0,block1), on_table(block1)      → "put block0 on block1, block1 on the table"
    cleaned(food0), cleaned(food1)           → "clean food0 and food1"
    cleaned(food0), cooked(food0), on(food0,plate0)
                                             → "clean food0; cook food0; put food0 on plate0"

An atom of a predicate the table below does not phrase is written as itself
(``"make near(a,b) true"``); a problem without a goal (a log of no known problem) is described
by its task's catalogue entry, or as a demonstration.
"""

from __future__ import annotations

from collections.abc import Iterable

from dominfer.errors import DominferError
from dominfer.logic.atoms import Atom
from dominfer.logic.tasks import task_info

# predicate → (verb, the phrase after the verb with {0}, {1} for the arguments)
_PHRASES: dict[str, tuple[str, str]] = {
    "on": ("put", "{0} on {1}"),
    "on_table": ("put", "{0} on the table"),
    "on_peg": ("put", "{0} on {1}"),
    "in_region": ("put", "{0} in {1}"),
    "in_sink": ("put", "{0} in the sink"),
    "on_stove": ("put", "{0} on the stove"),
    "in_bin": ("put", "{0} in the bin"),
    "holding": ("hold", "{0}"),
    "cleaned": ("clean", "{0}"),
    "cooked": ("cook", "{0}"),
    "labeled": ("label", "{0}"),
    "drawn": ("draw on", "{0}"),
}


def goal_sentence(goal: Iterable[Atom | str], task: str | None = None) -> str:
    """The goal's atoms as one sentence (module docstring); without atoms, the task's."""
    atoms = sorted(a if isinstance(a, Atom) else Atom.parse(a) for a in goal)
    if not atoms:
        return _task_sentence(task)
    clauses: dict[str, list[str]] = {}  # verb → its phrases, verbs in order of first use
    for atom in atoms:
        verb, phrase = _PHRASES.get(atom.predicate, ("make", "{atom} true"))
        if verb == "make" or phrase.count("{") != len(atom.objects):
            verb, phrase = "make", "{atom} true"
        clauses.setdefault(verb, []).append(phrase.format(*atom.objects, atom=atom))
    return "; ".join(f"{verb} {_join(verb, phrases)}" for verb, phrases in clauses.items())


def _join(verb: str, phrases: list[str]) -> str:
    if verb == "put" or len(phrases) == 1:  # put a on b, b on the table
        return ", ".join(phrases)
    return ", ".join(phrases[:-1]) + " and " + phrases[-1]  # clean a, b and c


def _task_sentence(task: str | None) -> str:
    if task is None:
        return "a demonstration"
    try:
        description = str(task_info(task).description).rstrip(".")
    except DominferError:
        return f"a demonstration of {task.replace('_', ' ')}"
    return description[:1].lower() + description[1:]
