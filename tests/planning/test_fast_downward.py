"""The Fast Downward adapter: answers, plans, limits, clean-up and concurrency, for both runners
(the warm worker and the per-call driver), and what the worker and the cache add."""

from __future__ import annotations

import os
import selectors
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from concurrent.futures import ThreadPoolExecutor
from dataclasses import replace
from pathlib import Path

import pytest

from dominfer.errors import PDDLError, PlannerError
from dominfer.logic import Domain, Plan, Problem
from dominfer.logic.pddl_io import domain_to_pddl, problem_to_pddl
from dominfer.planning import PlannerConfig, PlannerResult, PlanStatus, fd_worker, solve
from dominfer.planning import fast_downward as fd
from tests.planning.blocksworld import (
    SUSSMAN_OPTIMAL_LENGTH,
    blocksworld_domain,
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


@pytest.fixture(autouse=True)
def no_cached_answers() -> Iterator[None]:
    """Each test plans for itself: answers cached by an earlier test would hide the planner."""
    fd.clear_cache()
    yield
    fd.clear_cache()


@pytest.fixture(params=fd.RUNNERS)
def runner(request: pytest.FixtureRequest) -> str:
    """Each runner in turn: the warm worker and Fast Downward's own driver."""
    return str(request.param)


@pytest.fixture
def run_watched(watched: PlannerConfig, runner: str) -> PlannerConfig:
    """The watched default configuration, with each runner in turn."""
    return replace(watched, runner=runner)


@pytest.fixture
def no_idle_workers() -> Iterator[None]:
    """No warm worker to begin with (earlier tests may have left several)."""
    fd.stop_workers()
    yield
    fd.stop_workers()


def idle_worker_pids() -> list[int]:
    return [worker.pid for _, worker in fd._WORKERS._idle]


def alive(pid: int) -> bool:
    stat = Path(f"/proc/{pid}/stat")
    try:
        return stat.read_text().rsplit(")", 1)[1].split()[0] not in ("Z", "X")
    except (OSError, IndexError):
        return False


def assert_valid_plan(result: PlannerResult, domain: Domain, problem: Problem) -> Plan:
    assert result.status is PlanStatus.SOLVED, result.message
    assert result.plan is not None
    result.plan.replay(domain, problem)  # raises PlanValidationError on a bad step or goal
    return result.plan


# --- answers -----------------------------------------------------------------------------------


@pytest.mark.parametrize("n_blocks", [4, 9, 20])
def test_random_blocksworld_is_solved_with_a_valid_plan(
    bw_domain: Domain, run_watched: PlannerConfig, planner_dir: Path, n_blocks: int
) -> None:
    problem = blocksworld_problem(n_blocks, seed=0)
    result = solve(bw_domain, problem, run_watched)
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
    bw_domain: Domain, run_watched: PlannerConfig, planner_dir: Path, optimal: bool
) -> None:
    result = solve(bw_domain, unsolvable_problem(), replace(run_watched, optimal=optimal))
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
    bw_domain: Domain, run_watched: PlannerConfig, planner_dir: Path
) -> None:
    # An effect on an undeclared predicate: dominfer's Domain refuses to build it, so it is text.
    text = domain_to_pddl(bw_domain).replace("(and (holding ?x)", "(and (holdingx ?x)", 1)
    assert "holdingx" in text
    result = solve(text, trivial_problem(), run_watched)
    assert result.status is PlanStatus.ERROR
    assert result.plan is None
    assert result.exit_code == 31
    assert "translator rejected the input" in result.message
    assert "Undefined predicate" in result.message and "holdingx" in result.message
    assert list(planner_dir.iterdir()) == []


def test_problem_with_an_undeclared_type_is_an_error_naming_the_type(
    bw_domain: Domain, runner: str
) -> None:
    text = problem_to_pddl(trivial_problem()).replace("- block", "- blok")
    result = solve(bw_domain, text, PlannerConfig(runner=runner))
    assert result.status is PlanStatus.ERROR
    assert "blok" in result.message.splitlines()[1]  # the exception line comes first


def test_error_messages_name_the_input_not_the_temporary_file(
    bw_domain: Domain, tmp_path: Path, runner: str
) -> None:
    broken = tmp_path / "broken-problem.pddl"
    broken.write_text("(define (problem p) (:domain blocksworld)")  # missing ')'
    result = solve(bw_domain, broken, PlannerConfig(runner=runner))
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
    bw_domain: Domain, planner_dir: Path, runner: str
) -> None:
    # A warm worker solves 9 blocks in about 0.05 s: optimal search makes the limit certain.
    config = PlannerConfig(optimal=True, timeout_s=0.05, temp_dir=planner_dir, runner=runner)
    result = solve(bw_domain, blocksworld_problem(20, seed=1), config)
    assert result.status is PlanStatus.TIMEOUT
    assert result.plan is None and result.exit_code is None
    assert "0.05 s" in result.message
    assert result.wall_time_s < 0.05 + 1.5
    assert processes_mentioning(str(planner_dir)) == []
    assert list(planner_dir.iterdir()) == []


@linux_only
def test_timeout_during_search_kills_the_search_process(
    bw_domain: Domain, planner_dir: Path, runner: str
) -> None:
    # Optimal search on 20 blocks runs for minutes; stop it after the search has started.
    config = PlannerConfig(optimal=True, timeout_s=2.0, temp_dir=planner_dir, runner=runner)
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
def test_an_interrupt_stops_the_driver_and_removes_its_files(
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
    config = PlannerConfig(optimal=True, temp_dir=planner_dir, runner="driver")
    with pytest.raises(KeyboardInterrupt):
        solve(bw_domain, blocksworld_problem(20, seed=1), config)
    assert Interrupted.calls > 0  # the patched wait ran: the interrupt came mid-planning
    assert processes_mentioning(str(planner_dir)) == []
    assert list(planner_dir.iterdir()) == []


@linux_only
def test_an_interrupt_stops_the_worker_and_removes_its_files(
    bw_domain: Domain, planner_dir: Path, monkeypatch: pytest.MonkeyPatch, no_idle_workers: None
) -> None:
    waits: list[int] = []
    wait = fd_worker.Worker._wait_readable

    def interrupted(selector: selectors.BaseSelector, timeout_s: float) -> bool:
        waits.append(1)
        if len(waits) == 2:  # the first wait is the new worker's start: Ctrl-C mid-search
            time.sleep(0.8)
            raise KeyboardInterrupt
        return wait(selector, timeout_s)

    monkeypatch.setattr(fd_worker.Worker, "_wait_readable", staticmethod(interrupted))
    config = PlannerConfig(optimal=True, temp_dir=planner_dir)
    with pytest.raises(KeyboardInterrupt):
        solve(bw_domain, blocksworld_problem(20, seed=1), config)
    assert len(waits) == 2
    assert processes_mentioning(str(planner_dir)) == []
    assert list(planner_dir.iterdir()) == []
    assert idle_worker_pids() == []  # the interrupted worker was killed, not kept


def test_memory_limit_changes_the_result(bw_domain: Domain, runner: str) -> None:
    problem = trivial_problem()
    assert solve(bw_domain, problem, PlannerConfig(memory_limit_mb=2000, runner=runner)).solved
    starved = solve(bw_domain, problem, PlannerConfig(memory_limit_mb=15, runner=runner))
    assert starved.status is PlanStatus.ERROR
    assert starved.exit_code not in (0, None)


# --- concurrency -------------------------------------------------------------------------------


def test_concurrent_calls_from_a_thread_pool(
    bw_domain: Domain, planner_dir: Path, runner: str
) -> None:
    config = PlannerConfig(temp_dir=planner_dir, runner=runner, cache=False)
    problems = [blocksworld_problem(8, seed) for seed in range(8)]
    with ThreadPoolExecutor(max_workers=4) as pool:
        results = list(pool.map(lambda p: solve(bw_domain, p, config), problems))
    for problem, result in zip(problems, results, strict=True):
        assert_valid_plan(result, bw_domain, problem)  # each plan solves its own problem
    # ... and is the plan a call on its own finds.
    assert results[5].plan == solve(bw_domain, problems[5], config).plan
    assert list(planner_dir.iterdir()) == []


# --- failures that are not answers -------------------------------------------------------------


def test_missing_planner_names_the_package(
    bw_domain: Domain, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(fd.importlib.util, "find_spec", lambda name: None)
    with pytest.raises(PlannerError, match="pip install up-fast-downward"):
        solve(bw_domain, trivial_problem())


def test_planner_that_cannot_start_raises_planner_error(
    bw_domain: Domain, planner_dir: Path, monkeypatch: pytest.MonkeyPatch, runner: str
) -> None:
    solve(bw_domain, trivial_problem())  # a warm worker of the real interpreter is at hand ...
    monkeypatch.setattr(sys, "executable", str(planner_dir / "no-such-python"))
    with pytest.raises(PlannerError, match="cannot start Fast Downward"):  # ... and not used
        config = PlannerConfig(temp_dir=planner_dir, runner=runner, cache=False)
        solve(bw_domain, trivial_problem(), config)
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
        {"runner": "subprocess"},
        {"cache": 1},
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


# --- the warm worker ---------------------------------------------------------------------------

REFERENCE_BLOCKSWORLD = (
    Path(fd_worker.__file__).parents[1] / "logic" / "domains" / "blocksworld.pddl"
)

# The simulator's blocksworld: a type hierarchy and negative preconditions.
SIM_PROBLEM = """(define (problem three) (:domain blocksworld)
  (:objects a b c - block)
  (:init (on_table a) (on_table b) (on b c) (on_table c) (clear a) (clear b) (hand_empty)
         (on_table a))
  (:goal (and (on a b) (on b c) (not (holding c)))))
"""  # (on_table a) twice: the translator warns about it, once per run


def translation_cases(bw_domain: Domain) -> list[tuple[str, str]]:
    """Domain and problem texts that exercise the translator: sizes, a warning, no solution."""
    bw = domain_to_pddl(bw_domain)
    cases = [(bw, problem_to_pddl(blocksworld_problem(n, seed))) for n, seed in [(4, 0), (9, 2)]]
    cases.append((bw, problem_to_pddl(blocksworld_problem(20, 1))))
    cases.append((bw, problem_to_pddl(unsolvable_problem())))
    cases.append((REFERENCE_BLOCKSWORLD.read_text(), SIM_PROBLEM))
    return cases


def test_a_warm_worker_writes_the_translators_own_sas_file(
    bw_domain: Domain, tmp_path: Path
) -> None:
    """One worker translating problem after problem gives byte for byte the SAS file of a fresh
    translator process (what the driver runs), with the same warnings: its state is reset."""
    downward = fd.locate_fast_downward().parent
    worker = fd_worker.Worker(sys.executable, downward, start_timeout_s=60)
    try:
        for i, (domain_text, problem_text) in enumerate(2 * translation_cases(bw_domain)):
            folder = tmp_path / f"case{i}"
            folder.mkdir()
            (folder / "d.pddl").write_text(domain_text)
            (folder / "p.pddl").write_text(problem_text)
            request = {
                "dir": str(folder),
                "domain": str(folder / "d.pddl"),
                "problem": str(folder / "p.pddl"),
                "alias": "lama-first",
                "search": [],
                "memory_limit": None,
            }
            reply = worker.request(request, timeout_s=60)
            assert reply["code"] in (0, 11), reply  # solved, or unsolvable (one case)
            translate = [sys.executable, "-m", "fast_downward.translate"]
            fresh = subprocess.run(
                [*translate, "d.pddl", "p.pddl", "--sas-file", "fresh.sas"],
                cwd=folder,
                env={**os.environ, "PYTHONPATH": str(downward / "builds" / "release" / "bin")},
                capture_output=True,
                text=True,
                check=True,
            )
            assert (folder / "output.sas").read_bytes() == (folder / "fresh.sas").read_bytes()
            assert reply["stderr"].startswith(fresh.stderr)  # the search adds nothing on success
            if "(on_table a))" in problem_text:
                assert "specified twice" in reply["stderr"]
    finally:
        worker.kill()
    assert not alive(worker.pid)


@pytest.mark.parametrize("optimal", [False, True])
def test_both_runners_find_the_same_plans(bw_domain: Domain, optimal: bool) -> None:
    problems = [sussman_anomaly(), trivial_problem(), unsolvable_problem()]
    problems += [blocksworld_problem(n, seed) for n, seed in [(5, 0), (6, 1), (7, 3)]]
    if not optimal:
        problems += [blocksworld_problem(n, 0) for n in (12, 20)]
    for problem in problems:
        results = {
            runner: solve(bw_domain, problem, PlannerConfig(optimal, runner=runner, cache=False))
            for runner in fd.RUNNERS
        }
        worker, driver = results["worker"], results["driver"]
        assert worker.status is driver.status, problem.name
        assert worker.plan == driver.plan, problem.name
        assert worker.expanded_states == driver.expanded_states, problem.name
        assert worker.exit_code == driver.exit_code, problem.name
    reference = REFERENCE_BLOCKSWORLD.read_text()
    same = {runner: solve(reference, SIM_PROBLEM, PlannerConfig(optimal, runner=runner)).plan
            for runner in fd.RUNNERS}  # fmt: skip
    assert same["worker"] is not None and same["worker"] == same["driver"]


def test_a_worker_is_reused_from_call_to_call(bw_domain: Domain, no_idle_workers: None) -> None:
    config = PlannerConfig(cache=False)
    solve(bw_domain, trivial_problem(), config)
    pids = idle_worker_pids()
    assert len(pids) == 1
    solve(bw_domain, sussman_anomaly(), config)
    assert idle_worker_pids() == pids
    fd.stop_workers()
    assert idle_worker_pids() == []
    assert not alive(pids[0])


@linux_only
def test_a_timeout_kills_the_worker_and_the_next_call_gets_a_new_one(
    bw_domain: Domain, planner_dir: Path, no_idle_workers: None
) -> None:
    solve(bw_domain, trivial_problem(), PlannerConfig(cache=False))
    (old,) = idle_worker_pids()
    config = PlannerConfig(optimal=True, timeout_s=1.0, temp_dir=planner_dir)
    assert solve(bw_domain, blocksworld_problem(20, seed=1), config).status is PlanStatus.TIMEOUT
    assert not alive(old)
    assert idle_worker_pids() == []
    assert solve(bw_domain, trivial_problem(), PlannerConfig(cache=False)).solved
    assert idle_worker_pids() not in ([], [old])


@linux_only
def test_a_worker_that_dies_mid_call_is_an_error_and_leaves_nothing(
    bw_domain: Domain, planner_dir: Path, no_idle_workers: None
) -> None:
    solve(bw_domain, trivial_problem(), PlannerConfig(cache=False))
    (pid,) = idle_worker_pids()

    def kill_worker_during_search() -> None:
        deadline = time.monotonic() + 20
        while time.monotonic() < deadline:
            if any("downward " in p for p in processes_mentioning(str(planner_dir))):
                os.kill(pid, signal.SIGKILL)  # the worker only: its search is left running
                return
            time.sleep(0.02)

    killer = threading.Thread(target=kill_worker_during_search)
    killer.start()
    config = PlannerConfig(optimal=True, timeout_s=30, temp_dir=planner_dir)
    try:
        result = solve(bw_domain, blocksworld_problem(20, seed=1), config)
    finally:
        killer.join()
    assert result.status is PlanStatus.ERROR
    assert "killed by signal 9" in result.message
    assert processes_mentioning(str(planner_dir)) == []  # the orphaned search was killed too
    assert list(planner_dir.iterdir()) == []
    assert solve(bw_domain, trivial_problem(), PlannerConfig(cache=False)).solved


@linux_only
def test_a_search_killed_by_a_signal_is_reported_alike_by_both_runners(
    bw_domain: Domain, planner_dir: Path, runner: str
) -> None:
    killed: list[int] = []

    def kill_search() -> None:
        deadline = time.monotonic() + 20
        while time.monotonic() < deadline and not killed:
            for line in processes_mentioning(str(planner_dir)):
                pid, args = line.split(": ", 1)
                if "/downward " in args:
                    os.kill(int(pid), signal.SIGKILL)
                    killed.append(int(pid))
            time.sleep(0.02)

    killer = threading.Thread(target=kill_search)
    killer.start()
    config = PlannerConfig(optimal=True, timeout_s=30, temp_dir=planner_dir, runner=runner)
    try:
        result = solve(bw_domain, blocksworld_problem(20, seed=1), config)
    finally:
        killer.join()
    assert killed
    assert result.status is PlanStatus.ERROR
    assert result.exit_code == 256 - signal.SIGKILL  # as the driver passes it on
    assert "component was killed by signal 9" in result.message
    assert list(planner_dir.iterdir()) == []


@linux_only
def test_a_forked_child_does_not_share_the_parents_worker(bw_domain: Domain) -> None:
    import multiprocessing

    solve(bw_domain, trivial_problem(), PlannerConfig(cache=False))
    pids = idle_worker_pids()
    with multiprocessing.get_context("fork").Pool(1) as pool:
        lengths = pool.starmap(_plan_length_in_a_child, [(6, pids), (7, pids)])
    assert lengths[0] is not None and lengths[1] is not None
    assert idle_worker_pids() == pids  # the parent's idle worker is untouched ...
    assert solve(bw_domain, sussman_anomaly(), PlannerConfig(cache=False)).solved  # ... and works


def _plan_length_in_a_child(n_blocks: int, parents: list[int]) -> int | None:
    inherited = set(idle_worker_pids()) & set(parents)
    if inherited:
        raise AssertionError(f"the child inherited the parent's workers {inherited}")
    result = solve(blocksworld_domain(), blocksworld_problem(n_blocks, 0))
    return None if result.plan is None else len(result.plan)


def test_an_idle_worker_that_died_is_replaced(bw_domain: Domain, no_idle_workers: None) -> None:
    solve(bw_domain, trivial_problem(), PlannerConfig(cache=False))
    (pid,) = idle_worker_pids()
    os.kill(pid, signal.SIGKILL)
    while alive(pid):
        time.sleep(0.01)
    assert solve(bw_domain, sussman_anomaly(), PlannerConfig(cache=False)).solved
    assert idle_worker_pids() not in ([], [pid])


# --- the cache of identical calls --------------------------------------------------------------


def test_an_identical_call_is_answered_from_the_cache(bw_domain: Domain) -> None:
    problem = blocksworld_problem(9, seed=0)
    first = solve(bw_domain, problem)
    again = solve(domain_to_pddl(bw_domain), problem_to_pddl(problem))  # the same text
    assert not first.cached and again.cached
    assert again.plan == first.plan and again.wall_time_s == first.wall_time_s
    # Another configuration is another question.
    assert not solve(bw_domain, problem, PlannerConfig(optimal=True)).cached
    assert not solve(bw_domain, problem, PlannerConfig(memory_limit_mb=2000)).cached
    # The option turns it off.
    assert not solve(bw_domain, problem, PlannerConfig(cache=False)).cached
    # Unsolvable is an answer too.
    solve(bw_domain, unsolvable_problem())
    assert solve(bw_domain, unsolvable_problem()).cached


def test_the_cache_keeps_neither_timeouts_nor_errors_nor_slower_answers(
    bw_domain: Domain,
) -> None:
    slow = blocksworld_problem(20, seed=1)
    config = PlannerConfig(optimal=True, timeout_s=0.5)
    assert solve(bw_domain, slow, config).status is PlanStatus.TIMEOUT
    assert solve(bw_domain, slow, config).status is PlanStatus.TIMEOUT
    assert not solve(bw_domain, slow, config).cached
    broken = problem_to_pddl(trivial_problem()).replace("- block", "- blok")
    assert not solve(bw_domain, broken).cached and not solve(bw_domain, broken).cached
    # An answer that took t seconds is not handed to a call with less time than t.
    problem = blocksworld_problem(9, seed=0)
    found = solve(bw_domain, problem)
    tight = PlannerConfig(timeout_s=found.wall_time_s / 2)
    assert not solve(bw_domain, problem, tight).cached
