#!/usr/bin/env bash
# The main job, end to end, on bundled or generated data. It grows as the pipeline's stages land;
# today it solves the bundled example problem with the real Fast Downward and lists the vocabulary.
set -euo pipefail
cd "$(dirname "$0")/.."
OUT=${DOMINFER_DEMO_OUT:-out/demo}
BIN=.venv/bin
mkdir -p "$OUT"

echo "== vocabulary (full predicate set P and action set A) =="
"$BIN/dominfer" vocab | tee "$OUT/vocabulary.txt"

echo
echo "== task planning: bundled 6-block blocksworld with Fast Downward (lama-first) =="
"$BIN/dominfer" plan examples/blocksworld/domain.pddl examples/blocksworld/problem.pddl \
    | tee "$OUT/plan.txt"

echo
echo "demo output in $OUT/: vocabulary.txt, plan.txt"
