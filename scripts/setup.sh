#!/usr/bin/env bash
# Set up a fresh machine for aerorom: XFOIL (Debian package), a venv in .venv with the CPU build of PyTorch
# installed FIRST (so no dependency can pull a multi-GB CUDA build), then the project with all extras.
# Idempotent: re-running only installs what is missing.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

as_root() { if [ "$(id -u)" -eq 0 ]; then "$@"; else sudo "$@"; fi; }

if ! command -v xfoil >/dev/null 2>&1; then
  echo "== installing XFOIL (Debian package xfoil)"
  as_root apt-get update
  as_root env DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends xfoil
fi
# PostgreSQL for the scale-out tests (they start a throwaway server per session on a Unix socket); no default
# cluster is created, so nothing listens on localhost:5432
if ! ls /usr/lib/postgresql/*/bin/initdb >/dev/null 2>&1; then
  echo "== installing PostgreSQL (Debian package postgresql, no default cluster)"
  as_root mkdir -p /etc/postgresql-common/createcluster.d
  echo "create_main_cluster = false" | as_root tee /etc/postgresql-common/createcluster.d/aerorom.conf >/dev/null
  as_root apt-get update
  as_root env DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends postgresql
fi
command -v git >/dev/null 2>&1 || { as_root apt-get update; as_root env DEBIAN_FRONTEND=noninteractive apt-get install -y git; }

if [ ! -x .venv/bin/python ]; then
  echo "== creating .venv"
  python3 -m venv .venv
fi
echo "== installing torch==2.13.0 (CPU) first, then aerorom[all]"
.venv/bin/python -m pip install --quiet "torch==2.13.0"
.venv/bin/python -m pip install --quiet -e ".[all]"
.venv/bin/python -c "import torch, hydra, optuna, mlflow, dvc; print('torch', torch.__version__, '| hydra', hydra.__version__, '| optuna', optuna.__version__, '| mlflow', mlflow.__version__)"
echo "== xfoil: $(command -v xfoil)"
