# pre-commit install: the same checks as .ci/run before each commit (the tools of the test extra).
repos:
  - repo: local
    hooks:
      - id: ruff
        name: ruff check
        entry: ruff check
        language: system
        types: [python]
      - id: ruff-format
        name: ruff format --check
        entry: ruff format --check
        language: system
        types: [python]
      - id: import-linter
        name: lint-imports (the wings import only downwards)
        entry: lint-imports
        language: system
        pass_filenames: false
        types: [python]
