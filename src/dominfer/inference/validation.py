"""Validation problems Q_v: given, or drawn from the task's sampler, in the simulator's setting
or in the demonstrations' own.

The sampler lays problems out on the simulator's table (0.9 × 1.2 m) with every object type's
model size (4 cm cubes) unless told otherwise: a domain validated there is validated on
dominfer's setup, not on the user's. :func:`setting_from_scenes` reads the user's setup off the
demonstrations' scenes — their table's size, their objects' sizes — so that
:func:`sample_validation` draws the problems in it (``dominfer infer --validation-from-scene``);
problem files (``--problem``, made from still scenes with ``dominfer problem from-log``) are the
other way to validate on one's own setup. :class:`ValidationSource` says which was done, for
``infer`` to tell the user.

Problem files (JSON) are read and written by :mod:`dominfer.logic.task_problem`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

from dominfer.errors import InferenceError, LogicError
from dominfer.log_format import SceneInfo
from dominfer.logic.geometry import Vec3
from dominfer.logic.layout import DEFAULT_SETTING, ProblemSetting
from dominfer.logic.object_models import DEFAULT_TABLETOP, Tabletop
from dominfer.logic.task_problem import TaskProblem
from dominfer.logic.tasks import sample_problem

SIZE_TOLERANCE_M = 0.001
"""Sizes closer than this (metres, on every axis) count as the same."""


def sample_validation(
    task: str,
    count: int,
    objects: Sequence[int] = (3,),
    seed: int = 1000,
    setting: ProblemSetting = DEFAULT_SETTING,
) -> tuple[TaskProblem, ...]:
    """``count`` problems of ``task`` laid out in ``setting``, cycling through the object
    numbers, seeds from ``seed``.

    The seeds differ from those of demonstrations recorded with small seeds, so the validation
    problems are not the demonstrated ones.
    """
    if count < 1 or not objects:
        raise InferenceError("need at least one validation problem and one object number")
    try:
        return tuple(
            sample_problem(task, objects[i % len(objects)], seed + i, setting) for i in range(count)
        )
    except LogicError as exc:
        if setting.default:
            raise
        raise InferenceError(
            f"no validation problem of {task} fits the demonstrations' setting "
            f"({setting.describe()}): {exc}",
            hint="give validation problems of your own setup (--problem FILE, made with "
            "`dominfer problem from-log`), or fewer objects (--objects)",
        ) from None


def setting_from_scenes(scenes: Sequence[SceneInfo]) -> ProblemSetting:
    """The setting of the demonstrations' scenes: a table of their table's size, standing where
    the simulator's does (:meth:`~dominfer.logic.object_models.Tabletop.before_arm`: the arm
    is the simulator's, and where the user's table stood in their world frame says nothing about
    it), and the sizes of their objects, type by type in the order the scenes list them. A scene
    without a table keeps the simulator's."""
    tables = [o for s in scenes for o in s.objects if o.type == "table"]
    try:
        table = Tabletop.before_arm(tables[0].size) if tables else DEFAULT_TABLETOP
    except LogicError as exc:
        raise InferenceError(
            f"the demonstrations' table cannot hold validation problems: {exc}",
            hint="give validation problems of your own (--problem FILE)",
        ) from None
    sizes: dict[str, list[Vec3]] = {}
    for scene in scenes:
        for o in scene.objects:
            if o.type == "table":
                continue
            known = sizes.setdefault(o.type, [])
            if not any(_same(o.size, k) for k in known):
                known.append(o.size)
    return ProblemSetting(table, {t: tuple(s) for t, s in sizes.items()})


def _same(a: Vec3, b: Vec3) -> bool:
    return all(abs(x - y) <= SIZE_TOLERANCE_M for x, y in zip(a, b, strict=True))


def setting_differences(scene: ProblemSetting, problems: Sequence[TaskProblem]) -> tuple[str, ...]:
    """How the demonstrations' ``scene`` setting differs from the setting ``problems`` were
    laid out in: their table's size, and each object type both have whose scene sizes the
    problems do not use (``block: 0.05 × 0.05 × 0.05 m in the scene, 0.04 × 0.04 × 0.04 m
    here``). Empty when they agree."""
    out = []
    tables = [o for p in problems for o in p.objects if o.type == "table"]
    if tables and not _same(tables[0].size, scene.tabletop.size):
        t = tables[0].size
        out.append(
            f"the table is {scene.tabletop.size[0]:g} × {scene.tabletop.size[1]:g} m in the "
            f"scene, {t[0]:g} × {t[1]:g} m here"
        )
    used: dict[str, list[Vec3]] = {}
    for p in problems:
        for o in p.objects:
            used.setdefault(o.type, []).append(o.size)
    for type_, sizes in sorted(scene.sizes.items()):
        if type_ not in used:
            continue
        missing = [s for s in sizes if not any(_same(s, u) for u in used[type_])]
        if missing:
            shown = ", ".join(_box(s) for s in missing)
            here = ", ".join(_box(s) for s in dict.fromkeys(used[type_]))
            out.append(f"{type_}: {shown} m in the scene, {here} m here")
    return tuple(out)


def _box(size: Vec3) -> str:
    return " × ".join(f"{v:g}" for v in size)


@dataclass(frozen=True)
class ValidationSource:
    """Where the validation problems of an inference came from, and how the demonstrations'
    own setting differs from theirs (:func:`setting_differences`)."""

    kind: Literal["given", "sampled", "scene"]  # problem files, the simulator's, the scene's
    count: int
    task: str | None
    setting: ProblemSetting  # what sampled ones were laid out in (the default for given ones)
    differences: tuple[str, ...] = ()

    def describe(self) -> str:
        """One line for the user: where Q_v comes from, and what to do when it is not their
        setup."""
        problems = f"{self.count} validation problem{'s' if self.count != 1 else ''}"
        if self.kind == "given":
            line = f"{problems} from the problem files given"
        elif self.kind == "scene":
            line = (
                f"{problems} sampled by {self.task}'s sampler in the demonstrations' setting: "
                f"{self.setting.describe()}"
            )
        else:
            line = f"{problems} sampled by {self.task}'s sampler in {self.setting.describe()}"
        if not self.differences:
            return line
        fix = (
            "--validation-from-scene samples them in the demonstrations' setting, --problem "
            "FILE validates on problems of your own (dominfer problem from-log)"
            if self.kind == "sampled"
            else "check that they are problems of your setup"
        )
        return f"{line}; the demonstrations' scene differs ({'; '.join(self.differences)}): {fix}"
