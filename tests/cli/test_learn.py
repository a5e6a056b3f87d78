"""``dominfer learn`` on trajectory files of the blocksworld, and on broken inputs."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from typer.testing import CliRunner

from dominfer.cli.main import app
from dominfer.inference.learn import learn_from_trajectories
from dominfer.logic import Action, Atom, Domain, LiftedAtom
from dominfer.logic.pddl_io import domain_from_pddl, read_domain, write_domain
from dominfer.logic.trajectory_file import SymbolicTrajectory, read_trajectory, write_trajectory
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
    assert value["schema"] == "dominfer.learn-report/3"
    assert value["sources"] == [str(p) for p in traces]
    stack = value["actions"]["stack"]
    assert stack["instances"] > 0
    assert stack["add_effects"] == [
        a.to_pddl() for a in sorted(learned.action("stack").add_effects)
    ]
    assert "score" not in stack and "score" not in value
    assert stack["support"]["preconditions"] == {"(clear ?y)": stack["instances"]} | {
        "(holding ?x)": stack["instances"]
    }
    assert "(on ?x ?y)" in stack["redundant"]["negative_preconditions"]
    assert value["config"]["negatives"] == "needed"


def test_truth_prints_precision_and_recall(files: tuple[Path, list[Path]], tmp_path: Path) -> None:
    domain, traces = files
    truth = tmp_path / "truth.pddl"
    write_domain(truth, blocksworld_domain())
    report = tmp_path / "r.json"
    code, _, err = run(domain, *traces, "--truth", truth, "--report", report)
    assert code == 0, err
    # pick-up: 3 positive preconditions learned, 3 true, 3 correct; no negative one either way
    assert "pick-up: " in err and "pre P 1.00 R 1.00 (3/3/3), not-pre P 1.00 R 1.00 (0/0/0)" in err
    assert "; average over 4 action(s): pre P 1.00 R 1.00 (9/9/9)" in err
    assert "all P 1.00 R 1.00" in err and "not scored" not in err
    value = json.loads(report.read_text())
    score = value["actions"]["pick-up"]["score"]
    assert score["preconditions"] == {
        "precision": 1.0,
        "recall": 1.0,
        "learned": 3,
        "true": 3,
        "correct": 3,
    }
    assert value["score"]["precision"] == value["score"]["recall"] == 1.0
    assert value["schema"] == "dominfer.learn-report/3"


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
    truth = tmp_path / "truth.pddl"
    write_domain(truth, blocksworld_domain())
    code, out, err = run(domain, only, "--truth", truth)
    assert code == 0, err
    assert "; warning: stack was never demonstrated" in err  # a PDDL comment too
    assert "; not scored (never demonstrated): put-down, stack, unstack" in err
    assert "; average over 1 action(s)" in err
    assert domain_from_pddl(out).action("stack").preconditions == frozenset()


def test_usage_errors_exit_2(files: tuple[Path, list[Path]]) -> None:
    domain, _ = files
    assert run(domain)[0] == 2  # no trajectory
    assert run(domain, "--bogus")[0] == 2


def _stack_negatives(domain: Path, traces: list[Path], *options: str) -> frozenset[LiftedAtom]:
    code, out, err = run(domain, *traces, *options)
    assert code == 0, err
    return domain_from_pddl(out, "<stdout>").action("stack").negative_preconditions


def test_negatives_option_changes_the_learned_domain(files: tuple[Path, list[Path]]) -> None:
    domain, traces = files
    needed = _stack_negatives(domain, traces)  # holding ?x rules out every negated add effect
    effects = _stack_negatives(domain, traces, "--negatives", "effects")
    observed = _stack_negatives(domain, traces, "--negatives", "observed")
    none = _stack_negatives(domain, traces, "--negatives", "none")
    assert needed == none == frozenset()
    assert effects == {LiftedAtom("on", ("x", "y")), LiftedAtom("clear", ("x",))} | {
        LiftedAtom("handempty", ())
    }
    assert effects < observed  # and what was seen but never before a stack
    assert run(domain, *traces, "--negatives", "every")[0] == 2


def test_support_and_keep_implied_change_the_learned_domain(tmp_path: Path) -> None:
    classical = BY_NAME["hanoi"]
    truth = classical.domain()
    bare = Domain(truth.name, truth.types, truth.predicates, (a.signature() for a in truth.actions))
    write_domain(tmp_path / "hanoi.pddl", bare)
    paths = []
    for i, trace in enumerate(training_traces(classical, walks=2, plans=1)):
        if i == 0:  # one tick at which the tracker missed that the disc moved next was clear
            states = list(trace.states)
            states[3] = states[3] - {Atom("clear", trace.actions[3].objects[:1])}
            trace = SymbolicTrajectory(trace.objects, states, trace.actions)
        paths.append(tmp_path / f"h{i}.traj")
        write_trajectory(paths[-1], trace)

    def move(*options: str) -> Action:
        code, out, err = run(tmp_path / "hanoi.pddl", *paths, *options)
        assert code == 0, err
        return domain_from_pddl(out, "<stdout>").action("move")

    clear_disc, implied = LiftedAtom("clear", ("disc",)), LiftedAtom("smaller", ("from", "disc"))
    exact = move()
    assert clear_disc not in exact.preconditions  # the missed tick drops a true precondition
    assert implied not in exact.preconditions
    tolerant = move("--support", "0.9")
    assert clear_disc in tolerant.preconditions
    assert implied in move("--support", "0.9", "--keep-implied").preconditions
    assert run(tmp_path / "hanoi.pddl", *paths, "--support", "0.4")[0] == 2


def test_a_trace_with_negative_literals_reads_both_ways(tmp_path: Path) -> None:
    # the first pick-up saw neither (clear b2) nor its negation (the top of b2 was hidden), and
    # nothing before it tells: closed-world it was false, which refutes (clear ?x); read
    # partially it is unknown, and the pick-up that saw (clear b1) keeps it, as uncertain
    write_domain(tmp_path / "domain.pddl", blocksworld_domain())
    others = "(not (on b1 b2)) (not (on b2 b1))"
    (tmp_path / "t.traj").write_text(
        f"""(:trajectory (:objects b1 b2 - block)
  (:init (clear b1) (ontable b1) (ontable b2) (handempty) (not (holding b1)) (not (holding b2))
         {others})
  (:action (pick-up b2))
  (:state (holding b2) (clear b1) (ontable b1) (not (clear b2)) (not (ontable b2))
          (not (handempty)) (not (holding b1)) {others})
  (:action (put-down b2))
  (:state (clear b1) (clear b2) (ontable b1) (ontable b2) (handempty) (not (holding b1))
          (not (holding b2)) {others})
  (:action (pick-up b1))
  (:state (holding b1) (clear b2) (ontable b2) (not (clear b1)) (not (ontable b1))
          (not (handempty)) (not (holding b2)) {others}))
""",
        encoding="utf-8",
    )
    clear = LiftedAtom("clear", ("x",))
    learned = {}
    for observability in ("full", "partial"):
        report = tmp_path / f"{observability}.json"
        code, out, err = run(
            tmp_path / "domain.pddl",
            tmp_path / "t.traj",
            "--observability",
            observability,
            "--keep-implied",
            "--report",
            report,
        )
        assert code == 0, err
        learned[observability] = domain_from_pddl(out).action("pick-up")
        value = json.loads(report.read_text())["actions"]["pick-up"]
        if observability == "partial":
            assert value["uncertain"]["preconditions"] == {"(clear ?x)": 1}
            assert "uncertain" in err
        else:
            assert value["uncertain"]["preconditions"] == {}
    assert clear not in learned["full"].preconditions
    assert clear in learned["partial"].preconditions
