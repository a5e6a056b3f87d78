"""lerobot, imported beside dominfer's CPU torch: the one place that makes that work.

dominfer writes and reads LeRobot v3.0 datasets itself (:mod:`~dominfer.datasets.lerobot_export`,
:mod:`~dominfer.datasets.lerobot_import`) and needs no lerobot for that; this module is for
opening such a dataset with lerobot's own ``LeRobotDataset``, as a policy's training does.

**Why it exists.** lerobot 0.4.4, the newest release for Python 3.11 and the one that reads
v3.0 datasets, declares ``torch<2.11``, ``torchvision<0.26`` and ``rerun-sdk<0.27``, which
dominfer's pins (torch 2.13 CPU, rerun-sdk 0.41) rule out, so it is installed with ``--no-deps``
(:data:`INSTALL`). It imports torchvision at module level (``lerobot.datasets.utils``:
``from torchvision import transforms``), and PyPI's torchvision for torch 2.13 (0.28.0) is a CUDA
build whose C++ operators (``torchvision/_C.so``) link ``libtorch_cuda`` and cannot load beside
the CPU torch. torchvision then fails to import at all: its ``_meta_registrations`` registers
fake kernels for ``torchvision::nms`` and ``torchvision::qnms`` without checking that the
operators loaded ("operator torchvision::nms does not exist").

:func:`allow_torchvision_without_ops` defines those two operators' schemas first, and only when
torchvision's operators cannot load, so torchvision imports in its pure-Python mode
(``torchvision.extension._has_ops()`` is False). What goes missing, its C++ operators (nms,
roi_align, image and video decoding), is nothing a dataset of states and actions uses. With a
torchvision whose operators load (a CPU build), it does nothing.
"""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path
from typing import Any

from dominfer.errors import MissingExtraError

LEROBOT = "lerobot==0.4.4"
TORCHVISION = "torchvision==0.28.0"  # the release for torch 2.13
INSTALL = f"pip install 'dominfer[lerobot]' && pip install --no-deps {LEROBOT} {TORCHVISION}"
"""The commands that install lerobot beside dominfer (scripts/setup.sh runs the same)."""

_SCHEMAS: list[Any] = []  # the torch.library.Library objects: dropping one unregisters its ops


def allow_torchvision_without_ops() -> bool:
    """Let ``import torchvision`` succeed where its compiled operators cannot load (module
    docstring); True when it had to. Call it before torchvision is first imported."""
    if "torchvision" in sys.modules or _SCHEMAS:
        return bool(_SCHEMAS)
    spec = importlib.util.find_spec("torchvision")
    if spec is None or spec.origin is None:
        return False
    import torch

    torch_: Any = torch  # torch.ops and torch.library are untyped
    libraries = sorted(Path(spec.origin).parent.glob("_C.*"))
    try:
        if libraries:  # what torchvision.extension does first; a second load is a no-op
            torch_.ops.load_library(str(libraries[0]))
            return False
    except OSError:
        pass
    library = torch_.library.Library("torchvision", "DEF")
    library.define("nms(Tensor dets, Tensor scores, float iou_threshold) -> Tensor")
    library.define("qnms(Tensor dets, Tensor scores, float iou_threshold) -> Tensor")
    _SCHEMAS.append(library)
    return True


def lerobot_dataset_class() -> Any:
    """lerobot's ``LeRobotDataset``; MissingExtraError with the install commands without it."""
    if (
        importlib.util.find_spec("lerobot") is None
        or importlib.util.find_spec("torchvision") is None
    ):
        raise MissingExtraError("lerobot", "lerobot", INSTALL)
    allow_torchvision_without_ops()
    try:
        from lerobot.datasets.lerobot_dataset import LeRobotDataset
    except ModuleNotFoundError as exc:  # one of the extra's packages is missing
        raise MissingExtraError(str(exc.name), "lerobot", INSTALL) from None
    return LeRobotDataset


def open_lerobot(folder: str | Path, repo_id: str | None = None) -> Any:
    """The LeRobot dataset in ``folder`` as lerobot's ``LeRobotDataset`` (read from the folder,
    nothing downloaded); ``repo_id`` only names it (default ``local/<folder name>``)."""
    path = Path(folder)
    return lerobot_dataset_class()(repo_id or f"local/{path.name}", root=path)
