#!/usr/bin/env bash
# Set up .venv and the ROS workspace, then run the main job headless: the twin's wear-story
# scenario (healthy to 2e12 mesh cycles); it writes logs/<run>/ (MCAP, .rrd, report).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
exec .venv/bin/wear-reducer twin "$@"
