"""A trained estimator ready to score: the network, its card, its temperatures.

:class:`TrainedEstimator` is what training returns, what :func:`load_estimator` reads back and
what the ``gat`` prior calls. Its scores are calibrated probabilities: ``sigmoid(logit / T)``
with the temperatures fitted on the validation split (:mod:`dominfer.models.calibration`).

The default model, trained on the nine basic tasks (README, "Learned prior"), ships inside the
package: :func:`default_model_path`.
"""

from __future__ import annotations

from collections.abc import Sequence
from importlib import resources
from pathlib import Path

import torch
from torch import Tensor
from torch_geometric.loader import DataLoader

from dominfer.datasets.graphs import ProblemGraphs
from dominfer.errors import ModelError
from dominfer.logic.vocabulary import Vocabulary
from dominfer.models.checkpoint import EstimatorCard, load_checkpoint, save_checkpoint
from dominfer.models.estimator import DomainEstimator

DEFAULT_MODEL = "default"  # folder of the shipped model inside dominfer.models


def default_model_path() -> Path:
    """The folder of the model that ships with dominfer (trained on the nine basic tasks)."""
    return Path(str(resources.files("dominfer.models") / DEFAULT_MODEL))


class TrainedEstimator:
    """The predicate and action estimators of one vocabulary, with their card.

    Args:
        model: the network (put in eval mode here).
        card: its architecture, vocabulary fingerprint, temperatures and metrics.
    """

    def __init__(self, model: DomainEstimator, card: EstimatorCard) -> None:
        self.model = model.eval()
        self.card = card

    @property
    def predicates(self) -> tuple[str, ...]:
        """The predicates scored, in column order."""
        return self.card.predicates

    @property
    def actions(self) -> tuple[str, ...]:
        """The actions scored, in column order."""
        return self.card.actions

    def logits(self, graphs: Sequence[ProblemGraphs]) -> tuple[Tensor, Tensor]:
        """Raw logits ([B, P], [B, A]) of ``graphs``, before the temperatures."""
        if not graphs:
            raise ModelError("no problem graphs to score")
        parts_p, parts_a = [], []
        with torch.no_grad():
            for batch in DataLoader(list(graphs), batch_size=64, shuffle=False):
                lp, la = self.model(batch)
                parts_p.append(lp)
                parts_a.append(la)
        return torch.cat(parts_p), torch.cat(parts_a)

    def probabilities(self, graphs: Sequence[ProblemGraphs]) -> tuple[Tensor, Tensor]:
        """Calibrated scores u_p [B, P] and u_a [B, A] of ``graphs`` (one row per problem)."""
        lp, la = self.logits(graphs)
        return (
            torch.sigmoid(lp / self.card.temperature_predicates),
            torch.sigmoid(la / self.card.temperature_actions),
        )

    def save(self, folder: str | Path) -> Path:
        """Write ``model.safetensors`` and ``config.json`` into ``folder``; the folder."""
        return save_checkpoint(folder, self.model, self.card)


def load_estimator(folder: str | Path | None, vocabulary: Vocabulary) -> TrainedEstimator:
    """The estimator saved in ``folder`` (None: the shipped default), checked against
    ``vocabulary``; raises :class:`ModelError` for another vocabulary or damaged files."""
    path = default_model_path() if folder is None else Path(folder)
    model, card = load_checkpoint(path, vocabulary)
    return TrainedEstimator(model, card)
