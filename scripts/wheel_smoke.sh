#!/usr/bin/env bash
# Build dominfer's wheel, install it into a fresh virtual environment and run it from there.
#
# Proves what `pip install .` users get: that the wheel ships every file the package reads (each
# non-Python file under src/dominfer is checked for), and that the installed copy, not src/,
# runs `dominfer sim demo` (a reference domain) and `dominfer plan` (the planner's worker).
# Works offline: the wheel is built without build isolation, with .venv's setuptools, and the
# new environment sees .venv's installed dependencies through a .pth file instead of installing
# them again. Everything is made in a temporary folder and removed at the end.
set -euo pipefail
cd "$(dirname "$0")/.."
REPO=$(pwd)
VENV=${VENV:-.venv}
PY="$REPO/$VENV/bin/python"
[ -x "$PY" ] || PY="$VENV/bin/python"  # VENV may be an absolute path
WORK=$(mktemp -d "${TMPDIR:-/tmp}/dominfer-wheel.XXXXXX")
trap 'rm -rf "$WORK"' EXIT

log() { printf '[wheel-smoke] %s\n' "$*" >&2; }

# --- build from a clean copy of the sources ----------------------------------------------------
# A copy, so that nothing is built inside the checkout (build/, *.egg-info) and no stray file of
# the checkout can end up in the wheel.
mkdir "$WORK/source"
tar -c --exclude=__pycache__ --exclude='*.egg-info' --exclude='*.pyc' pyproject.toml README.md src |
    tar -x -C "$WORK/source"
log "building the wheel"
"$PY" -m pip --disable-pip-version-check -q wheel --no-deps --no-build-isolation \
    -w "$WORK/dist" "$WORK/source" >"$WORK/build.log" 2>&1 || { cat "$WORK/build.log" >&2; exit 1; }
wheel=$(echo "$WORK"/dist/dominfer-*.whl)
[ -f "$wheel" ] || { log "no wheel was built"; exit 1; }

# --- the wheel holds every file of the package -------------------------------------------------
"$PY" - "$wheel" src/dominfer <<'PY'
import sys
import zipfile
from pathlib import Path

wheel, package = sys.argv[1], Path(sys.argv[2])
shipped = set(zipfile.ZipFile(wheel).namelist())
wanted = {
    path.relative_to(package.parent).as_posix()
    for path in package.rglob("*")
    if path.is_file() and "__pycache__" not in path.parts and path.suffix != ".pyc"
}
missing = sorted(wanted - shipped)
if missing:
    sys.exit(f"the wheel lacks {len(missing)} file(s) of src/dominfer: " + ", ".join(missing[:10]))
print(f"[wheel-smoke] {Path(wheel).name}: all {len(wanted)} files of src/dominfer are in it",
      file=sys.stderr)
PY

# --- a fresh environment with the wheel and .venv's dependencies -------------------------------
"$PY" -m venv --without-pip "$WORK/venv"
deps=$("$PY" -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])')
site=$("$WORK/venv/bin/python" -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])')
# A plain path line: .venv's own .pth files (the editable install's path to src/) are not read.
echo "$deps" >"$site/zz-dominfer-dependencies.pth"
log "installing the wheel into a fresh environment"
"$PY" -m pip --disable-pip-version-check -q --python "$WORK/venv/bin/python" \
    install --no-deps --no-index "$wheel"

# --- run it from there -------------------------------------------------------------------------
cd "$WORK"  # not the checkout, whose src/ must not be importable
unset PYTHONPATH
"$WORK/venv/bin/python" - "$REPO/src" <<'PY'
import sys
from pathlib import Path

import dominfer

where = Path(dominfer.__file__).resolve()
if Path(sys.argv[1]).resolve() in where.parents:
    sys.exit(f"dominfer was imported from the checkout ({where}), not from the wheel")
print(f"[wheel-smoke] dominfer {dominfer.__version__} runs from {where.parent}", file=sys.stderr)
PY
log "dominfer sim demo"
"$WORK/venv/bin/dominfer" sim demo --task stacking --objects 2 --seed 0 --out "$WORK/demo.mcap"
[ -s "$WORK/demo.mcap" ] || { log "sim demo wrote no log"; exit 1; }
log "dominfer plan"
"$WORK/venv/bin/dominfer" plan "$REPO/examples/blocksworld/domain.pddl" \
    "$REPO/examples/blocksworld/problem.pddl" >"$WORK/plan.txt"
grep -q '^; solved: ' "$WORK/plan.txt" || { cat "$WORK/plan.txt" >&2; log "no plan"; exit 1; }
tail -n 1 "$WORK/plan.txt" >&2
log "ok"
