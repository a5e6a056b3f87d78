"""The one executor: its config, the local pool (quiet, completion order, cancel on error) and
the Ray rule (start a local Ray and shut it down; leave one that was already running)."""

from __future__ import annotations

import functools
import os
import sys
import time
from pathlib import Path

import pytest

from dominfer.errors import ExecutorError, MissingExtraError
from dominfer.executor import Executor, ExecutorConfig, executor_kind, import_ray, parallel_map


def slept(seconds: float) -> tuple[float, int]:
    time.sleep(seconds)
    return seconds, os.getpid()


def chatty(x: int) -> int:
    os.write(1, b"pybullet build time: now\n")  # as PyBullet's C code does on import
    return x * x


def touch_or_fail(folder: str, item: int) -> int:
    if item < 0:
        raise ValueError("job -1 failed")
    time.sleep(0.2)
    (Path(folder) / str(item)).touch()
    return item


def test_bad_configs_are_refused_and_an_old_name_is_parsed() -> None:
    with pytest.raises(ExecutorError, match=r"unknown executor 'spark'.*local, ray"):
        ExecutorConfig("spark")  # type: ignore[arg-type]
    with pytest.raises(ExecutorError, match="unknown executor 'process'"):
        ExecutorConfig("process")  # type: ignore[arg-type]  # the old name is the CLI's only
    with pytest.raises(ExecutorError, match="workers"):
        ExecutorConfig("local", 0)
    with pytest.raises(ExecutorError, match="needs the ray executor"):
        ExecutorConfig("local", 1, "auto")
    assert executor_kind("process") == executor_kind("local") == "local"
    assert executor_kind("ray") == "ray"
    with pytest.raises(ExecutorError, match="choose one of local, ray"):
        executor_kind("threads")


def test_one_worker_runs_the_jobs_here_in_order() -> None:
    done = list(parallel_map(slept, [0.02, 0.0, 0.01], ExecutorConfig()))
    assert done == [(0.02, os.getpid()), (0.0, os.getpid()), (0.01, os.getpid())]
    assert list(parallel_map(str, [], ExecutorConfig("local", 4))) == []


def test_a_pool_runs_elsewhere_quietly_and_yields_as_jobs_finish(
    capfd: pytest.CaptureFixture[str],
) -> None:
    pool = ExecutorConfig("local", 2)
    assert sorted(parallel_map(chatty, [1, 2, 3], pool)) == [1, 4, 9]
    assert "pybullet" not in capfd.readouterr().out  # the workers' standard output is dropped
    # the long job, given first, comes back last, from another worker
    (short, first), (long, second) = parallel_map(slept, [3.0, 0.0], pool)
    assert (short, long) == (0.0, 3.0)
    assert len({first, second, os.getpid()}) == 3


def test_an_error_reaches_the_caller_and_cancels_the_jobs_not_started(tmp_path: Path) -> None:
    items = [-1, *range(20)]
    with pytest.raises(ValueError, match="job -1 failed"):
        list(parallel_map(functools.partial(touch_or_fail, str(tmp_path)), items,
                          ExecutorConfig("local", 2)))  # fmt: skip
    assert len(list(tmp_path.iterdir())) < 10  # not all twenty ran after the failure
    with pytest.raises(ValueError, match="job -1 failed"):  # in this process: it stops there
        list(parallel_map(functools.partial(touch_or_fail, str(tmp_path / "x")), items,
                          ExecutorConfig()))  # fmt: skip


def test_ray_missing_names_the_extra(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "ray", None)
    with pytest.raises(MissingExtraError, match=r"dominfer\[ray\]"):
        import_ray()
    with pytest.raises(MissingExtraError), Executor(ExecutorConfig("ray")):
        pass


@pytest.mark.slow
def test_ray_starts_once_for_several_sweeps_and_leaves_a_running_ray_alone() -> None:
    ray = pytest.importorskip("ray")
    assert not ray.is_initialized()
    square = functools.partial(pow, exp=2)  # a partial: Ray's remote takes functions only
    with Executor(ExecutorConfig("ray", 2)) as executor:
        assert sorted(executor.map(square, [1, 2, 3])) == [1, 4, 9]
        assert ray.is_initialized()
        assert list(executor.map(square, [4])) == [16]  # the same Ray, not a second start
    assert not ray.is_initialized()  # the local Ray it started is shut down
    ray.init(num_cpus=1, include_dashboard=False, log_to_driver=False)
    try:
        assert list(parallel_map(square, [5], ExecutorConfig("ray", 1))) == [25]
        assert ray.is_initialized()  # a Ray this process already ran is left running
    finally:
        ray.shutdown()
