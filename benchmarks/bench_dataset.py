"""Dataset generation throughput: Ray with 2 workers against 1, side by side, and against the local
executor (one process, or a pool of spawned processes).

    .venv/bin/python benchmarks/bench_dataset.py [--tasks stacking sorting washing]
        [--per-task 4] [--objects 2 3] [--workers 1 2] [--executors local ray]

Each run generates the same dataset (demonstrations, ingest, labels by the TAMP check) into a
fresh temporary root and prints wall time and episodes per second; the speed-up column compares
with the same executor's first worker count. Ray's start (``ray.init`` of a local instance with
that many CPUs) is timed apart and left out of its runs, as a long-lived cluster would be; the
local pool's process start is inside its runs. Every run must give the same fingerprint.
The goal is ≥ 1.7× from 1 to 2 Ray workers on 2 free cores; a shared machine gives less.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from dominfer.datasets.build import GenerateConfig, generate
from dominfer.executor import ExecutorConfig, executor_kind, import_ray


def run(config: GenerateConfig, executor: ExecutorConfig) -> tuple[float, float, str]:
    """(wall s of generate, s of starting Ray or 0, fingerprint)."""
    startup = 0.0
    ray = None
    if executor.kind == "ray":
        ray = import_ray()
        began = time.perf_counter()
        ray.init(
            num_cpus=executor.workers,
            include_dashboard=False,
            log_to_driver=False,
            configure_logging=False,
        )
        startup = time.perf_counter() - began
    try:
        with tempfile.TemporaryDirectory() as root:
            began = time.perf_counter()
            result = generate(Path(root), "bench", config, executor=executor)
            wall = time.perf_counter() - began
    finally:
        if ray is not None:
            ray.shutdown()
    return wall, startup, result.manifest.fingerprint


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--tasks", nargs="+", default=["stacking", "sorting", "washing"])
    parser.add_argument("--per-task", type=int, default=4)
    parser.add_argument("--objects", type=int, nargs="+", default=[2, 3])
    parser.add_argument("--workers", type=int, nargs="+", default=[1, 2])
    parser.add_argument("--executors", nargs="+", default=["local", "ray"])
    args = parser.parse_args()
    config = GenerateConfig(tuple(args.tasks), args.per_task, tuple(args.objects))
    episodes = len(config.jobs())
    print(f"{episodes} episodes: {', '.join(args.tasks)} × {args.per_task}, objects {args.objects}")
    print(
        f"{'executor':8s} {'workers':>7s} {'wall s':>7s} {'ep/s':>6s} {'speed-up':>8s} "
        f"{'vs local':>8s} {'start s':>7s}  fingerprint"
    )
    rates: dict[tuple[str, int], float] = {}
    fingerprints = set()
    for kind in args.executors:
        for workers in args.workers:
            wall, startup, fingerprint = run(config, ExecutorConfig(executor_kind(kind), workers))
            rate = episodes / wall
            rates[kind, workers] = rate
            fingerprints.add(fingerprint)
            base = rates[kind, args.workers[0]]
            local = rates.get(("local", workers))
            vs_local = f"{rate / local:7.2f}×" if local and kind != "local" else f"{'':8s}"
            print(
                f"{kind:8s} {workers:7d} {wall:7.1f} {rate:6.2f} {rate / base:7.2f}× "
                f"{vs_local} {startup:7.1f}  {fingerprint[:12]}",
                flush=True,
            )
    print("same fingerprint in every run" if len(fingerprints) == 1 else "FINGERPRINTS DIFFER")


if __name__ == "__main__":
    main()
