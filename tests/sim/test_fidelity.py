"""The one parser of a fidelity's name."""

from __future__ import annotations

import subprocess
import sys

import pytest

from dominfer.errors import UnknownNameError
from dominfer.sim.fidelity import Fidelity
from dominfer.sim.world import Fidelity as WorldFidelity


def test_parse_reads_each_name_and_lists_the_choices_otherwise() -> None:
    assert Fidelity.parse("full") is Fidelity.FULL
    assert Fidelity.parse("kinematic") is Fidelity.KINEMATIC
    with pytest.raises(UnknownNameError, match=r"unknown fidelity mode 'fast'.*full, kinematic"):
        Fidelity.parse("fast")
    with pytest.raises(UnknownNameError):
        Fidelity.parse("FULL")  # the value, not the member's name
    assert WorldFidelity is Fidelity  # the skills' users import the same enum


def test_naming_a_fidelity_loads_no_simulator() -> None:
    code = (
        "import sys, dominfer.sim.fidelity, dominfer.eval.experiments; print(sorted(sys.modules))"
    )
    loaded = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True
    )
    assert "pybullet" not in loaded.stdout  # configs and the CLI name one without PyBullet
    assert "dominfer.sim.fidelity" in loaded.stdout
