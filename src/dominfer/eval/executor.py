"""Run independent jobs in parallel: a local process pool by default, or Ray for a cluster.

Every evaluation case is independent of the others, so they are mapped over workers and their
results come back as they finish. Ray is an optional extra (``pip install 'dominfer[ray]'``);
``ray_address`` joins a running cluster (``ray.init(address=…)``), none starts a local one.
"""

from __future__ import annotations

import multiprocessing
import os
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from typing import Any, TypeVar

from dominfer.errors import MissingExtraError

T = TypeVar("T")
R = TypeVar("R")
EXECUTORS = ("process", "ray")


def parallel_map(
    fn: Callable[[T], R],
    items: Sequence[T],
    *,
    executor: str = "process",
    workers: int = 2,
    ray_address: str | None = None,
) -> Iterator[R]:
    """``fn(item)`` for every item, yielded in the order they finish. ``fn`` and the items must
    pickle (a module-level function and frozen dataclasses). One worker runs in this process."""
    if not items:
        return
    if executor == "ray":
        yield from _ray_map(fn, items, workers, ray_address)
    elif workers <= 1:
        for item in items:
            yield fn(item)
    else:
        # spawn: a forked child would inherit PyBullet and planner state it must not share
        context = multiprocessing.get_context("spawn")
        with ProcessPoolExecutor(workers, mp_context=context, initializer=_quiet) as pool:
            pending: set[Future[R]] = {pool.submit(fn, item) for item in items}
            try:
                while pending:
                    done, pending = wait(pending, return_when=FIRST_COMPLETED)
                    for future in done:
                        yield future.result()
            finally:
                for future in pending:
                    future.cancel()


def _quiet() -> None:
    """A worker's standard output goes nowhere: results come back pickled, and PyBullet prints
    its build banner from C on import and exit, which would litter the caller's output."""
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, 1)
    os.close(devnull)


def _ray_map(
    fn: Callable[[T], R], items: Sequence[T], workers: int, address: str | None
) -> Iterator[R]:
    try:
        import ray
    except ImportError:
        raise MissingExtraError("ray", "ray") from None
    if not ray.is_initialized():
        if address:
            ray.init(address=address, ignore_reinit_error=True, log_to_driver=False)
        else:
            ray.init(
                num_cpus=max(workers, 1),
                ignore_reinit_error=True,
                include_dashboard=False,
                log_to_driver=False,
            )
    remote: Any = ray.remote(fn)
    pending = [remote.remote(item) for item in items]
    while pending:
        done, pending = ray.wait(pending, num_returns=1)
        for ref in done:
            yield ray.get(ref)
