"""State–action pairs of one task from a dataset's demonstrations.

Every row of a version's ``transitions`` table is one pair: the decision before the step (the
scene's objects, the logical pre-image, the goal from ``problems``, and — for the variants that
read it — the continuous state at the step's start) and the demonstrated action. The continuous
state comes from the dataset's tables too: poses from ``poses`` and properties (temperature,
dirt, ink, label) from ``properties``, each the last sample at or before the step's start.

Episodes without a goal (a human log of no known problem) or without steps give no pairs.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from typing import Any

import polars as pl

from dominfer.datasets.dataset import Dataset
from dominfer.errors import ModelError
from dominfer.logic.action import GroundAction
from dominfer.logic.action_names import skill_name
from dominfer.logic.atoms import Atom
from dominfer.logic.decision import ContinuousObject, Decision, property_names


@dataclass(frozen=True)
class Pair:
    """One demonstrated step: the decision before it and the action taken."""

    episode_index: int
    step: int
    decision: Decision
    action: GroundAction


def task_pairs(dataset: Dataset, task: str, *, continuous: bool) -> list[Pair]:
    """Every pair of ``task``'s episodes in ``dataset``, in episode and step order; with
    ``continuous`` each decision holds the continuous state at the step's start."""
    problems = dataset.table("problems").filter(pl.col("task") == task).sort("episode_index")
    if problems.is_empty():
        known = sorted(set(dataset.table("problems").get_column("task").drop_nulls().to_list()))
        raise ModelError(
            f"dataset {dataset.ref} has no problems of task {task!r}",
            file=dataset.path,
            hint=f"its tasks: {', '.join(known) or 'none'}",
        )
    episodes = problems.get_column("episode_index").to_list()
    transitions = (
        dataset.table("transitions")
        .filter(pl.col("episode_index").is_in(episodes))
        .sort("episode_index", "step")
    )
    poses = properties = None
    if continuous:
        if not dataset.has_table("properties"):
            raise ModelError(
                f"dataset {dataset.ref} (format {dataset.manifest.format}) has no properties "
                "table, which the continuous and hybrid policies read",
                file=dataset.path,
                hint="train a logical policy, or build the dataset again with this dominfer",
            )
        poses = dataset.scan("poses").filter(pl.col("episode_index").is_in(episodes)).collect()
        properties = (
            dataset.scan("properties").filter(pl.col("episode_index").is_in(episodes)).collect()
        )
    by_episode = transitions.partition_by("episode_index", as_dict=True, maintain_order=True)
    out: list[Pair] = []
    for row in problems.iter_rows(named=True):
        steps = by_episode.get((row["episode_index"],))
        if steps is None or not row["goal_atoms"]:
            continue
        out.extend(_episode_pairs(row, steps, poses, properties))
    return out


def _episode_pairs(
    problem: dict[str, Any],
    steps: pl.DataFrame,
    poses: pl.DataFrame | None,
    properties: pl.DataFrame | None,
) -> list[Pair]:
    index = int(problem["episode_index"])
    objects = tuple(zip(problem["objects"], problem["types"], strict=True))
    goal = frozenset(Atom.parse(a) for a in problem["goal_atoms"])
    sample = None
    if poses is not None and properties is not None:
        mine = pl.col("episode_index") == index
        sample = _Sampler(problem, poses.filter(mine), properties.filter(mine))
    out = []
    for step in steps.iter_rows(named=True):
        decision = Decision(
            objects,
            frozenset(Atom.parse(a) for a in step["pre"]),
            {} if sample is None else sample.at(int(step["start_ns"])),
            goal,
        )
        action = GroundAction(skill_name(step["action"]), tuple(step["arguments"]))
        out.append(Pair(index, int(step["step"]), decision, action))
    return out


class _Sampler:
    """The continuous state of one episode's objects at a time: poses and properties from their
    tables, sizes from the problem."""

    def __init__(
        self, problem: dict[str, Any], poses: pl.DataFrame, properties: pl.DataFrame
    ) -> None:
        self.names: list[str] = list(problem["objects"])
        self.sizes = {n: tuple(s) for n, s in zip(self.names, problem["sizes"], strict=True)}
        self.initial = {
            n: (tuple(p), float(y or 0.0))
            for n, p, y in zip(self.names, problem["positions"], problem["yaws"], strict=True)
        }
        self.initial_props = {
            n: json.loads(p) for n, p in zip(self.names, problem["properties"], strict=True)
        }
        self.poses = {
            frame: part.sort("t_ns")
            for (frame,), part in poses.partition_by("frame", as_dict=True).items()
        }
        self.properties = properties.sort("t_ns")

    def at(self, t_ns: int) -> dict[str, ContinuousObject]:
        props: dict[str, dict[str, float]] = {n: dict(p) for n, p in self.initial_props.items()}
        before = self.properties.filter(pl.col("t_ns") <= t_ns)
        if not before.is_empty():
            last = before.group_by("object", "property").agg(pl.col("value").last())
            for row in last.iter_rows(named=True):
                if row["object"] in props:
                    props[row["object"]][row["property"]] = float(row["value"])
        out = {}
        for name in self.names:
            table = self.poses.get(name)
            if table is None or table.is_empty():  # a fixture with no pose samples stays put
                position, yaw = self.initial[name]
                quaternion = _yaw_quaternion(yaw)
            else:
                before = table.filter(pl.col("t_ns") <= t_ns)
                row = before.row(-1, named=True) if len(before) else table.row(0, named=True)
                position = (row["x"], row["y"], row["z"])
                quaternion = (row["qx"], row["qy"], row["qz"], row["qw"])
            out[name] = ContinuousObject(
                position,
                quaternion,
                self.sizes[name],
                {k: v for k, v in props[name].items() if k in property_names()},
            )
        return out


def _yaw_quaternion(yaw: float) -> tuple[float, float, float, float]:
    return (0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2))
