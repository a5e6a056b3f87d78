"""``dominfer plan`` on the bundled blocksworld example and on broken or unsolvable inputs."""

from __future__ import annotations

from pathlib import Path

import pytest
from typer.testing import CliRunner

from dominfer.cli.main import app
from dominfer.logic import Atom, Plan, Problem
from dominfer.logic.pddl_io import read_domain, read_problem, write_problem

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "blocksworld"
DOMAIN = EXAMPLE / "domain.pddl"
PROBLEM = EXAMPLE / "problem.pddl"

runner = CliRunner()


def run(*args: str | Path) -> tuple[int, str, str]:
    result = runner.invoke(app, ["plan", *map(str, args)])
    return result.exit_code, result.stdout, result.stderr


def test_prints_a_valid_plan_and_exits_0() -> None:
    code, out, err = run(DOMAIN, PROBLEM)
    assert code == 0, err
    plan = Plan.from_text(out)  # the output is a plan file: steps, then a '; …' comment
    plan.replay(read_domain(DOMAIN), read_problem(PROBLEM))
    assert len(plan) > 0
    last = out.strip().splitlines()[-1]
    assert last.startswith(f"; solved: {len(plan)} steps in ")
    assert "lama-first" in last


def test_optimal_flag_finds_a_shorter_plan() -> None:
    _, lama_out, _ = run(DOMAIN, PROBLEM)
    code, out, err = run(DOMAIN, PROBLEM, "--optimal")
    assert code == 0, err
    optimal = Plan.from_text(out)
    optimal.replay(read_domain(DOMAIN), read_problem(PROBLEM))
    assert len(optimal) < len(Plan.from_text(lama_out))  # 12 against 20 on the bundled example
    assert "astar(lmcut())" in out


def test_malformed_domain_names_the_file_and_line(tmp_path: Path) -> None:
    lines = DOMAIN.read_text().splitlines()
    at = next(i for i, line in enumerate(lines) if ":effect" in line)
    lines[at] = lines[at].replace("(and ", "(and )) (:bogus ", 1)
    broken = tmp_path / "broken.pddl"
    broken.write_text("\n".join(lines) + "\n")
    code, out, err = run(broken, PROBLEM)
    assert code == 1
    assert f"{broken}:{at + 1}:" in err
    assert out == ""


def test_missing_file_is_a_clear_error(tmp_path: Path) -> None:
    code, _, err = run(DOMAIN, tmp_path / "nowhere.pddl")
    assert code == 1
    assert "nowhere.pddl" in err and "cannot read" in err


def _goal(problem: Problem, goal: set[Atom]) -> Problem:
    return Problem(problem.name, problem.domain_name, problem.objects, problem.init, goal)


def test_unsolvable_problem_exits_1_and_says_so(tmp_path: Path) -> None:
    # Two blocks on the same block at once.
    impossible = _goal(read_problem(PROBLEM), {Atom("on", ("b1", "b3")), Atom("on", ("b2", "b3"))})
    path = tmp_path / "impossible.pddl"
    write_problem(path, impossible)
    code, out, err = run(DOMAIN, path)
    assert code == 1
    assert "unsolvable" in err
    assert len(Plan.from_text(out)) == 0  # no plan step printed, only the '; …' summary
    assert "unsolvable" in out


def test_problem_that_does_not_fit_the_domain(tmp_path: Path) -> None:
    path = tmp_path / "other.pddl"
    path.write_text(PROBLEM.read_text().replace("(handempty)", "(handempty) (levitating b1)"))
    code, _, err = run(DOMAIN, path)
    assert code == 1
    assert str(path) in err and "levitating" in err


def test_timeout_exits_1_and_says_so() -> None:
    code, _, err = run(DOMAIN, PROBLEM, "--timeout", "0.01")
    assert code == 1
    assert "out of time" in err


@pytest.mark.parametrize("value", ["0", "-3"])
def test_nonsense_timeout_is_a_usage_error(value: str) -> None:
    code, _, err = run(DOMAIN, PROBLEM, "--timeout", value)
    assert code == 2
    assert "timeout" in err


def test_help_explains_the_command() -> None:
    result = runner.invoke(app, ["plan", "--help"])
    assert result.exit_code == 0
    assert "--optimal" in result.stdout and "--timeout" in result.stdout
    assert "Exit status" in result.stdout
