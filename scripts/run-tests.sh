#!/usr/bin/env bash
# Set up .venv, then lint (ruff), type-check (mypy on sim_core) and run the whole test suite.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
# Lint and types are part of the build: they run before the tests so that they cannot rot.
.venv/bin/ruff check .
if grep -q '^\[tool.mypy\]' pyproject.toml; then .venv/bin/mypy; fi
exec .venv/bin/python -m pytest -q "$@"
