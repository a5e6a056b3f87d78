"""Versioned, immutable, content-hashed datasets of demonstrations and labelled problems.

A version lives in ``<root>/<name>/<MAJOR.MINOR.PATCH>/``: ``manifest.json``
(:mod:`~dominfer.datasets.manifest`), seven Parquet tables (:mod:`~dominfer.datasets.tables`:
episodes, transitions, atoms, poses, properties, problems, labels) and the source logs in
``logs/``. It is written into a hidden folder beside it and renamed into place in one step, and
never changed after (:mod:`~dominfer.datasets.store`).

The API, the contract that training code relies on:

``Dataset.open(root, "name@1.0.0")`` → :class:`~dominfer.datasets.dataset.Dataset`
    opens and verifies a version; ``.table(name)``, ``.scan(name)``, ``.manifest``,
    ``.log_path(i)``, ``.verify()``.
``verify(folder)`` → :class:`~dominfer.datasets.store.VerifyReport`
    every sha256, size and row count rechecked; ``.mismatches`` names each file that differs.
``generate(root, name, GenerateConfig(tasks=...), executor=ExecutorConfig(...))``
    samples, demonstrates, ingests and labels problems in the simulator; resumable
    (:mod:`~dominfer.datasets.build`); labels by the paper's procedure
    (:mod:`~dominfer.datasets.labels`); the jobs run on :mod:`dominfer.executor`.
``build(root, name, logs, BuildConfig())``
    the same from existing MCAP logs.
``export_lerobot(root, "name@1.0.0", out)`` / ``build_from_lerobot(root, name, folder)``
    the version as a LeRobot v3.0 dataset, and a version from one
    (:mod:`~dominfer.datasets.lerobot_export`, :mod:`~dominfer.datasets.lerobot_import`; the
    layout is :mod:`~dominfer.datasets.lerobot_format`, lerobot's own loader
    :mod:`~dominfer.datasets.lerobot_compat`).
``load_training_view(root, "name@1.0.0", split="task:stacking:train", form="elements")``
    the labelled problems of a split as PyTorch Geometric graphs with ``y_p``/``y_a``
    (:mod:`~dominfer.datasets.training`): the vocabulary-agnostic object–atom graphs with every
    predicate's and action's features (:mod:`dominfer.datasets.element_graphs`), or, with
    ``form="layout"``, the paper's graph pairs in the vocabulary's feature layout
    (:mod:`dominfer.datasets.graphs`: ``scene_graph``, ``problem_graphs``, ``FeatureLayout``);
    the splits are :mod:`dominfer.datasets.splits` (``Split``, ``leave_one_task_out``).

``generate``, ``build``, ``build_from_lerobot``, ``export_lerobot`` and ``load_training_view``
are imported on first use: opening a dataset needs neither the simulator nor torch.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from dominfer.datasets.dataset import Dataset
from dominfer.datasets.manifest import Manifest
from dominfer.datasets.splits import Split, leave_one_task_out
from dominfer.datasets.store import VerifyReport, verify

if TYPE_CHECKING:
    from dominfer.datasets.build import BuildConfig, BuildResult, GenerateConfig, build, generate
    from dominfer.datasets.lerobot_export import export_lerobot
    from dominfer.datasets.lerobot_import import build_from_lerobot
    from dominfer.datasets.training import load_training_view
    from dominfer.executor import ExecutorConfig

__all__ = [
    "BuildConfig",
    "BuildResult",
    "Dataset",
    "ExecutorConfig",
    "GenerateConfig",
    "Manifest",
    "Split",
    "VerifyReport",
    "build",
    "build_from_lerobot",
    "export_lerobot",
    "generate",
    "leave_one_task_out",
    "load_training_view",
    "verify",
]

_LAZY = {
    "BuildConfig": "dominfer.datasets.build",
    "BuildResult": "dominfer.datasets.build",
    "GenerateConfig": "dominfer.datasets.build",
    "build": "dominfer.datasets.build",
    "generate": "dominfer.datasets.build",
    "build_from_lerobot": "dominfer.datasets.lerobot_import",
    "export_lerobot": "dominfer.datasets.lerobot_export",
    "ExecutorConfig": "dominfer.executor",
    "load_training_view": "dominfer.datasets.training",
}


def __getattr__(name: str) -> Any:
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'dominfer.datasets' has no attribute {name!r}")
    import importlib

    return getattr(importlib.import_module(module), name)
