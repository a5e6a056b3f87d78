"""``dominfer learn`` on trajectory files of the blocksworld, and on broken inputs."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from typer.testing import CliRunner

from dominfer.cli.main import app
from dominfer.inference.learn import learn_from_trajectories
from dominfer.logic import Domain
from dominfer.logic.pddl_io import domain_from_pddl, read_domain, write_domain
from dominfer.logic.trajectory_file import read_trajectory, write_trajectory
from dominfer.planning import solve
from tests.inference.classical import BY_NAME, training_traces
from tests.planning.blocksworld import blocksworld_domain, blocksworld_problem

runner = CliRunner()


def run(*args: str | Path) -> tuple[int, str, str]:
    result = runner.invoke(app, ["learn", *map(str, args)])
    return result.exit_code, result.stdout, result.stderr


@pytest.fixture(scope="module")
def files(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, list[Path]]:
    """The blocksworld's signatures (no bodies) and its training traces, one file each,
    alternately in the two variants."""
    folder = tmp_path_factory.mktemp("learn")
    truth = blocksworld_domain()
    bare = Domain(truth.name, truth.types, truth.predicates, (a.signature() for a in truth.actions))
    write_domain(folder / "domain.pddl", bare)
    paths = []
    for i, trace in enumerate(training_traces(BY_NAME["blocksworld"], walks=4, plans=1)):
        path = folder / f"t{i}.traj"
        write_trajectory(path, trace, with_objects=i % 2 == 0)
        paths.append(path)
    return folder / "domain.pddl", paths


def test_prints_the_learned_domain_which_fast_downward_solves_with(
    files: tuple[Path, list[Path]],
) -> None:
    domain, traces = files
    code, out, err = run(domain, *traces)
    assert code == 0, err
    learned = domain_from_pddl(out, "<stdout>")
    expected = learn_from_trajectories(
        read_domain(domain), [read_trajectory(p, read_domain(domain)) for p in traces]
    ).domain
    assert learned == expected
    assert learned.action("stack").preconditions  # learned, not the empty signature
    problem = blocksworld_problem(6, 7)
    result = solve(learned, problem)
    assert result.plan is not None, result.message
    result.plan.replay(blocksworld_domain(), problem)
    assert f"from {len(traces)} trajectory file(s)" in err
    assert ";   stack: " in err and "instance(s)" in err


def test_out_and_report_are_written(files: tuple[Path, list[Path]], tmp_path: Path) -> None:
    domain, traces = files
    out, report = tmp_path / "learned.pddl", tmp_path / "report.json"
    code, stdout, err = run(domain, *traces, "--out", out, "--report", report)
    assert code == 0, err
    learned = read_domain(out)
    assert "(define" not in stdout and f"; wrote {out} and {report}" in stdout
    value = json.loads(report.read_text())
    assert value["schema"] == "dominfer.learn-report/1"
    assert value["sources"] == [str(p) for p in traces]
    stack = value["actions"]["stack"]
    assert stack["instances"] > 0
    assert stack["add_effects"] == [
        a.to_pddl() for a in sorted(learned.action("stack").add_effects)
    ]
    assert "score" not in stack


def test_truth_prints_precision_and_recall(files: tuple[Path, list[Path]], tmp_path: Path) -> None:
    domain, traces = files
    truth = tmp_path / "truth.pddl"
    write_domain(truth, blocksworld_domain())
    report = tmp_path / "r.json"
    code, _, err = run(domain, *traces, "--truth", truth, "--report", report)
    assert code == 0, err
    assert "precondition P " in err and "effect P 1.00 R 1.00" in err
    score = json.loads(report.read_text())["actions"]["pick-up"]["score"]
    assert score["preconditions"] == {"precision": 1.0, "recall": 1.0}


def test_a_bad_trajectory_names_its_place_and_writes_nothing(
    files: tuple[Path, list[Path]], tmp_path: Path
) -> None:
    domain, traces = files
    bad = tmp_path / "bad.traj"
    bad.write_text("(:trajectory\n  (:state (clear b1))\n  (:action (fly b1))\n  (:state))\n")
    out = tmp_path / "learned.pddl"
    out.write_text("keep me\n")
    code, stdout, err = run(domain, traces[0], bad, "--out", out, "--report", tmp_path / "r.json")
    assert code == 1
    assert f"{bad}:3:12: unknown action 'fly'" in err
    assert out.read_text() == "keep me\n" and not (tmp_path / "r.json").exists()
    assert stdout == ""


def test_a_missing_file_is_a_clear_error(files: tuple[Path, list[Path]], tmp_path: Path) -> None:
    domain, _ = files
    code, _, err = run(domain, tmp_path / "nowhere.traj")
    assert code == 1 and "nowhere.traj: cannot read trajectory file" in err


def test_an_action_never_seen_is_warned_about(
    files: tuple[Path, list[Path]], tmp_path: Path
) -> None:
    domain, _ = files
    only = tmp_path / "one.traj"
    only.write_text(
        "(:trajectory (:state (clear b1) (ontable b1) (handempty))\n"
        "  (:action (pick-up b1)) (:state (holding b1)))\n"
    )
    code, out, err = run(domain, only)
    assert code == 0, err
    assert "warning: stack was never demonstrated" in err
    assert domain_from_pddl(out).action("stack").preconditions == frozenset()


def test_usage_errors_exit_2(files: tuple[Path, list[Path]]) -> None:
    domain, _ = files
    assert run(domain)[0] == 2  # no trajectory
    assert run(domain, "--bogus")[0] == 2


def test_negatives_option_changes_the_learned_domain(files: tuple[Path, list[Path]]) -> None:
    domain, traces = files
    code, default, err = run(domain, *traces)
    assert code == 0, err
    code, observed, err = run(domain, *traces, "--negatives", "observed")
    assert code == 0, err
    few = domain_from_pddl(default, "<default>").action("stack").negative_preconditions
    more = domain_from_pddl(observed, "<observed>").action("stack").negative_preconditions
    assert few < more  # the negated add effects, and what was seen but never before a stack
    assert run(domain, *traces, "--negatives", "every")[0] == 2
