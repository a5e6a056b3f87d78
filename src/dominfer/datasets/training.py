"""The training view: a dataset's labelled problems as PyTorch Geometric graph pairs.

``load_training_view(root, "name@version", split="task:stacking:train")`` opens and verifies the
version (a changed file fails with verify's message), keeps the problems of the split
(:mod:`dominfer.datasets.splits`) whose label status is ``labelled``, and returns one
:class:`~dominfer.datasets.graphs.ProblemGraphs` per problem in episode order, with ``y_p`` and
``y_a`` from the ``labels`` table and the attributes ``task``, ``problem``, ``n_objects`` and
``episode_index``. Feed it to ``torch_geometric.loader.DataLoader`` as it is.

The vocabulary defaults to :meth:`Vocabulary.default`; it must be the one that labelled the
dataset (same fingerprint), else the columns of ``y_p`` and ``y_a`` would mean other things.
"""

from __future__ import annotations

from pathlib import Path

import polars as pl
import torch

from dominfer.datasets.dataset import Dataset
from dominfer.datasets.graphs import ProblemGraphs, problem_graphs
from dominfer.datasets.splits import Split
from dominfer.errors import DatasetError
from dominfer.logic.atoms import Atom
from dominfer.logic.plugin_loading import require_plugins
from dominfer.logic.vocabulary import Vocabulary


def load_training_view(
    root: str | Path,
    ref: str,
    split: Split | str = "all",
    vocabulary: Vocabulary | None = None,
) -> list[ProblemGraphs]:
    """The labelled problems of ``ref``'s ``split`` as graph pairs (module docstring)."""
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
            dataset.table("labels").select("episode_index", "status", "y_p", "y_a"),
            on="episode_index",
        )
        .filter(pl.col("status") == "labelled")
        .sort("episode_index")
    )
    out = []
    for row in rows.iter_rows(named=True):
        if not chosen.contains(row["task"], row["problem_id"]):
            continue
        out.append(
            problem_graphs(
                list(zip(row["objects"], row["types"], strict=True)),
                (Atom.parse(a) for a in row["initial_atoms"]),
                (Atom.parse(a) for a in row["goal_atoms"]),
                vocab,
                torch.tensor([row["y_p"]], dtype=torch.float32),
                torch.tensor([row["y_a"]], dtype=torch.float32),
                task=row["task"],
                problem=row["problem_id"],
                n_objects=row["n_objects"],
                episode_index=row["episode_index"],
            )
        )
    return out
