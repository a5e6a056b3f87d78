"""Fast Downward, the task planner, from the ``up-fast-downward`` wheel.

:func:`solve` answers one question: does this domain solve this problem, and with which plan. Each
call plans in a fresh temporary directory, so calls from many threads or processes never share a
file or a working directory, and a call that runs out of time leaves no process and no file
behind. Two runners give the same answers (the same SAS file, hence the same plans):

- ``"worker"`` (the default): a warm worker process of this adapter's own
  (:mod:`dominfer.planning.fd_worker`) translates in-process and runs the ``downward`` search
  binary; a thread gets a worker of its own, and a worker stays alive between calls.
- ``"driver"``: Fast Downward's ``fast-downward.py`` driver per call, which starts a fresh Python
  for the translator every time (about 0.2 s more per call); kept as the reference to compare with.

Identical calls (the same domain and problem text and settings) are answered from a cache of the
definite answers, solved and unsolvable, found earlier in the process.
"""

from __future__ import annotations

import ast
import atexit
import contextlib
import dataclasses
import enum
import hashlib
import importlib.util
import os
import re
import signal
import subprocess
import sys
import tempfile
import threading
import time
from collections import OrderedDict
from dataclasses import dataclass
from pathlib import Path

from dominfer.errors import DominferError, PDDLError, PlannerError
from dominfer.logic import Domain, Plan, Problem
from dominfer.logic.pddl_io import domain_to_pddl, problem_to_pddl
from dominfer.planning import fd_worker

PLANNER_PACKAGE = "up-fast-downward"
"""The distribution that ships the compiled planner."""

SATISFICING_ALIAS = "lama-first"
"""Fast Downward's alias for the first plan of LAMA: greedy, fast, not optimal."""

OPTIMAL_SEARCH = "astar(lmcut())"
"""A* with the admissible LM-cut heuristic: optimal for unit-cost STRIPS."""

# Seconds between SIGTERM and SIGKILL when the planner has to be stopped, and the longest wait for
# the killed processes to disappear.
_TERM_GRACE_S = 0.5
_KILL_WAIT_S = 2.0

# Lines of the planner's own output kept in an error message.
_EXCERPT_LINES = 12

RUNNERS = ("worker", "driver")
"""How :func:`solve` runs Fast Downward; see the module's docstring."""

# The longest wait for a new worker to import the translator (it takes ~0.1 s on an idle machine).
# Not part of a call's time limit: an answer must not depend on whether a warm worker was at hand.
_WORKER_START_S = 60.0
# Idle workers kept for later calls; each holds an interpreter with the translator (~30 MB).
_MAX_IDLE_WORKERS = min(8, os.cpu_count() or 2)
# Answers kept by the cache of identical calls.
_CACHE_SIZE = 4096
# Fast Downward's exit code for a failure of its driver: the worker's, when it garbles a reply.
_DRIVER_FAILED = 35

PlannerInput = Domain | Problem | str | Path


@dataclass(frozen=True)
class PlannerConfig:
    """How Fast Downward is run."""

    # False: the first plan of LAMA (``--alias lama-first``), fast but possibly long.
    # True: A* with LM-cut (``--search "astar(lmcut())"``), a shortest plan, much slower.
    optimal: bool = False
    # Wall-clock limit of one call, translator and search together, in seconds.
    timeout_s: float = 60.0
    # Address-space limit of the planner's processes in MiB (None: no limit); running out of it
    # is reported as PlanStatus.ERROR.
    memory_limit_mb: int | None = None
    # Folder in which each call makes its temporary directory (None: the system default).
    temp_dir: Path | None = None
    # "worker": a warm worker translates in-process and runs the search binary (fast).
    # "driver": Fast Downward's fast-downward.py driver per call (the reference; ~0.2 s slower).
    runner: str = "worker"
    # Answer a call identical to an earlier one in this process (same domain and problem text,
    # optimal and memory_limit_mb) from that call's result, when it was solved or unsolvable
    # within this call's timeout_s. The reused result says cached=True.
    cache: bool = True

    def __post_init__(self) -> None:
        if not isinstance(self.optimal, bool):
            raise PlannerError(f"optimal must be True or False, got {self.optimal!r}")
        if isinstance(self.timeout_s, bool) or not isinstance(self.timeout_s, int | float):
            raise PlannerError(f"timeout_s must be a number of seconds, got {self.timeout_s!r}")
        if not self.timeout_s > 0 or self.timeout_s == float("inf"):
            raise PlannerError(f"timeout_s must be positive and finite, got {self.timeout_s}")
        if self.memory_limit_mb is not None and (
            isinstance(self.memory_limit_mb, bool)
            or not isinstance(self.memory_limit_mb, int)
            or self.memory_limit_mb <= 0
        ):
            raise PlannerError(
                f"memory_limit_mb must be a positive whole number or None, "
                f"got {self.memory_limit_mb!r}"
            )
        if self.temp_dir is not None:
            object.__setattr__(self, "temp_dir", Path(self.temp_dir))
        if self.runner not in RUNNERS:
            known = ", ".join(RUNNERS)
            raise PlannerError(f"unknown runner {self.runner!r}; the runners are: {known}")
        if not isinstance(self.cache, bool):
            raise PlannerError(f"cache must be True or False, got {self.cache!r}")

    @property
    def search_name(self) -> str:
        """The planner configuration in words, e.g. ``lama-first``."""
        return OPTIMAL_SEARCH if self.optimal else SATISFICING_ALIAS


class PlanStatus(enum.Enum):
    """What the planner found out about a problem."""

    SOLVED = "solved"
    """A plan was found (``plan`` holds it)."""
    UNSOLVABLE = "unsolvable"
    """No plan exists. Proven for Fast Downward's exit codes 10 (translator) and 11 (search).
    Exit codes 12 and 13 (an incomplete search, or a bounded one, ran out of states) are reported
    here too, with a message that says the proof is missing: neither configuration used here is
    incomplete outside pathological cases, and callers treat "no plan" alike."""
    TIMEOUT = "timeout"
    """The wall-clock limit (or a time limit set outside dominfer) ran out before an answer."""
    ERROR = "error"
    """The planner rejected the input, crashed or ran out of memory; ``message`` says which."""


@dataclass(frozen=True)
class PlannerResult:
    """The answer of one planner call."""

    # What was found out.
    status: PlanStatus
    # The plan when status is SOLVED, else None.
    plan: Plan | None
    # Wall-clock seconds of the planner, from the request to the answer (for a cached result:
    # those of the call that found it).
    wall_time_s: float
    # Fast Downward's exit code, as its driver reports it (None when stopped at the time limit).
    exit_code: int | None
    # One line of what happened; for ERROR, followed by the planner's own error output.
    message: str = ""
    # States the search expanded, as its log reports them (None when the log says nothing).
    expanded_states: int | None = None
    # States the search generated (None when the log says nothing).
    generated_states: int | None = None
    # Cost of the plan found, as the search reports it (None without a plan).
    plan_cost: int | None = None
    # The planner configuration that ran, e.g. "lama-first".
    search: str = ""
    # True when the answer was reused from an identical earlier call (see PlannerConfig.cache).
    cached: bool = False

    def __post_init__(self) -> None:
        if self.status is PlanStatus.SOLVED and self.plan is None:
            raise PlannerError("a solved result needs a plan")
        if self.status is not PlanStatus.SOLVED and self.plan is not None:
            raise PlannerError(f"a {self.status.value} result has no plan")

    @property
    def solved(self) -> bool:
        """True when a plan was found."""
        return self.status is PlanStatus.SOLVED

    def summary(self) -> str:
        """One line: status, plan length and time, e.g. ``solved: 12 steps in 0.21 s``."""
        if self.plan is not None:
            steps = _steps(len(self.plan))
            return f"solved: {steps} in {self.wall_time_s:.2f} s ({self.search})"
        return f"{self.status.value} after {self.wall_time_s:.2f} s ({self.search})"


def _steps(n: int) -> str:
    return "1 step" if n == 1 else f"{n} steps"


def locate_fast_downward() -> Path:
    """The path of ``fast-downward.py`` in the installed ``up-fast-downward`` wheel.

    Found without importing ``up_fast_downward``, whose ``__init__`` needs unified-planning.
    Raises :class:`PlannerError` naming the package to install when the planner is missing.
    """
    hint = f"install it with: pip install {PLANNER_PACKAGE}"
    spec = importlib.util.find_spec("up_fast_downward")
    if spec is None or not spec.submodule_search_locations:
        raise PlannerError(f"Fast Downward is not installed (package {PLANNER_PACKAGE})", hint)
    root = Path(next(iter(spec.submodule_search_locations))) / "downward"
    driver = root / "fast-downward.py"
    search = root / "builds" / "release" / "bin" / "downward"
    for needed in (driver, search):
        if not needed.is_file():
            raise PlannerError(
                f"Fast Downward is incomplete: {needed} is missing", f"re{hint} --force-reinstall"
            )
    return driver


def solve(
    domain: Domain | str | Path,
    problem: Problem | str | Path,
    config: PlannerConfig | None = None,
) -> PlannerResult:
    """Run Fast Downward on ``problem`` in ``domain``.

    Each of ``domain`` and ``problem`` is a :class:`Domain` / :class:`Problem`, PDDL text (a
    ``str``) or a :class:`~pathlib.Path` to a PDDL file. Every answer about the problem, including
    input that Fast Downward rejects, is a :class:`PlannerResult`; :class:`PlannerError` is raised
    only when the planner is missing or cannot be started, and :class:`PDDLError` when an input
    cannot be read or written as PDDL at all. Safe to call from many threads at once.
    """
    cfg = config if config is not None else PlannerConfig()
    driver = locate_fast_downward()
    domain_text = _pddl_text(domain, "domain")
    problem_text = _pddl_text(problem, "problem")
    key = _ANSWERS.key(domain_text, problem_text, cfg)
    if cfg.cache:
        known = _ANSWERS.get(key, cfg.timeout_s)
        if known is not None:
            return known
    with tempfile.TemporaryDirectory(prefix="dominfer-fd-", dir=cfg.temp_dir) as tmp_name:
        tmp = Path(tmp_name)
        domain_file, problem_file = tmp / "domain.pddl", tmp / "problem.pddl"
        domain_file.write_text(domain_text, encoding="utf-8")
        problem_file.write_text(problem_text, encoding="utf-8")
        plan_file = tmp / "sas_plan"
        run = _run_worker if cfg.runner == "worker" else _run_driver
        exit_code, wall, stdout, stderr = run(driver, tmp, domain_file, problem_file, cfg)
        plan_text = (
            plan_file.read_text(encoding="utf-8", errors="replace") if plan_file.is_file() else None
        )
    # The temporary files are gone when the caller reads a message: name what they came from.
    names = {
        str(domain_file): _label(domain, "domain"),
        str(problem_file): _label(problem, "problem"),
        tmp_name: "<tmp>",
    }
    for path, label in names.items():
        stdout, stderr = stdout.replace(path, label), stderr.replace(path, label)
    result = _result(cfg, exit_code, wall, stdout, stderr, plan_text)
    _ANSWERS.put(key, result)
    return result


class _AnswerCache:
    """The definite answers (solved, unsolvable) of earlier calls, by input text and settings.

    Bounded, least recently used first out, thread-safe. An answer found in ``t`` seconds is
    reused only by a call whose time limit is at least ``t``: a call with less time might not
    have found it.
    """

    def __init__(self, size: int) -> None:
        self._size = size
        self._answers: OrderedDict[tuple[str, bool, int | None], PlannerResult] = OrderedDict()
        self._lock = threading.Lock()

    @staticmethod
    def key(domain: str, problem: str, cfg: PlannerConfig) -> tuple[str, bool, int | None]:
        texts = hashlib.sha256(domain.encode() + b"\0" + problem.encode()).hexdigest()
        return texts, cfg.optimal, cfg.memory_limit_mb

    def get(self, key: tuple[str, bool, int | None], timeout_s: float) -> PlannerResult | None:
        with self._lock:
            result = self._answers.get(key)
            if result is None or result.wall_time_s > timeout_s:
                return None
            self._answers.move_to_end(key)
        return dataclasses.replace(result, cached=True)

    def put(self, key: tuple[str, bool, int | None], result: PlannerResult) -> None:
        if result.status not in (PlanStatus.SOLVED, PlanStatus.UNSOLVABLE):
            return  # a timeout or an error may not happen again
        with self._lock:
            self._answers[key] = result
            self._answers.move_to_end(key)
            while len(self._answers) > self._size:
                self._answers.popitem(last=False)

    def clear(self) -> None:
        with self._lock:
            self._answers.clear()


_ANSWERS = _AnswerCache(_CACHE_SIZE)


def clear_cache() -> None:
    """Forget the answers of earlier calls (see :attr:`PlannerConfig.cache`)."""
    _ANSWERS.clear()


# --- inputs ------------------------------------------------------------------------------------


def _pddl_text(value: PlannerInput, kind: str) -> str:
    if isinstance(value, Domain):
        return domain_to_pddl(value)
    if isinstance(value, Problem):
        return problem_to_pddl(value)
    if isinstance(value, Path):
        try:
            return value.read_text(encoding="utf-8")
        except OSError as exc:
            raise PDDLError(f"cannot read {kind} file: {exc.strerror}", value) from exc
        except UnicodeDecodeError as exc:
            raise PDDLError(f"{kind} file is not UTF-8 text: {exc.reason}", value) from exc
    if isinstance(value, str):
        if "(" not in value:  # malformed PDDL is Fast Downward's to judge; a file name is not
            raise PDDLError(
                f"the {kind} text {value[:60]!r} is not PDDL; to read a file, pass a pathlib.Path",
                f"<{kind} text>",
            )
        return value
    raise TypeError(
        f"cannot plan with a {kind} of type {type(value).__name__}; "
        f"pass a {kind.capitalize()}, PDDL text or a pathlib.Path"
    )


def _label(value: PlannerInput, kind: str) -> str:
    if isinstance(value, Path):
        return str(value)
    if isinstance(value, Domain | Problem):
        return f"<{kind} {value.name}>"
    return f"<{kind} text>"


# --- the worker runner ------------------------------------------------------------------------

_WORKERS = fd_worker.WorkerPool(_MAX_IDLE_WORKERS, _WORKER_START_S)
atexit.register(_WORKERS.close)
os.register_at_fork(after_in_child=_WORKERS.forget)


def stop_workers() -> None:
    """Stop the idle warm workers now (they also stop when this process ends)."""
    _WORKERS.close()


def _run_worker(
    driver: Path, tmp: Path, domain_file: Path, problem_file: Path, cfg: PlannerConfig
) -> tuple[int | None, float, str, str]:
    """Translate and search in a warm worker: exit code (None at the time limit), seconds, logs."""
    request = {
        "dir": str(tmp),
        "domain": str(domain_file),
        "problem": str(problem_file),
        "alias": None if cfg.optimal else SATISFICING_ALIAS,
        "search": ["--search", OPTIMAL_SEARCH] if cfg.optimal else [],
        "memory_limit": None if cfg.memory_limit_mb is None else cfg.memory_limit_mb * 1024 * 1024,
    }
    python = sys.executable
    # A memory limit is on the translator's process: a warm worker's heap would count the
    # problems it translated before, so a limited call gets a worker of its own.
    fresh = cfg.memory_limit_mb is not None
    for attempt in range(2):  # an idle worker may have died since its last call: one more try
        try:
            with _WORKERS.worker(python, driver.parent, fresh=fresh) as worker:
                start = time.perf_counter()
                try:
                    reply = worker.request(request, cfg.timeout_s)
                except fd_worker.WorkerTimeoutError:
                    return None, time.perf_counter() - start, "", ""
                except fd_worker.WorkerDiedError as exc:
                    if not exc.sent and attempt == 0:
                        continue
                    # Died (by a signal: the exit code says which), or spoke nonsense.
                    code = exc.exit_code if exc.exit_code is not None else _DRIVER_FAILED
                    return code, time.perf_counter() - start, "", f"{exc}\n"
                wall = time.perf_counter() - start
        except fd_worker.WorkerError as exc:
            raise PlannerError(f"cannot start Fast Downward: {exc}", f"command: {python}") from exc
        return int(reply["code"]), wall, str(reply["stdout"]), str(reply["stderr"])
    raise PlannerError("cannot start Fast Downward: its worker exited twice before a request")


# --- the driver runner ------------------------------------------------------------------------


def _run_driver(
    driver: Path, tmp: Path, domain_file: Path, problem_file: Path, cfg: PlannerConfig
) -> tuple[int | None, float, str, str]:
    """Run ``fast-downward.py`` once: exit code (None at the time limit), seconds, logs."""
    cmd = [sys.executable, str(driver), "--plan-file", str(tmp / "sas_plan")]
    cmd += ["--sas-file", str(tmp / "output.sas")]
    if cfg.memory_limit_mb is not None:
        cmd += ["--overall-memory-limit", f"{cfg.memory_limit_mb}M"]
    if not cfg.optimal:
        cmd += ["--alias", SATISFICING_ALIAS]
    cmd += [str(domain_file), str(problem_file)]
    if cfg.optimal:
        cmd += ["--search", OPTIMAL_SEARCH]
    stdout_file, stderr_file = tmp / "stdout.txt", tmp / "stderr.txt"
    exit_code, wall = _run(cmd, tmp, stdout_file, stderr_file, cfg.timeout_s)
    stdout = stdout_file.read_text(encoding="utf-8", errors="replace")
    stderr = stderr_file.read_text(encoding="utf-8", errors="replace")
    return exit_code, wall, stdout, stderr


def _run(
    cmd: list[str], cwd: Path, stdout_file: Path, stderr_file: Path, timeout_s: float
) -> tuple[int | None, float]:
    """Run ``cmd`` in its own session; returns its exit code (None at the time limit) and time."""
    with stdout_file.open("wb") as out, stderr_file.open("wb") as err:
        start = time.perf_counter()
        try:
            proc = subprocess.Popen(
                cmd,
                cwd=cwd,
                stdin=subprocess.DEVNULL,
                stdout=out,
                stderr=err,
                start_new_session=True,
            )
        except OSError as exc:
            raise PlannerError(f"cannot start Fast Downward: {exc}", f"command: {cmd[0]}") from exc
        try:
            code: int | None = proc.wait(timeout=timeout_s)
        except subprocess.TimeoutExpired:
            code = None
        finally:
            # Also on KeyboardInterrupt and every other exception: nothing may outlive the call.
            _stop_group(proc)
        return code, time.perf_counter() - start


def _stop_group(proc: subprocess.Popen[bytes]) -> None:
    """Stop the process group that ``proc`` leads, reap ``proc`` and wait for the group to go.

    The translator or search is terminated first, so that the driver reaps it and exits by itself
    and no planner process is orphaned; what is left after the grace period is killed.
    """
    pgid = proc.pid  # start_new_session makes the child the leader of a group of its own pid
    deadline = time.monotonic() + _TERM_GRACE_S
    while proc.poll() is None and time.monotonic() < deadline:
        members = fd_worker.group_members(pgid)
        if members is None:  # no /proc to look into: terminate the whole group at once
            with contextlib.suppress(ProcessLookupError, PermissionError):
                os.killpg(pgid, signal.SIGTERM)
        else:
            for pid in members - {pgid} or {pgid}:
                with contextlib.suppress(ProcessLookupError, PermissionError):
                    os.kill(pid, signal.SIGTERM)
        with contextlib.suppress(subprocess.TimeoutExpired):
            proc.wait(timeout=0.02)
    # Whatever is left, the driver included, and anything started while we terminated.
    fd_worker.stop_group(pgid)
    proc.wait()
    fd_worker.wait_group_gone(pgid, _KILL_WAIT_S)


# --- the answer --------------------------------------------------------------------------------

_SOLVED_CODES = {0, 1, 2, 3}  # 1-3: a plan was found, then a portfolio ran out of memory/time
_PROVEN_UNSOLVABLE = {10: "the translator", 11: "the search"}
_UNPROVEN_UNSOLVABLE = {
    12: "the search is incomplete and found no plan; unsolvability is not proven",
    13: "no plan exists within the search's cost bound; unsolvability is not proven",
}
_TIMEOUT_CODES = {21: "the translator", 23: "the search"}
_MEMORY_CODES = {20: "the translator", 22: "the search", 24: "the search"}  # 24: and time
_ERROR_CODES = {
    30: "Fast Downward's translator crashed",
    31: "Fast Downward's translator rejected the input",
    32: "Fast Downward's search crashed",
    33: "Fast Downward's search rejected its input",
    34: "Fast Downward's search does not support this task",
    35: "Fast Downward's driver failed",
    36: "Fast Downward's driver rejected its arguments",
    37: "Fast Downward's driver does not support this platform",
}

_TIMESTAMP = re.compile(r"^\[t=[^\]]*\]\s?")
_STAT = {
    "expanded": re.compile(r"^Expanded (\d+) state\(s\)\.$"),
    "generated": re.compile(r"^Generated (\d+) state\(s\)\.$"),
    "cost": re.compile(r"^Plan cost: (\d+)$"),
}
_NOISE = re.compile(
    r"^(INFO |(translate|search) exit code:|Driver aborting after|Remove intermediate file)"
)


def _result(
    cfg: PlannerConfig,
    code: int | None,
    wall: float,
    stdout: str,
    stderr: str,
    plan_text: str | None,
) -> PlannerResult:
    lines = [_TIMESTAMP.sub("", line) for line in stdout.splitlines()]
    stats = {key: _last_int(pattern, lines) for key, pattern in _STAT.items()}

    def result(status: PlanStatus, message: str, plan: Plan | None = None) -> PlannerResult:
        return PlannerResult(
            status,
            plan,
            wall,
            code,
            message,
            expanded_states=stats["expanded"],
            generated_states=stats["generated"],
            plan_cost=stats["cost"] if plan is not None else None,
            search=cfg.search_name,
        )

    if code is None:
        return result(PlanStatus.TIMEOUT, f"no answer within the {cfg.timeout_s:g} s time limit")
    if code in _SOLVED_CODES and plan_text is not None:
        try:
            plan = Plan.from_text(plan_text, source="sas_plan")
        except DominferError as exc:
            return result(PlanStatus.ERROR, f"cannot read the plan Fast Downward wrote: {exc}")
        return result(PlanStatus.SOLVED, f"found a plan of {_steps(len(plan))}", plan)
    if code in _SOLVED_CODES:
        return result(
            PlanStatus.ERROR,
            f"Fast Downward exited with code {code} but wrote no plan:\n" + _excerpt(lines, stderr),
        )
    if code in _PROVEN_UNSOLVABLE:
        return result(
            PlanStatus.UNSOLVABLE, f"{_PROVEN_UNSOLVABLE[code]} proved that no plan exists"
        )
    if code in _UNPROVEN_UNSOLVABLE:
        return result(PlanStatus.UNSOLVABLE, _UNPROVEN_UNSOLVABLE[code])
    limit = f"the {cfg.memory_limit_mb} MiB limit" if cfg.memory_limit_mb is not None else "memory"
    if code in _MEMORY_CODES:
        return result(
            PlanStatus.ERROR,
            f"{_MEMORY_CODES[code]} ran out of {limit} (exit code {code})",
        )
    if code in _TIMEOUT_CODES:
        return result(
            PlanStatus.TIMEOUT,
            f"{_TIMEOUT_CODES[code]} hit a time limit set outside dominfer (exit code {code})",
        )
    excerpt = _excerpt(lines, stderr)
    if code == 30 and excerpt.startswith("MemoryError"):  # Python ran out before it could say so
        return result(PlanStatus.ERROR, f"the translator ran out of {limit} (exit code {code})")
    what = _ERROR_CODES.get(code) or _unexpected(code)
    return result(PlanStatus.ERROR, f"{what} (exit code {code}):\n{excerpt}")


def _last_int(pattern: re.Pattern[str], lines: list[str]) -> int | None:
    for line in reversed(lines):
        match = pattern.match(line)
        if match:
            return int(match.group(1))
    return None


def _unexpected(code: int) -> str:
    if code < 0:
        return f"Fast Downward was killed by signal {-code}"
    if code > 128:  # the driver passes a component's death by signal on as sys.exit(-signal)
        return f"a Fast Downward component was killed by signal {256 - code}"
    return "Fast Downward failed"


def _excerpt(lines: list[str], stderr: str) -> str:
    """The planner's own words about an error: its error output, else the end of its log.

    A Python traceback is given with its last line, the exception, first.
    """
    err = [line for raw in stderr.splitlines() for line in _unrepr(raw).splitlines()]
    err = [line.rstrip() for line in err if line.strip()]
    if err and any(line.startswith("Traceback") for line in err):
        return "\n".join([err[-1], "traceback, innermost calls:", *err[-8:-1]])
    if err:
        return "\n".join(err[-_EXCERPT_LINES:])
    # The log of the last component that ran, without the driver's own chatter.
    start = max(
        (i for i, line in enumerate(lines) if line.startswith("INFO     Running")), default=0
    )
    tail = [line.rstrip() for line in lines[start:] if line.strip() and not _NOISE.match(line)]
    return "\n".join(tail[-_EXCERPT_LINES:]) or "(the planner printed nothing)"


def _unrepr(line: str) -> str:
    """The driver prints the translator's error output as a bytes literal: decode it."""
    stripped = line.strip()
    if len(stripped) > 3 and stripped[0] == "b" and stripped[1] in "'\"":
        try:
            value = ast.literal_eval(stripped)
        except (ValueError, SyntaxError):
            return line
        if isinstance(value, bytes):
            return value.decode("utf-8", errors="replace")
    return line
