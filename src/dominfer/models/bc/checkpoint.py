"""A policy on disk: ``model.safetensors`` (the weights) and ``config.json`` (all else).

``config.json`` holds the format version, the kind (``bc-policy``), the variant, the task, the
vocabulary's fingerprint and its action and predicate names (the columns the network's heads
mean), the network's sizes and what training recorded. Weights are read with safetensors, which
holds tensors only: nothing is ever unpickled. A checkpoint is refused with a
:class:`~dominfer.errors.ModelError` that says why when its format, kind, vocabulary or task is
not the one asked for, or when its tensors do not fit the network its config describes.

Both files are written into a staging folder and appear together
(:func:`dominfer.atomic.atomic_folder`).
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from dominfer import __version__
from dominfer.atomic import atomic_folder
from dominfer.errors import ModelError
from dominfer.logic.vocabulary import Vocabulary
from dominfer.models.bc.features import GraphLayout, Variant
from dominfer.models.bc.network import NetConfig, PolicyNet
from dominfer.models.bc.policy import BCPolicy

FORMAT = "dominfer.bc-policy/1"
KIND = "bc-policy"
WEIGHTS = "model.safetensors"
CONFIG = "config.json"


def save_policy(
    policy: BCPolicy, folder: str | Path, training: Mapping[str, Any] | None = None
) -> Path:
    """Write ``policy`` into ``folder`` (weights and config together); returns the folder."""
    from safetensors.torch import save_file

    target = Path(folder)
    config = {
        "format": FORMAT,
        "kind": KIND,
        "variant": str(policy.layout.variant),
        "task": policy.task,
        "vocabulary_fingerprint": policy.vocabulary.fingerprint(),
        "actions": list(policy.layout.logic.actions),
        "predicates": list(policy.layout.logic.predicates),
        "net": policy.net.config.to_dict(),
        "training": dict(training or {}),
        "dominfer_version": __version__,
    }
    state = {k: v.detach().contiguous().clone() for k, v in policy.net.state_dict().items()}
    with atomic_folder(target, (WEIGHTS, CONFIG)) as stage:
        save_file(state, str(stage / WEIGHTS), metadata={"format": FORMAT})
        (stage / CONFIG).write_text(json.dumps(config, indent=2) + "\n", encoding="utf-8")
    return target


def read_config(folder: str | Path) -> dict[str, Any]:
    """The checkpoint's ``config.json``, checked for format and kind."""
    path = Path(folder) / CONFIG
    if not path.is_file():
        raise ModelError(
            "no config.json here",
            file=path.parent,
            hint="pass the folder `dominfer train bc` wrote",
        )
    try:
        config = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ModelError(f"cannot read the checkpoint's config ({exc})", file=path) from None
    if not isinstance(config, dict) or config.get("kind") != KIND:
        kind = config.get("kind") if isinstance(config, dict) else None
        raise ModelError(
            f"this checkpoint is a {kind or 'unknown kind of'} model, not a behaviour-cloning "
            "policy",
            file=path,
            field="kind",
        )
    if config.get("format") != FORMAT:
        raise ModelError(
            f"checkpoint format {config.get('format')!r} is not {FORMAT!r}",
            file=path,
            field="format",
            hint="retrain it with this dominfer version",
        )
    return config


def load_policy(
    folder: str | Path, vocabulary: Vocabulary | None = None, task: str | None = None
) -> BCPolicy:
    """The policy saved in ``folder``, for ``vocabulary`` (default: the default vocabulary) and,
    when given, ``task``; a checkpoint of another vocabulary or task is refused."""
    from safetensors import SafetensorError
    from safetensors.torch import load_file

    vocab = vocabulary or Vocabulary.default()
    path = Path(folder)
    config = read_config(path)
    if config.get("vocabulary_fingerprint") != vocab.fingerprint():
        ours = (list(vocab.action_names), list(vocab.predicate_names))
        theirs = (config.get("actions"), config.get("predicates"))
        detail = (
            "its actions or predicates differ"
            if theirs != ours
            else "the same names, other classifier parameters or types"
        )
        raise ModelError(
            f"the policy was trained with another vocabulary ({detail})",
            file=path / CONFIG,
            field="vocabulary_fingerprint",
            hint="retrain it on a dataset of this vocabulary",
        )
    if task is not None and config.get("task") != task:
        raise ModelError(
            f"the policy was trained for task {config.get('task')!r}, not {task!r}",
            file=path / CONFIG,
            field="task",
            hint="behaviour-cloning policies are per task: train one for this task",
        )
    try:
        variant = Variant(config["variant"])
        net_config = NetConfig.from_dict(config["net"])
    except (KeyError, TypeError, ValueError) as exc:
        raise ModelError(
            f"the checkpoint's config is malformed ({exc})", file=path / CONFIG
        ) from None
    layout = GraphLayout.of(variant, vocab)
    expected = (layout.node_dim, layout.edge_dim, layout.num_actions, layout.max_arity)
    got = (net_config.node_dim, net_config.edge_dim, net_config.num_actions, net_config.max_arity)
    if expected != got:
        raise ModelError(
            f"the network's input sizes {got} do not fit this vocabulary's {expected}",
            file=path / CONFIG,
            field="net",
        )
    net = PolicyNet(net_config)
    try:
        state = load_file(str(path / WEIGHTS))
    except (OSError, SafetensorError) as exc:
        raise ModelError(f"cannot read the weights ({exc})", file=path / WEIGHTS) from None
    try:
        net.load_state_dict(state, strict=True)
    except RuntimeError as exc:
        first = str(exc).splitlines()[0]
        raise ModelError(
            f"the weights do not fit the network of config.json ({first})", file=path / WEIGHTS
        ) from None
    net.eval()
    return BCPolicy(net, layout, vocab, str(config["task"]))
