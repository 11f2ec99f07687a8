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
PY=${PYTHON:-python3.11}
command -v "$PY" >/dev/null 2>&1 || PY=python3
[ -x .venv/bin/python ] || "$PY" -m venv .venv
.venv/bin/pip install -q --upgrade pip
# torch==2.13.0 is pinned in pyproject.toml; pip takes the local CPU wheel. The franka and ur extras
# (franky-control, ur-rtde; 8.5 MB) let the tests check the hardware drivers against the real libraries;
# the ray extra (ray 2.31.0, about 8 s to install) lets them check the Ray batch back end, the viewer
# extra (rerun-sdk 0.23.1 with pyarrow 20, which still works with numpy 1) the 3D recordings.
.venv/bin/pip install -q -e '.[test,franka,ur,ray,viewer]'
# The federated extra (flwr[simulation]==1.23.0, Flower with Ray 2.31.0) in a second step: flwr pins
# pathspec<0.13 and mypy 2.4.1 needs pathspec>=1.0, so one resolve of both fails. Flower uses pathspec
# only to build app bundles, which works with 1.x (a DeprecationWarning); mypy needs 1.x to start.
# pip reports that one conflict as an ERROR although it exits 0 (its check runs after the install);
# it is repaired two lines down, so only that message is dropped, and a real failure prints all.
if ! out=$(.venv/bin/pip install -q -e '.[federated]' 2>&1); then
  echo "$out" >&2
  exit 1
fi
echo "$out" | grep -v -e "dependency resolver does not currently take into account" \
  -e "mypy 2.4.1 requires pathspec" -e "^WARNING: Location 'file:" -e '^[[:space:]]*$' >&2 || true
.venv/bin/pip install -q --no-deps 'pathspec>=1.0'
echo "handoverkit installed in .venv"
