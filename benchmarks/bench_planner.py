"""Fast Downward wall time against blocksworld size, and the fixed cost of one planner call,
for both runners of the adapter: the warm worker (the default) and Fast Downward's own driver.

    python benchmarks/bench_planner.py [--sizes 4 9 20 30] [--repeats 3] [--optimal]

Each size is a random blocksworld problem (the test suite's generator, seed 0). The per-call
overhead is the time of a trivial 1-step problem measured in the same run: for the driver,
starting Python, the driver, the translator and the search, and writing and reading the files;
for the worker, a request to a warm worker that translates in-process and starts only the search
binary (its first call, which starts the worker, is printed apart). The ratio driver/worker
compares across machines. The cache of identical calls is off, except in the last line.
"""

from __future__ import annotations

import argparse
import importlib.util
import statistics
import sys
import time
from dataclasses import replace
from pathlib import Path
from types import ModuleType

from dominfer.logic import Domain, Problem
from dominfer.planning import PlannerConfig, solve
from dominfer.planning.fast_downward import RUNNERS, stop_workers

ROOT = Path(__file__).resolve().parents[1]


def _load_generator() -> ModuleType:
    """The blocksworld generator of the test suite, loaded from its file."""
    path = ROOT / "tests" / "planning" / "blocksworld.py"
    spec = importlib.util.spec_from_file_location("bench_blocksworld", path)
    if spec is None or spec.loader is None:
        raise SystemExit(f"cannot load the blocksworld generator from {path}")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _time(
    domain: Domain, problem: Problem, config: PlannerConfig, repeats: int
) -> tuple[float, float, int]:
    """Median and minimum seconds of ``solve`` over ``repeats`` calls, and the plan length."""
    times = []
    length = -1
    for _ in range(repeats):
        start = time.perf_counter()
        result = solve(domain, problem, config)
        times.append(time.perf_counter() - start)
        if result.plan is None:
            raise SystemExit(f"{problem.name}: {result.status.value}: {result.message}")
        length = len(result.plan)
    return statistics.median(times), min(times), length


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark and print the table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[4, 9, 20, 30])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--optimal", action="store_true", help="A* with LM-cut, not lama-first")
    parser.add_argument("--timeout", type=float, default=300.0, help="seconds per call")
    args = parser.parse_args(argv)
    if args.repeats < 1 or any(n < 1 for n in args.sizes):
        parser.error("--repeats and --sizes must be positive")

    bw = _load_generator()
    domain = bw.blocksworld_domain()
    trivial = bw.trivial_problem()
    configs = {
        runner: PlannerConfig(
            optimal=args.optimal, timeout_s=args.timeout, runner=runner, cache=False
        )
        for runner in RUNNERS
    }
    stop_workers()
    start = time.perf_counter()
    solve(domain, trivial, configs["worker"])
    first = time.perf_counter() - start
    overhead = {name: _time(domain, trivial, cfg, args.repeats) for name, cfg in configs.items()}
    cached_cfg = replace(configs["worker"], cache=True)
    solve(domain, trivial, cached_cfg)
    cached, _, _ = _time(domain, trivial, cached_cfg, args.repeats)

    search = configs["worker"].search_name
    print(f"Fast Downward ({search}), median of {args.repeats} calls, {sys.platform}")
    print("per-call overhead (1-step problem):")
    for name, (median, fastest, _) in overhead.items():
        print(f"  {name:<7} {median:.3f} s (min {fastest:.3f} s)")
    ratio = overhead["driver"][0] / overhead["worker"][0]
    print(f"  ratio driver/worker: {ratio:.1f}x")
    print(f"  worker's first call (starts the worker): {first:.3f} s")
    print(f"  identical call answered from the cache: {cached * 1e6:.0f} µs")
    print()
    header = (
        f"{'blocks':>6}  {'plan':>5}  {'worker s':>9}  {'driver s':>9}  {'ratio':>6}"
        f"  {'worker overhead share':>21}"
    )
    print(header)
    print("-" * len(header))
    for n in args.sizes:
        problem = bw.blocksworld_problem(n, 0)
        worker, _, length = _time(domain, problem, configs["worker"], args.repeats)
        driver, _, driver_length = _time(domain, problem, configs["driver"], args.repeats)
        if driver_length != length:
            raise SystemExit(
                f"{problem.name}: the runners found plans of {length} and {driver_length}"
            )
        share = overhead["worker"][0] / worker
        print(
            f"{n:>6}  {length:>5}  {worker:>9.3f}  {driver:>9.3f}  {driver / worker:>5.1f}x"
            f"  {share:>20.0%}"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
