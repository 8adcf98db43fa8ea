# pre-commit install  (once per clone); the hooks run the ruff of the test extra (pip install -e '.[test]'),
# configured in pyproject.toml, as .ci/run does.
repos:
  - repo: local
    hooks:
      - id: ruff-check
        name: ruff check (lint, import order)
        entry: ruff check --force-exclude
        language: system
        types: [python]
      - id: ruff-format
        name: ruff format
        entry: ruff format --force-exclude
        language: system
        types: [python]
