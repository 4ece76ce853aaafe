#!/usr/bin/env bash
# Set up .venv and run the main job headless; everything it writes goes to logs/.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
exec .venv/bin/wear-reducer figures --group mesh --out logs/figures "$@"
