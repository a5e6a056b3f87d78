"""The training view: a dataset's labelled problems as PyTorch Geometric graphs.

``load_training_view(root, "name@version", split="task:stacking:train", form="elements")`` opens
and verifies the version (a changed file fails with verify's message), keeps the problems of the
split (:mod:`dominfer.datasets.splits`) whose label status is ``labelled``, and returns one graph
per problem in episode order, with ``y_p`` and ``y_a`` from the ``labels`` table and the
attributes ``task``, ``problem``, ``n_objects`` and ``episode_index``. Feed it to
``torch_geometric.loader.DataLoader`` as it is. The graph's ``form`` (:data:`FORMS`) is the
estimator's that reads it:

- ``elements``: :class:`~dominfer.datasets.element_graphs.ElementGraphs`, the vocabulary-agnostic
  object–atom graph with the features of every predicate and action, the demonstration's being
  the problem's own episode (its ``transitions``), as the ``gat`` prior reads a task's demos;
  and ``ref_p`` [1, P], ``ref_a`` [1, A]: 1 for the elements of the task's reference domain
  that the labeller started from (the label's ``tried``);
- ``layout``: :class:`~dominfer.datasets.graphs.ProblemGraphs`, the paper's graph pair in the
  vocabulary's feature layout.

The vocabulary defaults to :meth:`Vocabulary.default`; it must be the one that labelled the
dataset (same fingerprint), else the columns of ``y_p`` and ``y_a`` would mean other things.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Literal, overload

import polars as pl
import torch

from dominfer.datasets.dataset import Dataset
from dominfer.datasets.element_graphs import DemoTrace, ElementGraphs, element_graphs
from dominfer.datasets.graphs import ProblemGraphs, label_vectors, problem_graphs
from dominfer.datasets.splits import Split
from dominfer.errors import DatasetError
from dominfer.ingest.atoms.trajectory import TrajectoryStep
from dominfer.logic.action import GroundAction
from dominfer.logic.atoms import Atom
from dominfer.logic.plugin_loading import require_plugins
from dominfer.logic.vocabulary import Vocabulary

FORMS = ("elements", "layout")
"""The graph forms of the training view (module docstring)."""


@overload
def load_training_view(
    root: str | Path,
    ref: str,
    split: Split | str = ...,
    vocabulary: Vocabulary | None = ...,
    form: Literal["elements"] = ...,
) -> list[ElementGraphs]: ...


@overload
def load_training_view(
    root: str | Path,
    ref: str,
    split: Split | str = ...,
    vocabulary: Vocabulary | None = ...,
    *,
    form: Literal["layout"],
) -> list[ProblemGraphs]: ...


@overload
def load_training_view(
    root: str | Path,
    ref: str,
    split: Split | str,
    vocabulary: Vocabulary | None,
    form: Literal["layout"],
) -> list[ProblemGraphs]: ...


@overload
def load_training_view(
    root: str | Path,
    ref: str,
    split: Split | str = ...,
    vocabulary: Vocabulary | None = ...,
    form: str = ...,
) -> list[ElementGraphs] | list[ProblemGraphs]: ...


def load_training_view(
    root: str | Path,
    ref: str,
    split: Split | str = "all",
    vocabulary: Vocabulary | None = None,
    form: str = "elements",
) -> list[ElementGraphs] | list[ProblemGraphs]:
    """The labelled problems of ``ref``'s ``split`` as graphs of ``form`` (module docstring)."""
    if form not in FORMS:
        raise DatasetError(f"unknown graph form {form!r}", hint=f"known forms: {', '.join(FORMS)}")
    vocab = vocabulary or Vocabulary.default()
    chosen = Split.parse(split) if isinstance(split, str) else split
    dataset = Dataset.open(root, ref)
    require_plugins(dataset.manifest.plugins, dataset.path / "manifest.json")
    if dataset.manifest.vocabulary_fingerprint != vocab.fingerprint():
        raise DatasetError(
            "the dataset was labelled with another vocabulary",
            file=dataset.path / "manifest.json",
            field="vocabulary_fingerprint",
            hint="load it with the vocabulary it was built with, or rebuild it",
        )
    info = dataset.manifest.info
    if info.predicates != tuple(vocab.predicate_names) or info.actions != tuple(vocab.action_names):
        raise DatasetError(
            "the label columns differ from the vocabulary's",
            file=dataset.path / "manifest.json",
            field="info.label_columns",
        )
    rows = (
        dataset.table("problems")
        .join(
            dataset.table("labels").select("episode_index", "status", "y_p", "y_a", "tried"),
            on="episode_index",
        )
        .filter(pl.col("status") == "labelled")
        .sort("episode_index")
    )
    steps = _steps(dataset) if form == "elements" else {}
    out: list[Any] = []
    for row in rows.iter_rows(named=True):
        if not chosen.contains(row["task"], row["problem_id"]):
            continue
        objects = list(zip(row["objects"], row["types"], strict=True))
        initial = [Atom.parse(a) for a in row["initial_atoms"]]
        goal = [Atom.parse(a) for a in row["goal_atoms"]]
        labels = (
            torch.tensor([row["y_p"]], dtype=torch.float32),
            torch.tensor([row["y_a"]], dtype=torch.float32),
        )
        meta = {
            "task": row["task"],
            "problem": row["problem_id"],
            "n_objects": row["n_objects"],
            "episode_index": row["episode_index"],
        }
        if form == "layout":
            out.append(problem_graphs(objects, initial, goal, vocab, *labels, **meta))
        else:
            demo = DemoTrace(tuple(objects), steps.get(row["episode_index"], ()))
            ref_p, ref_a = label_vectors(
                (e.partition(":")[2] for e in row["tried"] if e.startswith("predicate:")),
                (e.partition(":")[2] for e in row["tried"] if e.startswith("action:")),
                vocab,
            )
            out.append(
                element_graphs(
                    objects,
                    initial,
                    goal,
                    vocab,
                    (demo,),
                    *labels,
                    **meta,
                    ref_p=ref_p,
                    ref_a=ref_a,
                )
            )
    return out


def _steps(dataset: Dataset) -> dict[int, tuple[TrajectoryStep, ...]]:
    """Every episode's demonstrated steps, from the ``transitions`` table."""
    out: dict[int, list[TrajectoryStep]] = {}
    table = dataset.table("transitions").sort("episode_index", "step")
    for t in table.iter_rows(named=True):
        out.setdefault(t["episode_index"], []).append(
            TrajectoryStep(
                GroundAction(t["action"], tuple(t["arguments"])),
                t["start_ns"],
                t["end_ns"],
                frozenset(Atom.parse(a) for a in t["pre"]),
                frozenset(Atom.parse(a) for a in t["post"]),
                t["source"],
                t["confidence"],
            )
        )
    return {k: tuple(v) for k, v in out.items()}
