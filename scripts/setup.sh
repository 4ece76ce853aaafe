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
# test tools and FASTSim (extra 'drive-cycle': sim_core.vehicle.drive_cycle, tests/unit/test_vehicle.py), pinned.
.venv/bin/python -m pip install --quiet -e ".[test,drive-cycle]"
VENV=.venv bash scripts/build-ros.sh
# Browser check of the Rerun web viewer (tests/ros/test_view.py): Playwright (pinned, no browser
# download) drives Debian's chromium. Optional: never fails the setup; says what it did.
if .venv/bin/python -m pip install --quiet -e ".[browser]" >/dev/null 2>&1; then
  echo "setup: $(.venv/bin/python -m pip list 2>/dev/null | grep -i '^playwright ' | tr -s ' ') installed into .venv (pyproject extra 'browser')"
else
  echo "setup: playwright (pyproject extra 'browser') could not be installed: tests/ros/test_view.py will skip its browser test"
fi
if command -v chromium >/dev/null 2>&1; then
  echo "setup: chromium present ($(command -v chromium))"
elif command -v apt-get >/dev/null 2>&1 && [ "$(id -u)" = 0 ]; then
  if { apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium; } >/dev/null 2>&1; then
    echo "setup: chromium installed with apt-get"
  else
    echo "setup: apt-get install chromium failed: tests/ros/test_view.py will skip its browser test"
  fi
else
  echo "setup: chromium not installed (needs apt-get and root): tests/ros/test_view.py will skip its browser test"
fi
