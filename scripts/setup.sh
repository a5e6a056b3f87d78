#!/usr/bin/env bash
# Set up everything dominfer needs on a fresh Debian machine: missing apt packages, a virtual
# environment in .venv, the CPU build of torch (first, so nothing pulls a CUDA build), then
# dominfer itself in editable mode with its dev tools, and lerobot without its dependencies.
# Re-running it when all is in place takes about a second: it checks a stamp of pyproject.toml
# and this script (which holds every pin it installs).
set -euo pipefail
cd "$(dirname "$0")/.."

VENV=${VENV:-.venv}
PYTHON=${PYTHON:-python3}
TORCH_SPEC="torch==2.13.0"
LEROBOT_SPEC="lerobot==0.4.4"          # the same pins as dominfer.datasets.lerobot_compat
TORCHVISION_SPEC="torchvision==0.28.0"
STAMP="$VENV/.dominfer-setup"

log() { printf '[setup] %s\n' "$*" >&2; }

# --- system packages ---------------------------------------------------------------------------
missing=()
# open3d loads libusb-1.0 when imported.
ldconfig -p 2>/dev/null | grep -q 'libusb-1\.0\.so\.0' || missing+=(libusb-1.0-0)
# libgomp (OpenMP) for open3d and torch; present on most machines, cheap to check.
ldconfig -p 2>/dev/null | grep -q 'libgomp\.so\.1' || missing+=(libgomp1)
"$PYTHON" -c 'import ensurepip, venv' 2>/dev/null || missing+=(python3-venv)
if ((${#missing[@]})); then
    sudo=""
    if [ "$(id -u)" -ne 0 ]; then sudo="sudo"; fi
    log "installing system packages: ${missing[*]}"
    $sudo apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

"$PYTHON" - <<'PY'
import sys
if sys.version_info < (3, 11):
    sys.exit(f"dominfer needs Python >= 3.11, {sys.executable} is {sys.version.split()[0]}")
PY

# --- Python packages ---------------------------------------------------------------------------
want=$(cat pyproject.toml scripts/setup.sh | sha256sum | cut -c1-16)
if [ -x "$VENV/bin/python" ] && [ -f "$STAMP" ] && [ "$(cat "$STAMP")" = "$want" ]; then
    exit 0
fi
[ -x "$VENV/bin/python" ] || { log "creating $VENV"; "$PYTHON" -m venv "$VENV"; }
pip=("$VENV/bin/python" -m pip --disable-pip-version-check -q)
# TORCH_INDEX_URL lets a machine without a local torch wheel name a CPU-only index.
torch_args=()
if [ -n "${TORCH_INDEX_URL:-}" ]; then torch_args+=(--index-url "$TORCH_INDEX_URL"); fi
log "installing $TORCH_SPEC (CPU build) first"
"${pip[@]}" install "${torch_args[@]}" "$TORCH_SPEC"
log "installing dominfer (editable) with its dev tools"
"${pip[@]}" install -e ".[dev]"
# lerobot, to load dataset exports with its own LeRobotDataset (the dev extra brings what it
# imports): its pins (torch<2.11, rerun-sdk<0.27) would replace dominfer's torch and rerun, so it
# goes in without its dependencies, with the torchvision of torch 2.13, whose CUDA operators
# dominfer.datasets.lerobot_compat lets it do without. About 8 s.
log "installing $LEROBOT_SPEC and $TORCHVISION_SPEC without their dependencies"
"${pip[@]}" install --no-deps "$LEROBOT_SPEC" "$TORCHVISION_SPEC"
echo "$want" > "$STAMP"
log "done: $VENV"
