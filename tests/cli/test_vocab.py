from __future__ import annotations

import json

import pytest
from typer.testing import CliRunner

from dominfer.cli.main import app
from dominfer.logic.vocabulary import Vocabulary

runner = CliRunner()


def test_vocab_lists_every_predicate_and_action() -> None:
    result = runner.invoke(app, ["vocab"], terminal_width=200)
    assert result.exit_code == 0, result.output
    vocabulary = Vocabulary.default()
    for name in (*vocabulary.predicate_names, *vocabulary.action_names):
        assert f"{name}(" in result.output
    assert vocabulary.fingerprint() in result.output


def test_vocab_json_matches_the_vocabulary() -> None:
    result = runner.invoke(app, ["vocab", "--json"])
    assert result.exit_code == 0, result.output
    payload = json.loads(result.output)
    vocabulary = Vocabulary.default()
    assert payload["fingerprint"] == vocabulary.fingerprint()
    assert [p["name"] for p in payload["predicates"]] == list(vocabulary.predicate_names)
    on = next(p for p in payload["predicates"] if p["name"] == "on")
    assert on["parameters"] == [["a", "movable"], ["b", "support"]]
    assert on["params"] == dict(vocabulary.spec("on").params)
    draw = next(a for a in payload["actions"] if a["name"] == "draw")
    assert draw["parameters"] == [["pen", "pen"], ["paper", "paper"]]


def test_help_lists_the_commands() -> None:
    result = runner.invoke(app, ["--help"], terminal_width=200)
    assert result.exit_code == 0
    assert "vocab" in result.output
    assert "plan" in result.output


def test_unknown_command_is_a_usage_error() -> None:
    assert runner.invoke(app, ["no-such-command"]).exit_code == 2


def test_vocab_lists_the_object_types_a_scene_may_use_with_their_plugin() -> None:
    from dominfer.logic.registry import registry

    result = runner.invoke(app, ["vocab"], terminal_width=200)
    assert result.exit_code == 0, result.output
    assert "Object types" in result.output
    row = next(line for line in result.output.splitlines() if "│ block " in line)
    assert "movable" in row and "0.04 × 0.04 × 0.04" in row and "dominfer" in row
    peg = next(line for line in result.output.splitlines() if "│ peg " in line)
    assert "fixture (a support)" in peg
    payload = json.loads(runner.invoke(app, ["vocab", "--json"]).output)
    listed = {t["name"]: t for t in payload["object_types"]}
    assert set(listed) == set(registry().object_types)
    assert listed["table"] == {
        "name": "table",
        "parent": "fixture",
        "fixture": True,
        "size": [0.9, 1.2, 0.05],
        "plugin": "dominfer",
    }


@pytest.mark.usefixtures("isolated_registry")
def test_a_plugin_s_object_types_are_listed_with_its_name() -> None:
    from tests.conftest import EXAMPLE_PLUGIN

    result = runner.invoke(app, ["--plugin", str(EXAMPLE_PLUGIN), "vocab", "--json"])
    assert result.exit_code == 0, result.output
    listed = {t["name"]: t for t in json.loads(result.output)["object_types"]}
    assert listed["fruit"]["plugin"] == listed["bowl"]["plugin"] == "fruit_bowl"
    assert listed["block"]["plugin"] == "dominfer"
