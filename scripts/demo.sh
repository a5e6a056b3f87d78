#!/usr/bin/env bash
# The main job, end to end, on generated and bundled data. It grows as the pipeline's stages land;
# today: list the vocabulary, record a simulated demonstration to MCAP, write it as a Rerun
# recording (merged with Rerun's own MCAP import), ingest it into a logical trajectory, infer and
# validate a domain from it, overlay the inference results on the recording, evaluate the domain on
# fresh problems, and solve the bundled example problem with the real Fast Downward.
set -euo pipefail
cd "$(dirname "$0")/.."
OUT=${DOMINFER_DEMO_OUT:-out/demo}
BIN=.venv/bin
mkdir -p "$OUT"

echo "== vocabulary (full predicate set P and action set A) =="
"$BIN/dominfer" vocab > "$OUT/vocabulary.txt"
grep -E "^(Predicates|Actions|vocabulary fingerprint)" "$OUT/vocabulary.txt" | sed 's/ *$//'
echo "(full list in $OUT/vocabulary.txt)"

echo
echo "== simulated demonstration: stacking, 3 cubes, Franka Panda in PyBullet =="
"$BIN/dominfer" sim demo --task stacking --objects 3 --seed 0 --out "$OUT/stacking.mcap"

echo
echo "== the log as a Rerun recording (poses, predicate timelines, action segments) =="
"$BIN/dominfer" viz "$OUT/stacking.mcap" --with-import --out "$OUT/stacking.rrd"

echo
echo "== ingest: poses -> predicate time series -> logical trajectory =="
"$BIN/dominfer" ingest "$OUT/stacking.mcap" --out "$OUT/ingest"

echo
echo "== infer: the smallest domain that solves 3 validation problems in simulation =="
echo "   (the learned prior: the graph-attention estimators shipped in the package)"
if ! "$BIN/dominfer" infer "$OUT/stacking.mcap" --prior gat --validation 3 \
    --out "$OUT/infer" 2> "$OUT/infer.log"; then
    cat "$OUT/infer.log" >&2
    exit 1
fi
echo "   search trace in $OUT/infer.log"

echo
echo "== the inference results overlaid on the recording =="
"$BIN/dominfer" viz "$OUT/stacking.mcap" --inference "$OUT/infer/report.json" \
    --out "$OUT/overlay.rrd"

echo
echo "== evaluation: the inferred domain on fresh problems of 2, 4 and 6 cubes, in simulation =="
"$BIN/dominfer" eval domain "$OUT/infer/domain.pddl" --task stacking -n 2 -n 4 -n 6 \
    --problems 1 --out "$OUT/eval" 2> "$OUT/eval.log" \
    || echo "   (not every fresh problem was solved: see the table; log in $OUT/eval.log)"

echo
echo "== task planning: bundled 6-block blocksworld with Fast Downward (lama-first) =="
"$BIN/dominfer" plan examples/blocksworld/domain.pddl examples/blocksworld/problem.pddl \
    | tee "$OUT/plan.txt"

echo
echo "demo output in $OUT/:"
echo "  stacking.mcap   the recorded demonstration (Foxglove protobuf /tf, /properties, /actions)"
echo "  stacking.rrd    the same, as a Rerun recording (open with: $BIN/rerun $OUT/stacking.rrd)"
echo "  overlay.rrd     the inferred domain, scores, search trace and validation plans, same ids:"
echo "                  $BIN/rerun $OUT/stacking.rrd $OUT/overlay.rrd shows one recording"
echo "  ingest/         poses.parquet, atoms.parquet (atom intervals), trajectory.json"
echo "  infer/          domain.pddl (the inferred domain), report.json (search trace and costs)"
echo "  eval/           results.parquet: the domain on fresh problems (dominfer eval report)"
echo "  plan.txt        the example plan; vocabulary.txt the vocabulary"
