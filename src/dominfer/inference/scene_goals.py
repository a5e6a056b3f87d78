"""Validation goals read off goal scenes, for the goals the vocabulary cannot state.

A validation problem's goal names predicates; when the vocabulary lacks one (stacking's ``on``
left out), plan(D, Q_v) could never succeed, whatever predicate was invented in its place. Its
goal is then read off its *goal scene*, the configuration the problem should end in (a recording
of it, as ``dominfer problem from-log`` reads goals off goal scenes, or in a benchmark the end
of the problem solved with the reference domain), with the predicates each candidate domain
has, by the rule ``problem from-log`` uses:

- atoms over predicates the vocabulary has are the problem's own goal atoms, kept as they are;
- for every invented predicate of the domain of which the goal scene has an atom the initial
  scene has not, *all* its atoms in the goal scene join the goal (the whole tower, not only the
  atoms that changed);
- a domain none of whose invented predicates says anything of the goal scene cannot state the
  goal: the problem keeps its own goal, which the domain cannot state, and fails as such.

A problem whose goal the vocabulary can state keeps it, whatever its goal scene: with the whole
vocabulary nothing changes. The goal of each problem therefore depends on the candidate domain,
and :class:`~dominfer.planning.tamp.TampValidator` asks :class:`SceneGoals` for it per domain.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType

from dominfer.ingest.atoms.series import align
from dominfer.ingest.pipeline import IngestConfig
from dominfer.ingest.read.mcap_reader import read_log
from dominfer.logic.atoms import Atom
from dominfer.logic.domain import Domain
from dominfer.logic.scene import SceneArrays
from dominfer.logic.task_problem import TaskProblem
from dominfer.logic.vocabulary import Vocabulary, true_atoms


@dataclass(frozen=True)
class SceneGoals:
    """The goal each validation problem has for a candidate domain (see the module docstring).

    ``atoms`` holds, per problem name, the invented predicates' atoms in its initial and in its
    goal scene, read once by :meth:`read`."""

    stated: frozenset[str]  # the predicates the vocabulary has
    atoms: Mapping[str, tuple[frozenset[Atom], frozenset[Atom]]]

    def __post_init__(self) -> None:
        object.__setattr__(self, "atoms", MappingProxyType(dict(self.atoms)))

    @classmethod
    def read(
        cls,
        problems: Sequence[TaskProblem],
        scenes: Mapping[str, SceneArrays],
        vocabulary: Vocabulary,
        invented: Vocabulary,
    ) -> SceneGoals:
        """The goals of ``problems`` whose goal ``vocabulary`` cannot state, read off their
        goal ``scenes`` (by problem name) with the predicates of ``invented``."""
        names = invented.predicate_names
        atoms = {}
        for problem in problems:
            scene = scenes.get(problem.name)
            if scene is None or not names:
                continue
            start = true_atoms(invented.evaluate(problem.scene(), names), 0)
            end = true_atoms(invented.evaluate(scene, names), 0)
            atoms[problem.name] = (start, end)
        return cls(frozenset(vocabulary.predicate_names), atoms)

    def unstated(self, problem: TaskProblem) -> frozenset[Atom]:
        """The goal atoms of ``problem`` over predicates the vocabulary lacks."""
        return frozenset(a for a in problem.goal if a.predicate not in self.stated)

    def __call__(self, domain: Domain, problem: TaskProblem) -> frozenset[Atom]:
        """The goal ``problem`` is planned for with ``domain``."""
        if not self.unstated(problem) or problem.name not in self.atoms:
            return problem.goal
        start, end = self.atoms[problem.name]
        have = domain.predicate_names
        read: set[Atom] = set()
        for name in sorted({a.predicate for a in end} & have):
            here = {a for a in end if a.predicate == name}
            if here - start:
                read |= here
        if not read:
            return problem.goal
        return (problem.goal - self.unstated(problem)) | read

    def predicates(self, problem: TaskProblem) -> frozenset[str]:
        """The invented predicates that can state ``problem``'s goal (those with an atom its
        goal scene has and its initial scene has not)."""
        if problem.name not in self.atoms:
            return frozenset()
        start, end = self.atoms[problem.name]
        return frozenset(a.predicate for a in end - start)


def goal_scenes(pairs: Iterable[tuple[str, SceneArrays]]) -> dict[str, SceneArrays]:
    """Goal scenes by problem name, each checked to hold one time step."""
    out = {}
    for name, scene in pairs:
        out[name] = scene if scene.num_steps == 1 else _last(scene)
    return out


def goal_scene_of(path: str | Path, config: IngestConfig | None = None) -> SceneArrays:
    """The goal scene a log shows: its objects, gripper and properties at its last tick."""
    cfg = config or IngestConfig()
    _, scene = align(read_log(path, cfg.reader), cfg.series)
    return _last(scene)


def _last(scene: SceneArrays) -> SceneArrays:
    """The last time step of ``scene``."""
    return SceneArrays(
        names=scene.names,
        types=scene.types,
        sizes=scene.sizes,
        positions=scene.positions[-1:],
        quaternions=scene.quaternions[-1:],
        gripper_position=scene.gripper_position[-1:],
        gripper_quaternion=scene.gripper_quaternion[-1:],
        gripper_width=scene.gripper_width[-1:],
        properties={k: v[-1:] for k, v in scene.properties.items()},
    )


__all__ = ["SceneGoals", "goal_scene_of", "goal_scenes"]
