"""Where episode jobs run: in this process, a local process pool, or a Ray cluster.

Every executor runs :func:`~dominfer.datasets.episodes.run_job` for each job and calls
``on_done(job, status)`` in the driver as each finishes, in completion order. Jobs write their
own results into the work folder, so the executor only schedules. At most ``workers`` jobs run
at once.

- ``local`` with one worker runs the jobs one after another in this process;
- ``local`` with N > 1 workers runs them in a pool of N spawned processes (spawned, not forked:
  the driver may hold threads, a progress bar's among them);
- ``ray`` submits them as Ray tasks of one CPU each: to the cluster at ``address``
  (``ray.init(address=...)``), or to a local Ray instance of ``workers`` CPUs that is started
  and shut down around the run. Ray is the optional extra ``dominfer[ray]``.
"""

from __future__ import annotations

import multiprocessing
from collections.abc import Callable, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from dataclasses import dataclass
from typing import Any, Literal

from dominfer.datasets.episodes import EpisodeConfig, EpisodeJob, run_job
from dominfer.errors import DatasetError, MissingExtraError

ExecutorKind = Literal["local", "ray"]
OnDone = Callable[[EpisodeJob, str], None]


@dataclass(frozen=True)
class ExecutorConfig:
    """Where the jobs of a build run (never part of what a version holds)."""

    kind: ExecutorKind = "local"
    # Jobs that run at once (processes of the local pool, CPUs of a local Ray instance).
    workers: int = 1
    # Address of a running Ray cluster (``ray.init(address=...)``); None starts a local one.
    ray_address: str | None = None

    def __post_init__(self) -> None:
        if self.kind not in ("local", "ray"):
            raise DatasetError(f"unknown executor {self.kind!r}", hint="use local or ray")
        if self.workers < 1:
            raise DatasetError(f"workers must be >= 1, got {self.workers}")
        if self.ray_address is not None and self.kind != "ray":
            raise DatasetError("a Ray address needs --executor ray")


def run_jobs(
    jobs: Sequence[EpisodeJob],
    config: EpisodeConfig,
    work: str,
    executor: ExecutorConfig,
    on_done: OnDone | None = None,
) -> None:
    """Run every job (see the module docstring)."""
    done = on_done or (lambda job, status: None)
    if not jobs:
        return
    if executor.kind == "ray":
        _run_ray(jobs, config, work, executor, done)
    elif executor.workers == 1:
        for job in jobs:
            done(job, run_job(job, config, work))
    else:
        _run_pool(jobs, config, work, executor.workers, done)


def _run_pool(
    jobs: Sequence[EpisodeJob], config: EpisodeConfig, work: str, workers: int, done: OnDone
) -> None:
    context = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(max_workers=min(workers, len(jobs)), mp_context=context) as pool:
        futures: dict[Future[str], EpisodeJob] = {
            pool.submit(run_job, job, config, work): job for job in jobs
        }
        pending = set(futures)
        try:
            while pending:
                finished, pending = wait(pending, return_when=FIRST_COMPLETED)
                for future in sorted(finished, key=lambda f: futures[f].index):
                    done(futures[future], future.result())
        except BaseException:
            for future in pending:
                future.cancel()
            raise


def import_ray() -> Any:
    """The ``ray`` module, or MissingExtraError naming the extra to install."""
    try:
        import ray
    except ImportError:
        raise MissingExtraError("ray", "ray") from None
    return ray


def _run_ray(
    jobs: Sequence[EpisodeJob],
    config: EpisodeConfig,
    work: str,
    executor: ExecutorConfig,
    done: OnDone,
) -> None:
    ray = import_ray()
    started = not ray.is_initialized()
    if started:
        if executor.ray_address is None:
            ray.init(
                num_cpus=executor.workers,
                include_dashboard=False,
                log_to_driver=False,
                configure_logging=False,
            )
        else:
            ray.init(address=executor.ray_address, log_to_driver=False, configure_logging=False)
    try:
        task = ray.remote(num_cpus=1, max_retries=1)(run_job)
        queue = list(jobs)
        running: dict[Any, EpisodeJob] = {}
        while queue or running:
            while queue and len(running) < executor.workers:
                job = queue.pop(0)
                running[task.remote(job, config, work)] = job
            ready, _ = ray.wait(list(running), num_returns=1)
            for ref in ready:
                job = running.pop(ref)
                done(job, ray.get(ref))
    finally:
        if started:
            ray.shutdown()
