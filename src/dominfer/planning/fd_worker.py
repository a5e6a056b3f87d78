"""A warm Fast Downward worker: one child process that imports the translator once and then, per
request, translates a problem in-process and runs the ``downward`` search binary on the result.

Starting the driver for every call costs two fresh processes, one of them a Python interpreter that
imports the translator; the worker pays for the interpreter once. The parent side is
:class:`WorkerPool`, which hands each calling thread a worker of its own. The child side is this
same file run as a script (``python -I fd_worker.py DOWNWARD_DIR``): it imports only the standard
library and Fast Downward, never dominfer, so it starts fast and shares no state with the caller.

Protocol: one JSON object per line. The child first writes ``{"ready": true}`` (or ``false`` with
the error); then for each request (the files of one call, the search arguments and a memory limit)
it writes one reply with the exit code the driver would have given, the components' output, and
whether the worker should be retired. The translator keeps module-level state between runs; every
piece of it (its parsed options, two statistics counters and the set of warnings printed) is reset
before each run, so a run in a warm worker writes the same SAS file as a fresh translator.
"""

from __future__ import annotations

import contextlib
import errno
import importlib
import io
import json
import os
import selectors
import signal
import subprocess
import sys
import threading
import time
import traceback
from collections.abc import Iterator
from pathlib import Path
from typing import Any

# Fast Downward's exit codes that the worker produces itself (driver/returncodes.py).
_TRANSLATE_OUT_OF_MEMORY = 20
_SEARCH_OUT_OF_MEMORY = 22
_TRANSLATE_CRITICAL_ERROR = 30
_TRANSLATE_INPUT_ERROR = 31
_DRIVER_CRITICAL_ERROR = 35
_DRIVER_INPUT_ERROR = 36

# The driver's log lines that open each component's output; the adapter's error excerpt starts
# at the last one, as it does for the driver's own log.
TRANSLATOR_HEADER = "INFO     Running translator.\n"
SEARCH_HEADER = "INFO     Running search (release).\n"


# --- the parent side ---------------------------------------------------------------------------


class WorkerError(Exception):
    """The worker could not be started or stopped answering; the message says why."""


class WorkerTimeoutError(WorkerError):
    """No reply came within the time limit."""


class WorkerDiedError(WorkerError):
    """The worker exited; ``sent`` tells whether it had the request."""

    def __init__(self, message: str, *, sent: bool, exit_code: int | None) -> None:
        super().__init__(message)
        self.sent = sent
        self.exit_code = exit_code


class Worker:
    """One child process running :func:`_child_main`, in a process group of its own."""

    def __init__(self, python: str, downward_dir: Path, start_timeout_s: float) -> None:
        cmd = [python, "-I", str(Path(__file__).resolve()), str(downward_dir)]
        try:
            self._proc = subprocess.Popen(
                cmd,
                stdin=subprocess.PIPE,
                stdout=subprocess.PIPE,
                stderr=subprocess.DEVNULL,
                start_new_session=True,
            )
        except OSError as exc:
            raise WorkerError(f"{exc} (command: {python})") from exc
        self._buffer = b""
        self.healthy = True
        try:
            ready = self._reply(time.monotonic() + start_timeout_s)
        except BaseException as exc:
            self.kill()
            if isinstance(exc, WorkerTimeoutError):
                raise WorkerError(f"the worker did not start within {start_timeout_s:g} s") from exc
            raise
        if not ready.get("ready"):
            self.kill()
            raise WorkerError(f"the worker cannot load Fast Downward: {ready.get('error')}")

    @property
    def pid(self) -> int:
        """The worker's process id, which is also its process group's id."""
        return self._proc.pid

    def request(self, message: dict[str, Any], timeout_s: float) -> dict[str, Any]:
        """Send one request and wait, without polling, at most ``timeout_s`` for its reply.

        Raises :class:`WorkerTimeoutError` or :class:`WorkerDiedError`; both leave it unhealthy.
        """
        self.healthy = False  # until a whole reply is back
        stdin = self._proc.stdin
        if stdin is None:
            raise WorkerDiedError("the worker has no input pipe", sent=False, exit_code=None)
        try:
            stdin.write(json.dumps(message).encode() + b"\n")
            stdin.flush()
        except (BrokenPipeError, ValueError) as exc:
            raise WorkerDiedError(
                "the worker exited while idle", sent=False, exit_code=self._proc.poll()
            ) from exc
        reply = self._reply(time.monotonic() + timeout_s)
        self.healthy = not reply.get("retire", False)
        return reply

    def _reply(self, deadline: float) -> dict[str, Any]:
        stdout = self._proc.stdout
        if stdout is None:
            raise WorkerDiedError("the worker has no output pipe", sent=True, exit_code=None)
        fd = stdout.fileno()
        with selectors.DefaultSelector() as selector:
            selector.register(fd, selectors.EVENT_READ)
            while b"\n" not in self._buffer:
                remaining = deadline - time.monotonic()
                if remaining <= 0 or not self._wait_readable(selector, remaining):
                    raise WorkerTimeoutError("no reply within the time limit")
                chunk = os.read(fd, 1 << 16)
                if not chunk:
                    code = self._proc.wait()
                    raise WorkerDiedError(
                        f"the worker exited with code {code}", sent=True, exit_code=code
                    )
                self._buffer += chunk
        line, self._buffer = self._buffer.split(b"\n", 1)
        try:
            reply = json.loads(line)
        except ValueError:
            reply = None
        if not isinstance(reply, dict):
            raise WorkerDiedError(f"the worker sent {line[:80]!r}", sent=True, exit_code=None)
        return reply

    @staticmethod
    def _wait_readable(selector: selectors.BaseSelector, timeout_s: float) -> bool:
        """Block until the reply pipe has data (True) or ``timeout_s`` passes (False)."""
        return bool(selector.select(timeout_s))

    def close(self) -> None:
        """Let the worker exit by itself (end of input); kill it if it does not at once."""
        with contextlib.suppress(OSError, ValueError):
            if self._proc.stdin is not None:
                self._proc.stdin.close()
        with contextlib.suppress(subprocess.TimeoutExpired):
            self._proc.wait(timeout=1.0)
        self.kill()

    def kill(self) -> None:
        """Kill the worker's process group (a running search too) and wait until it is gone."""
        self.healthy = False
        stop_group(self._proc.pid)
        self._proc.wait()
        wait_group_gone(self._proc.pid)
        for pipe in (self._proc.stdin, self._proc.stdout):
            with contextlib.suppress(OSError):
                if pipe is not None:
                    pipe.close()


class WorkerPool:
    """Idle workers, each lent to one caller at a time; thread-safe.

    A worker is kept for the next call after a normal reply and killed after a timeout, a crash or
    an interrupt. Idle workers are keyed by interpreter and planner, exit at the end of the
    process (or when it dies: their input pipe closes), and are not inherited across ``fork``.
    """

    def __init__(self, max_idle: int, start_timeout_s: float) -> None:
        self._max_idle = max_idle
        self._start_timeout_s = start_timeout_s
        self._idle: list[tuple[tuple[str, Path], Worker]] = []
        self._lock = threading.Lock()

    @contextlib.contextmanager
    def worker(self, python: str, downward_dir: Path, *, fresh: bool = False) -> Iterator[Worker]:
        """A healthy worker for the duration of the block; it returns to the pool only if it
        stayed healthy and the block did not raise. ``fresh``: a new worker, used once."""
        key = (python, downward_dir)
        worker = (None if fresh else self._take(key)) or Worker(
            python, downward_dir, self._start_timeout_s
        )
        returned = False
        try:
            yield worker
            returned = worker.healthy and not fresh
        finally:
            if returned:
                self._give(key, worker)
            else:
                worker.kill()

    def close(self) -> None:
        """Stop every idle worker now."""
        with self._lock:
            idle, self._idle = self._idle, []
        for _, worker in idle:
            worker.close()

    def forget(self) -> None:
        """Drop the idle workers without stopping them: after ``fork`` they are the parent's."""
        self._idle = []
        self._lock = threading.Lock()

    def _take(self, key: tuple[str, Path]) -> Worker | None:
        with self._lock:
            for i, (k, worker) in enumerate(self._idle):
                if k == key:
                    del self._idle[i]
                    return worker
        return None

    def _give(self, key: tuple[str, Path], worker: Worker) -> None:
        with self._lock:
            if len(self._idle) < self._max_idle:
                self._idle.append((key, worker))
                return
        worker.close()


def stop_group(pgid: int) -> None:
    """Send SIGKILL to process group ``pgid``, if it still exists."""
    with contextlib.suppress(ProcessLookupError, PermissionError):  # the group is gone already
        os.killpg(pgid, signal.SIGKILL)


def wait_group_gone(pgid: int, timeout_s: float = 2.0) -> None:
    """Wait until no process of group ``pgid`` runs any more (zombies of others' children aside)."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if not group_members(pgid):
            return
        time.sleep(0.01)


def group_members(pgid: int) -> set[int] | None:
    """The processes of group ``pgid`` that still run (zombies do not), None without ``/proc``."""
    proc_root = Path("/proc")
    if not (proc_root / "self" / "stat").is_file():
        return None
    members = set()
    for stat in proc_root.glob("[0-9]*/stat"):
        try:
            # After "pid (command)": state, ppid, pgrp, ...
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except (OSError, IndexError):
            continue  # the process ended while we looked
        if len(fields) > 2 and fields[2] == str(pgid) and fields[0] not in ("Z", "X"):
            members.add(int(stat.parent.name))
    return members


# --- the child side ----------------------------------------------------------------------------


def _child_main(downward_dir: str) -> int:
    """Serve requests from stdin until it closes. Runs in the worker process."""
    # The protocol keeps the original pipes; fd 0, 1 and 2 go to /dev/null so that nothing the
    # translator or a library prints can corrupt a reply.
    requests = os.fdopen(os.dup(0), "rb")
    replies = os.fdopen(os.dup(1), "wb")
    devnull = os.open(os.devnull, os.O_RDWR)
    for fd in (0, 1, 2):
        os.dup2(devnull, fd)

    def send(message: dict[str, Any]) -> None:
        replies.write(json.dumps(message).encode() + b"\n")
        replies.flush()

    try:
        fd_dir = Path(downward_dir)
        search_binary = fd_dir / "builds" / "release" / "bin" / "downward"
        # Python >= 3.11 with -I does not put this file's folder on sys.path (whose
        # fast_downward.py would hide the translator's package); Fast Downward's come first.
        sys.path[:0] = [str(search_binary.parent), str(fd_dir)]
        translator = _Translator()
        # Fast Downward's driver package, from fd_dir: the search arguments of its aliases.
        aliases: dict[str, list[str]] = importlib.import_module("driver.aliases").ALIASES
    except Exception:
        send({"ready": False, "error": traceback.format_exc(limit=-3)})
        return 1
    send({"ready": True})
    for line in requests:
        try:
            reply = _serve(json.loads(line), translator, search_binary, aliases)
        except Exception:  # a fault of this worker, not an answer: say so, then stop
            error = f"the worker failed:\n{traceback.format_exc()}"
            reply = {"code": _DRIVER_CRITICAL_ERROR, "stdout": "", "stderr": error, "retire": True}
        send(reply)
        if reply["retire"]:
            return 0
    return 0


class _Translator:
    """Fast Downward's translator, imported once, run as its ``__main__`` would run it."""

    def __init__(self) -> None:
        self.main: Any = importlib.import_module("fast_downward.translate.main")
        self.options: Any = importlib.import_module("fast_downward.translate.options")
        self.warning: Any = importlib.import_module("fast_downward.translate.pddl_parser.warning")
        self.parse_error: type[Exception] = importlib.import_module(
            "fast_downward.translate.pddl_parser.parse_error"
        ).ParseError

    def run(self, args: list[str], memory_limit: int | None) -> tuple[int, str, str, bool]:
        """Exit code (as the driver reports it), stdout, stderr and whether to retire."""
        in_use = _address_space_in_use()
        if memory_limit is not None and in_use is not None and in_use > memory_limit:
            # The limit is on the translator's process, which is this one: already over it.
            mib = in_use // (1024 * 1024)
            message = f"Translator ran out of memory: its process already maps {mib} MiB\n"
            return _TRANSLATE_OUT_OF_MEMORY, message, "", False
        # Every piece of the translator's state that outlives a run, reset.
        self.options.set_options(args)
        self.main.simplified_effect_condition_counter = 0
        self.main.added_implied_precondition_counter = 0
        self.warning.printed_warnings.clear()
        out, err = io.StringIO(), io.StringIO()
        failure: BaseException | None = None
        try:
            with _address_space_limit(memory_limit):
                try:
                    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
                        self.main.main()
                except BaseException as exc:
                    failure = exc
        except ValueError as exc:  # the limit cannot be set
            return _DRIVER_INPUT_ERROR, "", f"Setting memory limit failed: {exc}\n", False
        if failure is None:
            return 0, out.getvalue(), err.getvalue(), False
        if isinstance(failure, MemoryError):
            out.write("\nTranslator ran out of memory, traceback:\n")
            out.write("".join(traceback.format_exception(failure)))
            return _TRANSLATE_OUT_OF_MEMORY, out.getvalue(), err.getvalue(), True
        if isinstance(failure, self.parse_error):
            print(failure, file=out)
            return _TRANSLATE_INPUT_ERROR, out.getvalue(), err.getvalue(), False
        if isinstance(failure, SystemExit) and failure.code in (0, None):
            return 0, out.getvalue(), err.getvalue(), False
        if isinstance(failure, SystemExit) and isinstance(failure.code, int):
            return failure.code, out.getvalue(), err.getvalue(), False
        if isinstance(failure, SystemExit):  # sys.exit("message"): Python prints it, exit code 1
            print(failure.code, file=err)
        else:
            err.write("".join(traceback.format_exception(failure)))
        # A translator process that exits with 1 is reported by the driver as a critical error.
        # After an unknown failure the translator's state is not trusted: a fresh worker follows.
        retire = not isinstance(failure, SystemExit | Exception)
        return _TRANSLATE_CRITICAL_ERROR, out.getvalue(), err.getvalue(), retire


def _address_space_in_use() -> int | None:
    """Bytes of address space this process maps now (None without ``/proc``)."""
    try:
        pages = int(Path("/proc/self/statm").read_text().split()[0])
    except (OSError, ValueError, IndexError):
        return None
    return pages * os.sysconf("SC_PAGE_SIZE")


@contextlib.contextmanager
def _address_space_limit(limit: int | None) -> Iterator[None]:
    """Lower this process's soft address-space limit for the block; restore it afterwards."""
    if limit is None:
        yield
        return
    import resource

    soft, hard = resource.getrlimit(resource.RLIMIT_AS)
    resource.setrlimit(resource.RLIMIT_AS, (limit, hard))
    try:
        yield
    finally:
        resource.setrlimit(resource.RLIMIT_AS, (soft, hard))


def _serve(
    request: dict[str, Any],
    translator: _Translator,
    search_binary: Path,
    aliases: dict[str, list[str]],
) -> dict[str, Any]:
    folder = Path(request["dir"])
    sas_file, plan_file = folder / "output.sas", folder / "sas_plan"
    memory_limit: int | None = request["memory_limit"]
    code, out, err, retire = translator.run(
        [request["domain"], request["problem"], "--sas-file", str(sas_file)], memory_limit
    )
    stdout, stderr = TRANSLATOR_HEADER + out, err

    def reply(code: int) -> dict[str, Any]:
        return {"code": code, "stdout": stdout, "stderr": stderr, "retire": retire}

    if code != 0:
        return reply(code)
    alias = request["alias"]
    search_args = list(aliases[alias]) if alias else list(request["search"])
    cmd = [str(search_binary), *search_args, "--internal-plan-file", str(plan_file)]
    log, errors = folder / "search.log", folder / "search.err"

    def limit_memory() -> None:  # in the search process, before exec; this process has 1 thread
        import resource

        if memory_limit is not None:
            resource.setrlimit(resource.RLIMIT_AS, (memory_limit, memory_limit))

    try:
        with sas_file.open("rb") as sas, log.open("wb") as log_out, errors.open("wb") as err_out:
            proc = subprocess.Popen(
                cmd,
                cwd=folder,
                stdin=sas,
                stdout=log_out,
                stderr=err_out,
                preexec_fn=limit_memory if memory_limit is not None else None,
            )
            code = proc.wait()  # blocking waitpid: no polling
    except OSError as exc:
        stderr += f"cannot start the search: {exc}\n"
        return reply(_SEARCH_OUT_OF_MEMORY if exc.errno == errno.ENOMEM else _DRIVER_CRITICAL_ERROR)
    stdout += SEARCH_HEADER + log.read_text(encoding="utf-8", errors="replace")
    stderr += errors.read_text(encoding="utf-8", errors="replace")
    # The driver passes a search killed by signal s on as sys.exit(-s), an exit status of 256 - s.
    return reply(code % 256)


if __name__ == "__main__":
    raise SystemExit(_child_main(sys.argv[1]))
