"""Options that several commands share and what they parse into: ``--fidelity`` (a
:class:`~dominfer.sim.fidelity.Fidelity`). A bad value is a usage error (exit 2) that lists the
choices."""

from __future__ import annotations

import typer

from dominfer.errors import UnknownNameError
from dominfer.sim.fidelity import Fidelity


def parse_fidelity(text: str) -> Fidelity:
    """``--fidelity``'s value (:meth:`Fidelity.parse`), or a usage error."""
    try:
        return Fidelity.parse(text)
    except UnknownNameError as exc:
        raise typer.BadParameter(str(exc), param_hint="--fidelity") from None
