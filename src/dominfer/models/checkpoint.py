"""A trained model on disk, any model: ``model.safetensors`` and ``config.json`` in one folder.

``config.json`` is owned by :class:`ModelCard`, the same for every model: the format version, the
kind of model and its specification (a :class:`ModelSpec`: the network's sizes and the
vocabulary's columns it reads and gives; the estimators'
:class:`~dominfer.models.trained.EstimatorSpec`, a policy's
:class:`~dominfer.models.bc.checkpoint.PolicySpec`), the vocabulary fingerprint, the dataset it
learned from (name, version, content fingerprint), the training run, the metrics, and the sha256
of the weights file. The weights are a flat safetensors state dict: loading reads tensors, never
a pickle.

The rules are the same for every model. Both files are written into a staging folder and appear
together (:func:`dominfer.atomic.atomic_folder`). Loading checks, before any tensor is read, the
format and the kind, that the model was trained for the vocabulary about to use it (the
fingerprint, then the spec's columns), and that the weights are the ones the card names; any
mismatch is a :class:`~dominfer.errors.ModelError` that says what differs.

Cards written before this format — ``dominfer.estimator/1`` (the shipped default estimator's) and
``dominfer.bc-policy/1`` — are read through their kind's :meth:`ModelSpec.upgrade`; their weights
files are unchanged (each kind's weights carry their own format, :attr:`ModelSpec.WEIGHTS_FORMAT`,
in the safetensors metadata).
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, ClassVar, Generic, Protocol, Self, TypeVar

import torch
from safetensors import SafetensorError
from safetensors.torch import load_file, save_file

from dominfer.atomic import atomic_folder
from dominfer.errors import ModelError
from dominfer.logic.plugin_loading import require_plugins
from dominfer.logic.vocabulary import Vocabulary

MODEL_FORMAT = "dominfer.model/1"
CONFIG = "config.json"
WEIGHTS = "model.safetensors"
# The formats of the cards written before MODEL_FORMAT, and the kind of model each held.
LEGACY_FORMATS = {"dominfer.estimator/1": "gat-relevance", "dominfer.bc-policy/1": "bc-policy"}


class ModelSpec(Protocol):
    """What a card says about one kind of model: the network to build and the vocabulary's
    columns it was built for."""

    KIND: ClassVar[str]  # the card's "kind"
    WHAT: ClassVar[str]  # the kind in words, for messages ("behaviour-cloning policy")
    WEIGHTS_FORMAT: ClassVar[str]  # the "format" of its weights file's safetensors metadata
    # True: the network reads every element from its own features and may use any vocabulary
    # that check_layout accepts; False: its columns are the training vocabulary's, so only that
    # vocabulary (its fingerprint) may use it.
    OPEN_VOCABULARY: ClassVar[bool]

    @property
    def predicates(self) -> tuple[str, ...]:
        """The vocabulary's predicates, in the order the network reads or scores them."""
        ...

    @property
    def actions(self) -> tuple[str, ...]:
        """The vocabulary's actions, in the order the network reads or scores them."""
        ...

    def to_dict(self) -> dict[str, Any]:
        """The spec as a JSON value (the card's ``spec``)."""
        ...

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> Self:
        """The spec from :meth:`to_dict`'s value."""
        ...

    def check_layout(self, vocabulary: Vocabulary, source: Path) -> None:
        """Raise :class:`ModelError` unless the network fits ``vocabulary``'s feature layout
        (for a closed vocabulary, its fingerprint is checked before)."""
        ...

    @classmethod
    def upgrade(cls, data: Mapping[str, Any], source: str | Path) -> dict[str, Any]:
        """A card of this kind in a legacy format (:data:`LEGACY_FORMATS`), as the JSON value
        of :data:`MODEL_FORMAT`; errors name ``source``."""
        ...


S = TypeVar("S", bound=ModelSpec)
M = TypeVar("M", bound=torch.nn.Module)


@dataclass(frozen=True)
class DatasetRef:
    """The dataset version a model learned from."""

    name: str
    version: str
    fingerprint: str  # the version's content fingerprint (manifest.json)

    def __str__(self) -> str:
        return f"{self.name}@{self.version}"


@dataclass(frozen=True)
class ModelCard(Generic[S]):
    """What ``config.json`` says about a trained model (module docstring)."""

    spec: S  # the kind of model, its sizes and columns
    vocabulary_fingerprint: str
    dataset: DatasetRef | None = None  # None: trained on data given in memory
    training: Mapping[str, Any] = field(default_factory=dict)  # config, data, epochs, versions
    metrics: Mapping[str, Any] = field(default_factory=dict)  # losses, accuracies, calibration
    weights_sha256: str = (
        ""  # of model.safetensors; filled in by save_checkpoint (empty: unchecked)
    )
    # (name, version) of the plugins (not dominfer's own) of the vocabulary it was trained in
    plugins: tuple[tuple[str, str], ...] = ()

    def to_json(self) -> str:
        """``config.json``'s text."""
        value = {
            "format": MODEL_FORMAT,
            "kind": self.spec.KIND,
            "spec": self.spec.to_dict(),
            "vocabulary_fingerprint": self.vocabulary_fingerprint,
            "dataset": None
            if self.dataset is None
            else {
                "name": self.dataset.name,
                "version": self.dataset.version,
                "fingerprint": self.dataset.fingerprint,
            },
            **({"plugins": [list(p) for p in self.plugins]} if self.plugins else {}),
            "training": dict(self.training),
            "metrics": dict(self.metrics),
            "weights": {
                "file": WEIGHTS,
                "format": self.spec.WEIGHTS_FORMAT,
                "sha256": self.weights_sha256,
            },
        }
        return json.dumps(value, indent=2, allow_nan=False) + "\n"

    @classmethod
    def from_json(cls, text: str, spec: type[S], source: str | Path = CONFIG) -> ModelCard[S]:
        """The card of a ``spec`` model from ``config.json``'s text; errors name ``source``."""
        try:
            data = json.loads(text)
        except json.JSONDecodeError as exc:
            raise ModelError(f"not JSON: {exc.msg} (line {exc.lineno})", file=source) from None
        if not isinstance(data, dict):
            raise ModelError("not a dominfer model config (not a JSON object)", file=source)
        try:
            data = _current(data, spec, source)
            ds = data["dataset"]
            return cls(
                spec=spec.from_dict(data["spec"]),
                vocabulary_fingerprint=str(data["vocabulary_fingerprint"]),
                dataset=None
                if ds is None
                else DatasetRef(str(ds["name"]), str(ds["version"]), str(ds["fingerprint"])),
                training=dict(data.get("training", {})),
                metrics=dict(data.get("metrics", {})),
                weights_sha256=str(data["weights"]["sha256"]),
                plugins=tuple((str(n), str(v)) for n, v in data.get("plugins", [])),
            )
        except (KeyError, TypeError, ValueError) as exc:
            if isinstance(exc, ModelError):
                raise
            raise ModelError(f"malformed model config: {exc!r}", file=source) from None

    def check_vocabulary(self, vocabulary: Vocabulary, source: str | Path = CONFIG) -> None:
        """Raise :class:`ModelError` unless this model may use ``vocabulary``: the one it was
        trained for (its fingerprint), or, for an open-vocabulary model, any vocabulary its spec
        can describe (:attr:`ModelSpec.OPEN_VOCABULARY`)."""
        mine = vocabulary.fingerprint()
        if not self.spec.OPEN_VOCABULARY and mine != self.vocabulary_fingerprint:
            require_plugins(self.plugins, source)  # the likeliest reason, named first
            same = (self.spec.predicates, self.spec.actions) == (
                vocabulary.predicate_names,
                vocabulary.action_names,
            )
            detail = (
                "the same names, other classifier parameters or types"
                if same
                else "its predicates or actions differ"
            )
            raise ModelError(
                f"the model was trained for another vocabulary ({detail}): "
                f"{self.vocabulary_fingerprint[:12]}…, this one is {mine[:12]}…",
                file=source,
                field="vocabulary_fingerprint",
                hint="its columns would mean other predicates, actions or classifiers; retrain "
                "it on a dataset of this vocabulary (dominfer train)",
            )
        self.spec.check_layout(vocabulary, Path(source))


def _current(data: dict[str, Any], spec: type[ModelSpec], source: str | Path) -> dict[str, Any]:
    """``data`` in :data:`MODEL_FORMAT`, checked to be a ``spec`` model."""
    found = data.get("format")
    if found in LEGACY_FORMATS:
        kind = LEGACY_FORMATS[str(found)]
        if kind == spec.KIND:
            return spec.upgrade(data, source)
    elif found == MODEL_FORMAT:
        kind = str(data.get("kind"))
    else:
        raise ModelError(
            f"unknown model config format {found!r}",
            file=source,
            field="format",
            hint=f"this dominfer reads {MODEL_FORMAT} (and {', '.join(LEGACY_FORMATS)}); train "
            "the model again with this dominfer (dominfer train)",
        )
    if kind != spec.KIND:
        raise ModelError(
            f"this checkpoint is a {kind} model, not a {spec.WHAT}", file=source, field="kind"
        )
    return data


def _sha256(path: Path) -> str:
    digest = hashlib.sha256()
    with path.open("rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            digest.update(chunk)
    return digest.hexdigest()


def save_checkpoint(folder: str | Path, module: torch.nn.Module, card: ModelCard[Any]) -> Path:
    """Write ``module``'s weights and ``card`` (sealed with the weights' sha256) into ``folder``;
    both appear together, or neither does. The folder."""
    target = Path(folder)
    state = {k: v.detach().contiguous().cpu() for k, v in module.state_dict().items()}
    with atomic_folder(target, (CONFIG, WEIGHTS)) as stage:
        save_file(state, str(stage / WEIGHTS), metadata={"format": card.spec.WEIGHTS_FORMAT})
        sealed = replace(card, weights_sha256=_sha256(stage / WEIGHTS))
        (stage / CONFIG).write_text(sealed.to_json(), encoding="utf-8")
        # the staging files are private (0600); a model is data to share, like any output
        for name in (CONFIG, WEIGHTS):
            (stage / name).chmod(0o644)
    target.chmod(0o755)
    return target


def card_kind(folder: str | Path) -> str:
    """The kind of model whose card is in ``folder`` (``gat-relevance``, ``bc-policy``…), read
    before its spec is known; "" when there is no readable card (:func:`read_card` says why)."""
    try:
        data = json.loads((Path(folder) / CONFIG).read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError):
        return ""
    if not isinstance(data, dict):
        return ""
    found = data.get("format")
    if found in LEGACY_FORMATS:
        return LEGACY_FORMATS[str(found)]
    return str(data.get("kind", ""))


def read_card(
    folder: str | Path, spec: type[S], vocabulary: Vocabulary | None = None
) -> ModelCard[S]:
    """The card of the ``spec`` model in ``folder``; with ``vocabulary``, checked against it."""
    path = Path(folder) / CONFIG
    if not path.is_file():
        raise ModelError(
            f"no {CONFIG} here",
            file=Path(folder),
            hint=f"a {spec.WHAT}'s folder holds {CONFIG} and {WEIGHTS}, as `dominfer train` "
            "writes them",
        )
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise ModelError(f"cannot read the model's config ({exc})", file=path) from None
    card = ModelCard.from_json(text, spec, path)
    if vocabulary is not None:
        card.check_vocabulary(vocabulary, path)
    return card


def load_weights(folder: str | Path, card: ModelCard[Any], module: M) -> M:
    """``module`` (a fresh network of ``card``'s spec) with the weights in ``folder``, checked
    against the card's sha256, in eval mode."""
    weights = Path(folder) / WEIGHTS
    if not weights.is_file():
        raise ModelError("the weights file is missing", file=weights)
    found = _sha256(weights)
    if card.weights_sha256 and found != card.weights_sha256:
        raise ModelError(
            f"the weights' sha256 is {found[:12]}…, the config names {card.weights_sha256[:12]}…",
            file=weights,
            hint="the file was changed or belongs to another model; copy the folder whole",
        )
    try:
        state = load_file(str(weights))
    except (SafetensorError, OSError) as exc:
        raise ModelError(f"cannot read the weights: {exc}", file=weights) from None
    try:
        module.load_state_dict(state, strict=True)
    except RuntimeError as exc:
        first = str(exc).splitlines()[0]
        raise ModelError(
            f"the weights do not fit the network of {CONFIG} ({first})", file=weights
        ) from None
    module.eval()
    return module


def count_parameters(model: torch.nn.Module) -> int:
    """Number of trainable numbers in ``model``."""
    return sum(p.numel() for p in model.parameters())
