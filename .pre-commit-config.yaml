# The lint and type checks, one list for a commit hook (`pre-commit install`) and for CI (.ci/run runs
# `pre-commit run --all-files`), so the two cannot drift. Local hooks on the project venv's own tools
# (`language: system`: nothing is fetched; put .venv/bin on PATH), their settings in pyproject.toml.
repos:
  - repo: local
    hooks:
      - id: ruff
        name: ruff check
        entry: ruff check --force-exclude
        language: system
        types_or: [python, pyi]
        files: ^(src|tests|benchmarks)/
      - id: ruff-format
        name: ruff format
        entry: ruff format --force-exclude
        language: system
        types_or: [python, pyi]
        files: ^(src|tests|benchmarks)/
      - id: mypy
        name: mypy
        # the whole package (pyproject's [tool.mypy] files), not the changed files alone: types cross files
        entry: mypy
        language: system
        types_or: [python, pyi]
        files: ^src/
        pass_filenames: false
