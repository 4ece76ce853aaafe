# pre-commit hooks (pip install pre-commit && pre-commit install): the same checks the test
# command runs (scripts/run-tests.sh), with the venv's pinned tools, so they never disagree.
repos:
  - repo: local
    hooks:
      - id: ruff
        name: ruff (lint, import order)
        entry: .venv/bin/ruff check --force-exclude
        language: system
        types: [python]
      - id: mypy
        name: mypy (sim_core, disallow_untyped_defs)
        entry: .venv/bin/mypy
        language: system
        pass_filenames: false
        files: ^sim_core/
