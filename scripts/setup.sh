#!/usr/bin/env bash
# Set up a fresh Debian machine (as root) for handoverkit: the system libraries that headless
# MuJoCo rendering (EGL/OSMesa) and Open3D need, and a project-local virtual environment.
set -euo pipefail
cd "$(dirname "$0")/.."
if command -v apt-get >/dev/null 2>&1; then
  need=""
  for pkg in libegl1 libegl-mesa0 libgl1-mesa-dri libopengl0 libosmesa6 libusb-1.0-0; do
    dpkg -s "$pkg" >/dev/null 2>&1 || need="$need $pkg"
  done
  if [ -n "$need" ]; then
    apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq $need >/dev/null
  fi
fi
# Python 3.11 or 3.12 (the pinned torch, MediaPipe, Open3D, OMPL and MuJoCo have wheels for both):
# $PYTHON if set, else the first of python3.11, python3.12, python3 that is one of them. $VENV names
# the environment's folder (default .venv), so that one checkout can hold one of each.
VENV=${VENV:-.venv}
supported() { "$1" -c 'import sys; sys.exit(0 if sys.version_info[:2] in ((3, 11), (3, 12)) else 1)' 2>/dev/null; }
if [ -n "${PYTHON:-}" ]; then
  PY=$PYTHON
  supported "$PY" || { echo "setup: $PY is not Python 3.11 or 3.12" >&2; exit 1; }
else
  PY=""
  for candidate in python3.11 python3.12 python3; do
    if command -v "$candidate" >/dev/null 2>&1 && supported "$candidate"; then PY=$candidate; break; fi
  done
  [ -n "$PY" ] || { echo "setup: handoverkit needs Python 3.11 or 3.12; set PYTHON=/path/to/python3.1x" >&2; exit 1; }
fi
# pip's notes that some local package folders of this machine's pip configuration do not exist are
# not about handoverkit: drop those lines, keep everything else pip says.
quiet_pip() {
  local out status=0
  out=$("$VENV/bin/pip" "$@" 2>&1) || status=$?
  printf '%s\n' "$out" | grep -v -e "^WARNING: Location 'file:" -e '^[[:space:]]*$' >&2 || true
  return $status
}
[ -x "$VENV/bin/python" ] || "$PY" -m venv "$VENV"
quiet_pip install -q --upgrade pip
# torch==2.13.0 is pinned in pyproject.toml; on Python 3.11 pip takes this machine's local CPU wheel (the
# environment is 3.4 GB), on 3.12 PyPI's build with its CUDA libraries, which runs on the CPU too (6.5 GB). The franka and ur extras
# (franky-control, ur-rtde; 8.5 MB) let the tests check the hardware drivers against the real libraries;
# the ray extra (ray 2.31.0, about 8 s to install) lets them check the Ray batch back end, the viewer
# extra (rerun-sdk 0.23.1 with pyarrow 20, which still works with numpy 1) the 3D recordings.
quiet_pip install -q -e '.[test,franka,ur,ray,viewer]'
# The federated extra (flwr[simulation]==1.23.0, Flower with Ray 2.31.0) in a second step: flwr pins
# pathspec<0.13 and mypy 2.4.1 needs pathspec>=1.0, so one resolve of both fails. Flower uses pathspec
# only to build app bundles, which works with 1.x (a DeprecationWarning); mypy needs 1.x to start.
# pip reports that one conflict as an ERROR although it exits 0 (its check runs after the install);
# it is repaired two lines down, so only that message is dropped, and a real failure prints all.
if ! out=$("$VENV/bin/pip" install -q -e '.[federated]' 2>&1); then
  echo "$out" >&2
  exit 1
fi
echo "$out" | grep -v -e "dependency resolver does not currently take into account" \
  -e "mypy 2.4.1 requires pathspec" -e "^WARNING: Location 'file:" -e '^[[:space:]]*$' >&2 || true
quiet_pip install -q --no-deps 'pathspec>=1.0'
# Where pip took PyPI's CUDA build of torch (Python 3.12 here), it brought triton, its GPU kernel
# compiler. handoverkit never compiles kernels, and importing triton after MuJoCo has rendered
# (EGL) crashes the process with a segmentation fault (seen here: torch.optim.Adam imports it via
# torch._dynamo); torch runs without it.
if "$VENV/bin/python" -c 'import importlib.util, sys; sys.exit(0 if importlib.util.find_spec("triton") else 1)'; then
  quiet_pip uninstall -y -q triton
fi
echo "handoverkit installed in $VENV ($("$VENV/bin/python" --version), $(du -sh "$VENV" | cut -f1))"
