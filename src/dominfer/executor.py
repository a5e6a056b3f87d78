"""Where independent jobs run: in this process, a pool of local processes, or Ray.

The one executor of every parallel sweep (a dataset's episodes, an evaluation's preparations and
cases). A sweep maps a module-level function over picklable items (frozen dataclasses) and gets
the results back in the order the jobs finish; jobs finished together come in the order they
were given. At most ``workers`` jobs run at once.

- ``local`` with one worker runs the jobs one after another in this process;
- ``local`` with N > 1 workers runs them in a pool of N spawned processes (spawned, not forked:
  the driver may hold threads, a progress bar's among them, and PyBullet and planner state that
  a forked child must not share), whose standard output goes nowhere (PyBullet prints its build
  banner from C on import and exit; the results come back pickled);
- ``ray`` submits them as Ray tasks of one CPU each (the optional extra ``dominfer[ray]``).

One Ray rule: an :class:`Executor` opened on ``ray`` uses the Ray this process is already
connected to as it is; otherwise it joins the cluster at ``ray_address``
(``ray.init(address=...)``) or, without one, starts a local Ray of ``workers`` CPUs, and when it
closes it ends what it started: the local Ray is shut down, a joined cluster keeps running and
only this driver disconnects. :func:`parallel_map` opens one for a single sweep; a caller with
several sweeps (the evaluation's preparations, then its cases) opens one around them all.

When a job raises, or the caller stops reading the results, the jobs not yet started are
cancelled and the error goes to the caller.
"""

from __future__ import annotations

import multiprocessing
import os
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from dataclasses import dataclass
from types import TracebackType
from typing import Any, Literal, TypeVar

from dominfer.errors import ExecutorError, MissingExtraError

T = TypeVar("T")
R = TypeVar("R")
ExecutorKind = Literal["local", "ray"]
EXECUTORS: tuple[ExecutorKind, ...] = ("local", "ray")
# Names an executor had before there was one executor: the evaluation's process pool was
# ``process``. Accepted on the command line for one release (0.2), so scripts keep working.
ALIASES: dict[str, ExecutorKind] = {"process": "local"}


def executor_kind(text: str) -> ExecutorKind:
    """The executor named ``text`` (``local``, ``ray``, or an alias of one), else ExecutorError
    listing the choices."""
    name = ALIASES.get(text, text)
    if name not in EXECUTORS:
        raise ExecutorError(
            f"unknown executor {text!r}", hint=f"choose one of {', '.join(EXECUTORS)}"
        )
    return name


@dataclass(frozen=True)
class ExecutorConfig:
    """Where the jobs of a sweep run (never part of what they compute)."""

    # "local" (this process or a process pool) or "ray".
    kind: ExecutorKind = "local"
    # Jobs that run at once: processes of the local pool, Ray tasks in flight (and the CPUs of
    # a local Ray this executor starts).
    workers: int = 1
    # Address of a running Ray cluster to join (``ray.init(address=...)``); None starts a
    # local one.
    ray_address: str | None = None

    def __post_init__(self) -> None:
        if self.kind not in EXECUTORS:  # an alias is a command-line spelling, not a kind
            raise ExecutorError(
                f"unknown executor {self.kind!r}", hint=f"choose one of {', '.join(EXECUTORS)}"
            )
        if self.workers < 1:
            raise ExecutorError(f"workers must be >= 1, got {self.workers}")
        if self.ray_address is not None and self.kind != "ray":
            raise ExecutorError(
                f"a Ray address ({self.ray_address}) needs the ray executor",
                hint="use --executor ray, or leave out --ray-address",
            )


def import_ray() -> Any:
    """The ``ray`` module, or MissingExtraError naming the extra to install."""
    try:
        import ray
    except ImportError:
        raise MissingExtraError("ray", "ray") from None
    return ray


class Executor:
    """Runs sweeps on one :class:`ExecutorConfig`; a context manager that holds Ray (if any)
    from ``__enter__`` to ``__exit__`` (module docstring)."""

    def __init__(self, config: ExecutorConfig) -> None:
        self.config = config
        self._ray: Any = None
        self._started = False

    def __enter__(self) -> Executor:
        if self.config.kind == "ray":
            ray = import_ray()
            if not ray.is_initialized():
                quiet = {"log_to_driver": False, "configure_logging": False}
                if self.config.ray_address is None:
                    ray.init(num_cpus=self.config.workers, include_dashboard=False, **quiet)
                else:
                    ray.init(address=self.config.ray_address, **quiet)
                self._started = True
            self._ray = ray
        return self

    def __exit__(
        self,
        kind: type[BaseException] | None,
        error: BaseException | None,
        traceback: TracebackType | None,
    ) -> None:
        if self._started:
            self._ray.shutdown()
        self._ray, self._started = None, False

    def map(self, fn: Callable[[T], R], items: Sequence[T]) -> Iterator[R]:
        """``fn(item)`` for every item, yielded as the jobs finish. ``fn`` and the items must
        pickle for a pool or Ray (a module-level function or a ``functools.partial`` of one)."""
        if not items:
            return iter(())
        if self.config.kind == "ray":
            if self._ray is None:
                raise ExecutorError("the Ray executor is not open", hint="use it in a with block")
            return _ray_map(self._ray, fn, items, self.config.workers)
        if self.config.workers == 1:
            return (fn(item) for item in items)
        return _pool_map(fn, items, self.config.workers)


def parallel_map(fn: Callable[[T], R], items: Sequence[T], config: ExecutorConfig) -> Iterator[R]:
    """``fn(item)`` for every item on an executor opened for this sweep alone, yielded as the
    jobs finish (module docstring)."""
    with Executor(config) as executor:
        yield from executor.map(fn, items)


def _pool_map(fn: Callable[[T], R], items: Sequence[T], workers: int) -> Iterator[R]:
    context = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(
        min(workers, len(items)), mp_context=context, initializer=_quiet
    ) as pool:
        order: dict[Future[R], int] = {pool.submit(fn, item): i for i, item in enumerate(items)}
        pending = set(order)
        try:
            while pending:
                finished, pending = wait(pending, return_when=FIRST_COMPLETED)
                for future in sorted(finished, key=order.__getitem__):
                    yield future.result()
        except BaseException:  # a job's error, or the caller closed the generator
            for future in pending:
                future.cancel()
            raise


def _quiet() -> None:
    """A pool worker's standard output goes nowhere (module docstring)."""
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, 1)
    os.close(devnull)


def _call(fn: Callable[[T], R], item: T) -> R:
    """``fn(item)``: the one Ray task, so that ``fn`` may be any picklable callable (Ray's
    ``remote`` takes plain functions only, not a ``functools.partial``)."""
    return fn(item)


def _ray_map(ray: Any, fn: Callable[[T], R], items: Sequence[T], workers: int) -> Iterator[R]:
    task = ray.remote(num_cpus=1, max_retries=1)(_call)
    queue = list(enumerate(items))
    running: dict[Any, int] = {}
    try:
        while queue or running:
            while queue and len(running) < workers:
                index, item = queue.pop(0)
                running[task.remote(fn, item)] = index
            ready, _ = ray.wait(list(running), num_returns=1)
            for ref in sorted(ready, key=running.__getitem__):
                running.pop(ref)
                yield ray.get(ref)
    except BaseException:
        for ref in running:
            ray.cancel(ref)
        raise
