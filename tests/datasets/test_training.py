"""The training view of a generated dataset: labelled problems as graphs of either form, by
split."""

from __future__ import annotations

from pathlib import Path

import polars as pl
import pytest
import torch
from torch_geometric.loader import DataLoader

from dominfer.datasets import Dataset, load_training_view
from dominfer.datasets.element_graphs import ACTION_DEMO, ACTION_PROBLEM, SIGNATURE_FEATURES
from dominfer.datasets.graphs import FeatureLayout
from dominfer.errors import DatasetError
from dominfer.logic.vocabulary import Vocabulary

VOCAB = Vocabulary.default()


def test_the_view_holds_every_labelled_problem_with_its_labels(tiny_root: Path) -> None:
    view = load_training_view(tiny_root, "tiny@1.0.0", form="layout")
    labels = Dataset.open(tiny_root, "tiny").table("labels")
    assert [g.problem for g in view] == labels.get_column("problem_id").to_list()
    layout = FeatureLayout.of(VOCAB)
    first = view[0]
    assert first.x_init.shape[1] == layout.node_dim and first.labelled
    kept = [VOCAB.predicate_names[i] for i in first.y_p[0].nonzero().flatten()]
    assert kept == labels.row(0, named=True)["predicates"]
    batch = next(iter(DataLoader(view, batch_size=len(view))))
    assert batch.y_p.shape == (len(view), layout.num_predicates)


def test_the_element_view_reads_each_problem_s_own_demonstration(tiny_root: Path) -> None:
    view = load_training_view(tiny_root, "tiny@1.0.0")
    layout = load_training_view(tiny_root, "tiny@1.0.0", form="layout")
    assert [g.problem for g in view] == [g.problem for g in layout]
    assert all(
        torch.equal(g.y_p, h.y_p) and torch.equal(g.y_a, h.y_a)
        for g, h in zip(view, layout, strict=True)
    )
    transitions = Dataset.open(tiny_root, "tiny").table("transitions")
    first = view[0]
    shown = set(transitions.filter(pl.col("episode_index") == first.episode_index)["action"])
    column = len(SIGNATURE_FEATURES) + len(ACTION_PROBLEM) + ACTION_DEMO.index("demonstrated")
    demonstrated = {n for n, f in zip(VOCAB.action_names, first.f_a, strict=True) if f[column]}
    assert demonstrated == shown and "pick" in shown
    with pytest.raises(DatasetError, match="unknown graph form 'pixels'"):
        load_training_view(tiny_root, "tiny@1.0.0", form="pixels")


def test_splits_choose_the_problems(tiny_root: Path) -> None:
    train = load_training_view(tiny_root, "tiny", split="task:stacking:train")
    test = load_training_view(tiny_root, "tiny", split="task:stacking:test")
    assert {g.task for g in train} == {"washing"} and {g.task for g in test} == {"stacking"}


def test_another_vocabulary_is_refused(tiny_root: Path) -> None:
    other = VOCAB.with_params("near", max_distance=0.5)
    assert other.fingerprint() != VOCAB.fingerprint()
    with pytest.raises(DatasetError, match="another vocabulary"):
        load_training_view(tiny_root, "tiny", vocabulary=other)
