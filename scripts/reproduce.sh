#!/usr/bin/env bash
# The main job: set up a fresh machine, reproduce the whole study with DVC on the default configs, then print the
# summary table and where the report and the MLflow store are.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
bash scripts/setup.sh
# shellcheck disable=SC1091
. .venv/bin/activate
export MPLBACKEND=Agg
start=$(date +%s)
# dvc repro, one stage a core (independent stages side by side, as DVC's locks allow), each stage's wall time
# recorded (slowest first, printed at its end): reports/pipeline_times.csv. Arguments: targets, --force, --jobs N.
aerorom-repro --out reports/pipeline_times.csv "$@"
echo "== the pipeline finished in $(( $(date +%s) - start )) s"
aerorom-report  # the summary tables (and the report, rewritten from the same metrics)
echo "report:        $(pwd)/reports/report.md"
echo "metrics:       dvc metrics show     plots: dvc plots show (writes dvc_plots/index.html)"
echo "MLflow store:  $(pwd)/mlflow.db     open: mlflow ui --backend-store-uri sqlite:///mlflow.db"
