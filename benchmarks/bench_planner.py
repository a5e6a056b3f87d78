"""Fast Downward wall time against blocksworld size, and the fixed cost of one planner call.

    python benchmarks/bench_planner.py [--sizes 4 9 20 30] [--repeats 3] [--optimal]

Each size is a random blocksworld problem (the test suite's generator, seed 0). The per-call
overhead is the time of a trivial 1-step problem measured in the same run: starting Python, the
driver, the translator and the search, and writing and reading the files. The last column is that
overhead as a fraction of each size's time, so the numbers compare across machines as ratios.
"""

from __future__ import annotations

import argparse
import importlib.util
import statistics
import sys
import time
from pathlib import Path
from types import ModuleType

from dominfer.logic import Domain, Problem
from dominfer.planning import PlannerConfig, solve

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
    config = PlannerConfig(optimal=args.optimal, timeout_s=args.timeout)
    overhead, overhead_min, _ = _time(domain, bw.trivial_problem(), config, args.repeats)

    print(f"Fast Downward ({config.search_name}), median of {args.repeats} calls, {sys.platform}")
    print(f"per-call overhead (1-step problem): {overhead:.3f} s (min {overhead_min:.3f} s)")
    print()
    header = f"{'blocks':>6}  {'plan':>5}  {'median s':>9}  {'min s':>7}  {'overhead share':>14}"
    print(header)
    print("-" * len(header))
    for n in args.sizes:
        median, fastest, length = _time(domain, bw.blocksworld_problem(n, 0), config, args.repeats)
        share = overhead / median
        print(f"{n:>6}  {length:>5}  {median:>9.3f}  {fastest:>7.3f}  {share:>13.0%}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
