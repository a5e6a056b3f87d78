"""Learning time of ``dominfer learn`` against the number and the length of trajectories.

    .venv/bin/python benchmarks/bench_learn.py [--domain blocksworld] [--repeat 3]

Random walks on the test domains' small problems (``tests/inference/classical.py``) are generated
first and not timed. Then, in the same run: learning from 1 walk of 25 steps (the baseline), from
more walks of that length, and from 1 walk of more steps; each the best of ``--repeat`` runs.
Prints the steps learned from, the time and its ratio to the baseline, and reading the trajectory
files back (parse time) for the largest case, to set against learning itself.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from functools import partial
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # the test domains live in tests/

from tests.inference.classical import BY_NAME, random_walk

from dominfer.inference.learn import learn_from_trajectories
from dominfer.logic.trajectory_file import read_trajectory, write_trajectory
from timing import best


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--domain", default="blocksworld", choices=sorted(BY_NAME))
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    classical = BY_NAME[args.domain]
    domain = classical.domain()
    counts, lengths = (1, 2, 4, 8, 16, 32), (25, 50, 100, 200, 400, 800)
    walks = {
        (n, length): [random_walk(domain, classical.small(s), length, s) for s in range(n)]
        for n, length in [*((n, 25) for n in counts), *((1, x) for x in lengths)]
    }
    learn_from_trajectories(domain, walks[(32, 25)])  # warm up: imports, caches
    base = best(lambda: learn_from_trajectories(domain, walks[(1, 25)]), args.repeat)
    print(f"domain: {args.domain}, best of {args.repeat}")
    header = f"{'trajectories':>12s} {'length':>6s} {'steps':>6s} {'learn ms':>9s} {'ratio':>6s}"
    print(header)
    print("-" * len(header))
    for key in sorted(walks, key=lambda k: (k[1] != 25, k[0], k[1])):
        traces = walks[key]
        t = best(partial(learn_from_trajectories, domain, traces), args.repeat)
        steps = sum(len(x) for x in traces)
        print(f"{key[0]:12d} {key[1]:6d} {steps:6d} {t * 1e3:9.2f} {t / base:6.2f}", flush=True)
    largest = walks[(32, 25)]
    with tempfile.TemporaryDirectory() as tmp:
        paths = [Path(tmp) / f"t{i}.traj" for i in range(len(largest))]
        for path, trace in zip(paths, largest, strict=True):
            write_trajectory(path, trace)
        t = best(lambda: [read_trajectory(p, domain) for p in paths], args.repeat)
    print(f"reading the {len(paths)} files of 25 steps back: {t * 1e3:.2f} ms")


if __name__ == "__main__":
    main()
