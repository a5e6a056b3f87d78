"""A policy on disk: ``model.safetensors`` (the weights) and ``config.json`` (all else).

The files and their rules are every model's (:mod:`dominfer.models.checkpoint`): ``config.json``
is a :class:`~dominfer.models.checkpoint.ModelCard` whose spec (:class:`PolicySpec`) holds the
variant, the task, the vocabulary's action and predicate names (the columns the network's heads
mean) and the network's sizes, beside the vocabulary's fingerprint, the dataset it learned from
and what training recorded. A checkpoint is refused with a :class:`~dominfer.errors.ModelError`
that says why when its format, kind, vocabulary or task is not the one asked for, or when its
tensors do not fit the network its config describes; nothing is ever unpickled.

Checkpoints of the first format (``dominfer.bc-policy/1``, a plain dictionary without the
weights' sha256) still load.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar

from dominfer import __version__
from dominfer.errors import ModelError
from dominfer.logic.vocabulary import Vocabulary
from dominfer.models.bc.features import GraphLayout, Variant
from dominfer.models.bc.network import NetConfig, PolicyNet
from dominfer.models.bc.policy import BCPolicy
from dominfer.models.checkpoint import (
    CONFIG,
    MODEL_FORMAT,
    WEIGHTS,
    DatasetRef,
    ModelCard,
    load_weights,
    read_card,
    save_checkpoint,
)

KIND = "bc-policy"


@dataclass(frozen=True)
class PolicySpec:
    """A policy's part of a card: what it reads, for which task, its network's sizes."""

    KIND: ClassVar[str] = KIND
    WHAT: ClassVar[str] = "behaviour-cloning policy"
    WEIGHTS_FORMAT: ClassVar[str] = "dominfer.bc-policy/1"
    OPEN_VOCABULARY: ClassVar[bool] = False  # its inputs and outputs are the vocabulary's columns

    variant: Variant
    task: str  # the task it was trained for (policies are per task)
    net: NetConfig
    actions: tuple[str, ...]  # the action head's columns
    predicates: tuple[str, ...]  # the predicates its graphs encode

    @classmethod
    def of(cls, policy: BCPolicy) -> PolicySpec:
        """The spec of ``policy``."""
        logic = policy.layout.logic
        return cls(
            policy.layout.variant, policy.task, policy.net.config, logic.actions, logic.predicates
        )

    def build(self) -> PolicyNet:
        """A fresh (untrained) network of these sizes."""
        return PolicyNet(self.net)

    def to_dict(self) -> dict[str, Any]:
        """The spec as a JSON value."""
        return {
            "variant": str(self.variant),
            "task": self.task,
            "net": self.net.to_dict(),
            "actions": list(self.actions),
            "predicates": list(self.predicates),
        }

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> PolicySpec:
        """The spec from :meth:`to_dict`'s value."""
        return cls(
            Variant(data["variant"]),
            str(data["task"]),
            NetConfig.from_dict(data["net"]),
            tuple(map(str, data["actions"])),
            tuple(map(str, data["predicates"])),
        )

    def check_layout(self, vocabulary: Vocabulary, source: Path) -> None:
        """Raise :class:`ModelError` unless the network's input sizes fit ``vocabulary``'s
        graphs of this variant."""
        layout = GraphLayout.of(self.variant, vocabulary)
        expected = (layout.node_dim, layout.edge_dim, layout.num_actions, layout.max_arity)
        net = self.net
        got = (net.node_dim, net.edge_dim, net.num_actions, net.max_arity)
        if expected != got:
            raise ModelError(
                f"the network's input sizes {got} do not fit this vocabulary's {expected}",
                file=source,
                field="spec.net",
            )

    @classmethod
    def upgrade(cls, data: Mapping[str, Any], source: str | Path) -> dict[str, Any]:
        """A ``dominfer.bc-policy/1`` card (one flat dictionary, no weights' sha256, the dataset
        by name only) as the current format's value."""
        if data.get("kind") != KIND:
            raise ModelError(
                f"this checkpoint is a {data.get('kind') or 'unknown kind of'} model, not a "
                f"{cls.WHAT}",
                file=source,
                field="kind",
            )
        training = {**data.get("training", {}), "dominfer_version": data.get("dominfer_version")}
        return {
            "format": MODEL_FORMAT,
            "kind": KIND,
            "spec": {k: data[k] for k in ("variant", "task", "net", "actions", "predicates")},
            "vocabulary_fingerprint": data["vocabulary_fingerprint"],
            "dataset": None,
            "training": training,
            "metrics": {},
            "weights": {"file": WEIGHTS, "sha256": ""},
        }


PolicyCard = ModelCard[PolicySpec]
"""The card of a trained policy."""


def save_policy(
    policy: BCPolicy,
    folder: str | Path,
    training: Mapping[str, Any] | None = None,
    *,
    dataset: DatasetRef | None = None,
) -> Path:
    """Write ``policy`` into ``folder`` (weights and config together), with what ``training``
    recorded and the ``dataset`` it learned from; returns the folder."""
    card = ModelCard(
        spec=PolicySpec.of(policy),
        vocabulary_fingerprint=policy.vocabulary.fingerprint(),
        plugins=policy.vocabulary.plugins(),
        dataset=dataset,
        training={**(training or {}), "dominfer_version": __version__},
    )
    return save_checkpoint(folder, policy.net, card)


def load_policy(
    folder: str | Path, vocabulary: Vocabulary | None = None, task: str | None = None
) -> BCPolicy:
    """The policy saved in ``folder``, for ``vocabulary`` (default: the default vocabulary) and,
    when given, ``task``; a checkpoint of another vocabulary or task is refused."""
    vocab = vocabulary or Vocabulary.default()
    card = read_card(folder, PolicySpec, vocab)
    spec = card.spec
    if task is not None and spec.task != task:
        raise ModelError(
            f"the policy was trained for task {spec.task!r}, not {task!r}",
            file=Path(folder) / CONFIG,
            field="spec.task",
            hint="behaviour-cloning policies are per task: train one for this task",
        )
    net = load_weights(folder, card, spec.build())
    return BCPolicy(net, GraphLayout.of(spec.variant, vocab), vocab, spec.task)
