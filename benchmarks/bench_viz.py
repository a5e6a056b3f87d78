"""Write time and size of a log's Rerun recording, next to Rerun's own import of the same log.

    .venv/bin/python benchmarks/bench_viz.py [--objects 10] [--minutes 10] [--rate 30]

Builds the log of ``bench_ingest.py`` (``--objects`` cubes and the gripper on /tf, the gripper
width on /properties, at ``--rate`` Hz for ``--minutes`` minutes), then prints the best of
``--repeats`` wall times, and the file sizes, of: the mcap library decoding every message,
``rerun mcap convert`` of the log (Rerun's importer, the baseline), dominfer's ingest alone, the
recording written from the ingested log (transforms, predicate series, actions, in columns), and
``write_log_recording`` (ingest + recording); each as a ratio to the baseline, measured in this
run. Rerun's CLI keeps its settings under temporary XDG folders, not in the home folder.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

from bench_ingest import build, decode_all
from dominfer.ingest import ingest
from dominfer.viz.blueprint import log_blueprint
from dominfer.viz.log_recording import log_ingested
from dominfer.viz.recording import recording_file, write_log_recording
from dominfer.viz.recording_ids import recording_ids
from dominfer.viz.rerun_tool import convert_mcap
from timing import best


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--objects", type=int, default=10)
    parser.add_argument("--minutes", type=float, default=10.0)
    parser.add_argument("--rate", type=float, default=30.0)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        for key in ("XDG_CONFIG_HOME", "XDG_DATA_HOME", "XDG_CACHE_HOME"):
            os.environ[key] = str(folder / key.lower())
        path = folder / "bench.mcap"
        started = time.perf_counter()
        samples = build(path, args.objects, args.minutes, args.rate)
        mib = path.stat().st_size / 2**20
        print(
            f"log: {args.objects} objects + gripper, {args.rate:g} Hz, {args.minutes:g} min, "
            f"{samples} samples, {mib:.1f} MiB (written in {time.perf_counter() - started:.1f} s)"
        )
        ids = recording_ids(path)
        result = ingest(path)
        predicates = sorted({a.predicate for a in result.series.changed_atoms()})

        def record_only() -> None:
            with recording_file(folder / "only.rrd", ids, log_blueprint(predicates)) as rec:
                log_ingested(rec, result)

        n = args.repeats
        rows = [
            ("rerun mcap convert (baseline)", best(
                lambda: convert_mcap(path, folder / "import.rrd", ids), n), folder / "import.rrd"),
            ("mcap library: read + decode", best(lambda: decode_all(path), n), None),
            ("dominfer ingest", best(lambda: ingest(path), n), None),
            ("recording from the ingested log", best(record_only, n), folder / "only.rrd"),
            ("write_log_recording (ingest + recording)", best(
                lambda: write_log_recording(path, folder / "viz.rrd"), n), folder / "viz.rrd"),
        ]  # fmt: skip
        base_time = rows[0][1]
        base_size = (folder / "import.rrd").stat().st_size
        print(f"{'step':42s} {'best s':>8s} {'× base':>7s} {'file MiB':>9s} {'× base':>7s}")
        for name, seconds, out in rows:
            size = "" if out is None else f"{out.stat().st_size / 2**20:9.1f}"
            ratio = "" if out is None else f"{out.stat().st_size / base_size:7.2f}"
            print(f"{name:42s} {seconds:8.2f} {seconds / base_time:7.2f} {size:>9s} {ratio:>7s}")
        changed = result.series.changed_atoms()
        print(
            f"transforms: {result.log.poses.height}, changing atoms: {len(changed)}, "
            f"predicates: {len(predicates)}"
        )


if __name__ == "__main__":
    main()
