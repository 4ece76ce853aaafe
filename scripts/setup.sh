#!/usr/bin/env bash
# Create (or reuse) .venv, install sim_core with its pinned dependencies, and build the
# ROS 2 workspace (Jazzy wheels from PyPI, colcon; see docs/ros.md).
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PYTHON:-python3}
if [ ! -x .venv/bin/python ]; then
  "$PY" -m venv .venv
fi
.venv/bin/python -m pip install --quiet --upgrade pip >/dev/null 2>&1 || true
.venv/bin/python -m pip install --quiet -e ".[test]"
VENV=.venv bash scripts/build-ros.sh
