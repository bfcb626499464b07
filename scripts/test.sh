#!/usr/bin/env bash
# The test suite (real XFOIL, MLflow SQLite, Optuna storage, DVC, Hydra and PostgreSQL on small inputs), on every
# core: pytest-xdist with one worker a core; tests go to whichever worker is free, except those of an xdist_group
# (tests sharing an expensive module fixture or the throwaway servers), which stay on one worker.
# Extra arguments go to pytest: `bash scripts/test.sh -m "not slow"` is the fast subset for the edit-test loop,
# `bash scripts/test.sh tests/rom` one layer. Exit 5 (no test ran) is a failure.
set -uo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
export MPLBACKEND=Agg
[ -x .venv/bin/python ] || bash scripts/setup.sh
# the ten slowest tests are printed on every run: the figures the next step on suite time starts from
.venv/bin/python -m pytest -q -n auto --dist loadgroup --durations=10 "$@"
code=$?
if [ "$code" -eq 5 ]; then
  echo "ERROR: pytest collected no tests" >&2
  exit 1
fi
exit "$code"
