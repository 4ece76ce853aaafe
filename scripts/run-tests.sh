#!/usr/bin/env bash
# Set up .venv, then lint (ruff), type-check (mypy on sim_core and the ROS package) and run the whole test suite.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
# Lint and types are part of the build: they run before the tests so that they cannot rot.
.venv/bin/ruff check .
if grep -q '^\[tool.mypy\]' pyproject.toml; then .venv/bin/mypy; fi
# Two workers (the machines have 2 cores), a test file's tests on one worker (module fixtures
# run once); PYTEST_WORKERS=0 runs in this process alone.
exec .venv/bin/python -m pytest -q -n "${PYTEST_WORKERS:-2}" --dist loadfile "$@"
