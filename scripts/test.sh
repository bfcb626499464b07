#!/usr/bin/env bash
# The test suite (real XFOIL, MLflow SQLite, Optuna storage, DVC and Hydra on small inputs).
# Extra arguments go to pytest (e.g. `bash scripts/test.sh -k workflow`). Exit 5 (no test ran) is a failure.
set -uo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
export MPLBACKEND=Agg
[ -x .venv/bin/python ] || bash scripts/setup.sh
# the ten slowest tests are printed on every run: the figures the next step on suite time starts from
.venv/bin/python -m pytest -q --durations=10 "$@"
code=$?
if [ "$code" -eq 5 ]; then
  echo "ERROR: pytest collected no tests" >&2
  exit 1
fi
exit "$code"
