"""The Fast Downward adapter: answers, plans, limits, clean-up and concurrency."""

from __future__ import annotations

import subprocess
import sys
import threading
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import replace
from pathlib import Path

import pytest

from dominfer.errors import PDDLError, PlannerError
from dominfer.logic import Domain, Plan, Problem
from dominfer.logic.pddl_io import domain_to_pddl, problem_to_pddl
from dominfer.planning import PlannerConfig, PlannerResult, PlanStatus, solve
from dominfer.planning import fast_downward as fd
from tests.planning.blocksworld import (
    SUSSMAN_OPTIMAL_LENGTH,
    blocksworld_problem,
    sussman_anomaly,
    trivial_problem,
    unsolvable_problem,
)

linux_only = pytest.mark.skipif(not Path("/proc/self/stat").is_file(), reason="reads /proc")


def processes_mentioning(text: str) -> list[str]:
    """Command lines of the running processes that contain ``text``."""
    found = []
    for cmdline in Path("/proc").glob("[0-9]*/cmdline"):
        try:
            args = cmdline.read_bytes().replace(b"\0", b" ").decode(errors="replace")
        except OSError:
            continue  # the process ended while we looked
        if text in args:
            found.append(f"{cmdline.parent.name}: {args}")
    return found


def assert_valid_plan(result: PlannerResult, domain: Domain, problem: Problem) -> Plan:
    assert result.status is PlanStatus.SOLVED, result.message
    assert result.plan is not None
    result.plan.replay(domain, problem)  # raises PlanValidationError on a bad step or goal
    return result.plan


# --- answers -----------------------------------------------------------------------------------


@pytest.mark.parametrize("n_blocks", [4, 9, 20])
def test_random_blocksworld_is_solved_with_a_valid_plan(
    bw_domain: Domain, watched: PlannerConfig, planner_dir: Path, n_blocks: int
) -> None:
    problem = blocksworld_problem(n_blocks, seed=0)
    result = solve(bw_domain, problem, watched)
    plan = assert_valid_plan(result, bw_domain, problem)
    assert len(plan) >= 2  # the generator never hands out a problem solved at the start
    assert result.exit_code == 0
    assert result.plan_cost == len(plan)  # unit costs
    assert result.expanded_states is not None and result.expanded_states > 0
    assert result.generated_states is not None
    assert result.generated_states >= result.expanded_states
    assert result.search == "lama-first"
    assert list(planner_dir.iterdir()) == []


def test_optimal_plan_is_shorter_than_lamas_first_plan(bw_domain: Domain) -> None:
    problem = blocksworld_problem(6, seed=1)
    lama = assert_valid_plan(solve(bw_domain, problem), bw_domain, problem)
    optimal_result = solve(bw_domain, problem, PlannerConfig(optimal=True))
    optimal = assert_valid_plan(optimal_result, bw_domain, problem)
    assert optimal_result.search == "astar(lmcut())"
    # On this instance the option visibly changes the answer (20 steps against 12).
    assert len(optimal) < len(lama)


@pytest.mark.parametrize("seed", [0, 2, 3])
def test_optimal_plan_is_never_longer_than_lamas(bw_domain: Domain, seed: int) -> None:
    problem = blocksworld_problem(5, seed)
    lama = assert_valid_plan(solve(bw_domain, problem), bw_domain, problem)
    optimal = solve(bw_domain, problem, PlannerConfig(optimal=True))
    assert len(assert_valid_plan(optimal, bw_domain, problem)) <= len(lama)


def test_optimal_length_of_the_sussman_anomaly(bw_domain: Domain) -> None:
    problem = sussman_anomaly()
    result = solve(bw_domain, problem, PlannerConfig(optimal=True))
    plan = assert_valid_plan(result, bw_domain, problem)
    assert len(plan) == SUSSMAN_OPTIMAL_LENGTH
    assert plan[0].name == "unstack" and plan[0].objects == ("c", "a")


@pytest.mark.parametrize("optimal", [False, True])
def test_unsolvable_problem_is_reported_unsolvable(
    bw_domain: Domain, watched: PlannerConfig, planner_dir: Path, optimal: bool
) -> None:
    result = solve(bw_domain, unsolvable_problem(), replace(watched, optimal=optimal))
    assert result.status is PlanStatus.UNSOLVABLE, result.message
    assert result.plan is None
    assert result.exit_code in (10, 11)
    assert "no plan exists" in result.message
    assert not result.solved
    assert list(planner_dir.iterdir()) == []


def test_text_path_and_objects_give_the_same_plan(bw_domain: Domain, tmp_path: Path) -> None:
    problem = blocksworld_problem(7, seed=3)
    domain_text, problem_text = domain_to_pddl(bw_domain), problem_to_pddl(problem)
    domain_file, problem_file = tmp_path / "d.pddl", tmp_path / "p.pddl"
    domain_file.write_text(domain_text)
    problem_file.write_text(problem_text)
    plans = {
        "objects": solve(bw_domain, problem).plan,
        "text": solve(domain_text, problem_text).plan,
        "paths": solve(domain_file, problem_file).plan,
        "mixed": solve(domain_file, problem).plan,
    }
    assert plans["objects"] is not None
    plans["objects"].replay(bw_domain, problem)
    assert all(plan == plans["objects"] for plan in plans.values()), plans


def test_a_plan_of_one_step(bw_domain: Domain) -> None:
    result = solve(bw_domain, trivial_problem())
    assert_valid_plan(result, bw_domain, trivial_problem())
    assert result.plan is not None and len(result.plan) == 1
    assert result.message == "found a plan of 1 step"
    assert result.summary().startswith("solved: 1 step in ")


# --- input Fast Downward rejects ---------------------------------------------------------------


def test_domain_fast_downward_rejects_is_an_error_with_its_message(
    bw_domain: Domain, watched: PlannerConfig, planner_dir: Path
) -> None:
    # An effect on an undeclared predicate: dominfer's Domain refuses to build it, so it is text.
    text = domain_to_pddl(bw_domain).replace("(and (holding ?x)", "(and (holdingx ?x)", 1)
    assert "holdingx" in text
    result = solve(text, trivial_problem(), watched)
    assert result.status is PlanStatus.ERROR
    assert result.plan is None
    assert result.exit_code == 31
    assert "translator rejected the input" in result.message
    assert "Undefined predicate" in result.message and "holdingx" in result.message
    assert list(planner_dir.iterdir()) == []


def test_problem_with_an_undeclared_type_is_an_error_naming_the_type(bw_domain: Domain) -> None:
    text = problem_to_pddl(trivial_problem()).replace("- block", "- blok")
    result = solve(bw_domain, text)
    assert result.status is PlanStatus.ERROR
    assert "blok" in result.message.splitlines()[1]  # the exception line comes first


def test_error_messages_name_the_input_not_the_temporary_file(
    bw_domain: Domain, tmp_path: Path
) -> None:
    broken = tmp_path / "broken-problem.pddl"
    broken.write_text("(define (problem p) (:domain blocksworld)")  # missing ')'
    result = solve(bw_domain, broken)
    assert result.status is PlanStatus.ERROR
    assert str(broken) in result.message
    assert "dominfer-fd-" not in result.message


def test_unreadable_input_raises_pddl_error(bw_domain: Domain, tmp_path: Path) -> None:
    with pytest.raises(PDDLError, match="cannot read problem file"):
        solve(bw_domain, tmp_path / "missing.pddl")
    with pytest.raises(PDDLError, match=r"pass a pathlib\.Path"):
        solve(bw_domain, str(tmp_path / "missing.pddl"))


# --- limits and clean-up -----------------------------------------------------------------------


@linux_only
def test_tiny_timeout_is_reported_and_leaves_nothing_behind(
    bw_domain: Domain, planner_dir: Path
) -> None:
    config = PlannerConfig(timeout_s=0.05, temp_dir=planner_dir)
    result = solve(bw_domain, blocksworld_problem(9, seed=0), config)
    assert result.status is PlanStatus.TIMEOUT
    assert result.plan is None and result.exit_code is None
    assert "0.05 s" in result.message
    assert result.wall_time_s < 0.05 + 1.5
    assert processes_mentioning(str(planner_dir)) == []
    assert list(planner_dir.iterdir()) == []


@linux_only
def test_timeout_during_search_kills_the_search_process(
    bw_domain: Domain, planner_dir: Path
) -> None:
    # Optimal search on 20 blocks runs for minutes; stop it after the search has started.
    config = PlannerConfig(optimal=True, timeout_s=2.0, temp_dir=planner_dir)
    seen: list[str] = []
    done = threading.Event()

    def watch() -> None:
        while not done.is_set():
            seen.extend(p for p in processes_mentioning(str(planner_dir)) if "downward " in p)
            time.sleep(0.05)

    watcher = threading.Thread(target=watch)
    watcher.start()
    try:
        result = solve(bw_domain, blocksworld_problem(20, seed=1), config)
    finally:
        done.set()
        watcher.join()
    assert result.status is PlanStatus.TIMEOUT
    assert seen, "the search binary never ran; the test would prove nothing"
    assert 2.0 <= result.wall_time_s < 2.0 + 1.5
    assert processes_mentioning(str(planner_dir)) == []
    assert list(planner_dir.iterdir()) == []


@linux_only
def test_an_interrupt_stops_the_planner_and_removes_its_files(
    bw_domain: Domain, planner_dir: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    class Interrupted(subprocess.Popen[bytes]):
        calls = 0

        def wait(self, timeout: float | None = None) -> int:
            Interrupted.calls += 1
            if Interrupted.calls == 1:  # the planner's main wait: Ctrl-C while it runs
                time.sleep(0.8)
                raise KeyboardInterrupt
            return super().wait(timeout)

    monkeypatch.setattr(fd.subprocess, "Popen", Interrupted)
    config = PlannerConfig(optimal=True, temp_dir=planner_dir)
    with pytest.raises(KeyboardInterrupt):
        solve(bw_domain, blocksworld_problem(20, seed=1), config)
    assert processes_mentioning(str(planner_dir)) == []
    assert list(planner_dir.iterdir()) == []


def test_memory_limit_changes_the_result(bw_domain: Domain) -> None:
    problem = trivial_problem()
    assert solve(bw_domain, problem, PlannerConfig(memory_limit_mb=2000)).solved
    starved = solve(bw_domain, problem, PlannerConfig(memory_limit_mb=15))
    assert starved.status is PlanStatus.ERROR
    assert starved.exit_code not in (0, None)


# --- concurrency -------------------------------------------------------------------------------


def test_concurrent_calls_from_a_thread_pool(bw_domain: Domain, planner_dir: Path) -> None:
    config = PlannerConfig(temp_dir=planner_dir)
    problems = [blocksworld_problem(8, seed) for seed in range(8)]
    with ThreadPoolExecutor(max_workers=4) as pool:
        results = list(pool.map(lambda p: solve(bw_domain, p, config), problems))
    for problem, result in zip(problems, results, strict=True):
        assert_valid_plan(result, bw_domain, problem)  # each plan solves its own problem
    # ... and is the plan a call on its own finds.
    assert results[5].plan == solve(bw_domain, problems[5]).plan
    assert list(planner_dir.iterdir()) == []


# --- failures that are not answers -------------------------------------------------------------


def test_missing_planner_names_the_package(
    bw_domain: Domain, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(fd.importlib.util, "find_spec", lambda name: None)
    with pytest.raises(PlannerError, match="pip install up-fast-downward"):
        solve(bw_domain, trivial_problem())


def test_planner_that_cannot_start_raises_planner_error(
    bw_domain: Domain, planner_dir: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(sys, "executable", str(planner_dir / "no-such-python"))
    with pytest.raises(PlannerError, match="cannot start Fast Downward"):
        solve(bw_domain, trivial_problem(), PlannerConfig(temp_dir=planner_dir))
    assert list(planner_dir.iterdir()) == []


@pytest.mark.parametrize(
    "kwargs",
    [
        {"timeout_s": 0},
        {"timeout_s": -1.0},
        {"timeout_s": float("inf")},
        {"timeout_s": float("nan")},
        {"memory_limit_mb": 0},
        {"memory_limit_mb": 1.5},
        {"optimal": "yes"},
    ],
)
def test_config_refuses_nonsense(kwargs: dict[str, object]) -> None:
    with pytest.raises(PlannerError):
        PlannerConfig(**kwargs)  # type: ignore[arg-type]


def test_result_holds_a_plan_exactly_when_solved() -> None:
    with pytest.raises(PlannerError):
        PlannerResult(PlanStatus.SOLVED, None, 0.1, 0)
    with pytest.raises(PlannerError):
        PlannerResult(PlanStatus.TIMEOUT, Plan(), 0.1, None)


# --- exit codes that are hard to provoke -------------------------------------------------------


@pytest.mark.parametrize(
    ("code", "status", "words"),
    [
        (12, PlanStatus.UNSOLVABLE, "not proven"),
        (20, PlanStatus.ERROR, "out of memory"),
        (22, PlanStatus.ERROR, "out of memory"),
        (23, PlanStatus.TIMEOUT, "time limit"),
        (32, PlanStatus.ERROR, "search crashed"),
        (247, PlanStatus.ERROR, "killed by signal 9"),
        (-9, PlanStatus.ERROR, "killed by signal 9"),
        (0, PlanStatus.ERROR, "wrote no plan"),
    ],
)
def test_exit_codes_map_to_statuses(code: int, status: PlanStatus, words: str) -> None:
    result = fd._result(PlannerConfig(), code, 1.0, "INFO     Running search\n", "", None)
    assert result.status is status
    assert words in result.message
    assert result.exit_code == code
