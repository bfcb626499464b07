#!/usr/bin/env bash
# Throwaway services for the scale-out tests (tests/helpers/services.py starts and stops them through this script);
# also handy by hand. Everything lives in DIR and listens on a Unix socket in DIR (PostgreSQL) or 127.0.0.1 only
# (MLflow); nothing is left running after `stop`.
#
#   bash scripts/test_services.sh postgres-start DIR        -> prints the SQLAlchemy URL of database "optuna"
#   bash scripts/test_services.sh postgres-url DIR [DB]     -> postgresql+psycopg2://aerorom@/DB?host=DIR
#   bash scripts/test_services.sh postgres-stop DIR
#   bash scripts/test_services.sh mlflow-start DIR BACKEND_URI   -> prints http://127.0.0.1:PORT (artifacts in DIR)
#   bash scripts/test_services.sh mlflow-stop DIR
#
# PostgreSQL comes from Debian's `postgresql` package (apt-get install postgresql); it refuses to run as root, so as
# root the server runs as the package's `postgres` user, with DIR handed to it. Trust authentication on a socket in
# a 0700 directory: only that user and root can connect. PYTHON (default .venv/bin/python) runs `mlflow server`.
set -euo pipefail

die() { echo "test_services.sh: $*" >&2; exit 1; }

pg_bindir() {
  if command -v pg_ctl >/dev/null 2>&1; then dirname "$(readlink -f "$(command -v pg_ctl)")"; return; fi
  local found
  found=$(ls -d /usr/lib/postgresql/*/bin 2>/dev/null | sort -V | tail -n 1 || true)
  [ -n "$found" ] && [ -x "$found/pg_ctl" ] || die "PostgreSQL not found: apt-get install postgresql"
  echo "$found"
}

as_pg() {  # run a PostgreSQL server command as a user it accepts
  if [ "$(id -u)" -eq 0 ]; then runuser -u postgres -- "$@"; else "$@"; fi
}

url() { echo "postgresql+psycopg2://aerorom@/${2:-optuna}?host=$1"; }

postgres_start() {
  local dir bin
  dir=$(readlink -f "$1")
  bin=$(pg_bindir)
  mkdir -p "$dir"
  chmod 700 "$dir"
  [ "$(id -u)" -eq 0 ] && chown postgres: "$dir"
  as_pg "$bin/initdb" -D "$dir/data" -U aerorom --auth=trust -E UTF8 --no-instructions >"$dir/initdb.log" 2>&1 \
    || die "initdb failed: $(tail -n 5 "$dir/initdb.log")"
  # no TCP at all (listen_addresses=''); durability off: the data is thrown away with DIR
  as_pg "$bin/pg_ctl" -D "$dir/data" -l "$dir/postgres.log" -w -t 60 \
    -o "-c listen_addresses='' -c unix_socket_directories='$dir' -c unix_socket_permissions=0700 \
        -c fsync=off -c synchronous_commit=off -c full_page_writes=off -c max_connections=50" start >/dev/null \
    || die "PostgreSQL did not start: $(tail -n 5 "$dir/postgres.log" 2>/dev/null)"
  for db in optuna mlflow; do "$bin/createdb" -h "$dir" -U aerorom "$db"; done
  url "$dir" optuna
}

postgres_stop() {
  local dir bin pid
  dir=$(readlink -f "$1")
  [ -f "$dir/data/postmaster.pid" ] || return 0
  bin=$(pg_bindir)
  if ! as_pg "$bin/pg_ctl" -D "$dir/data" -m fast -w -t 30 stop >/dev/null 2>&1; then
    pid=$(head -n 1 "$dir/data/postmaster.pid" 2>/dev/null || true)
    [ -n "$pid" ] && kill -KILL "$pid" 2>/dev/null || true
  fi
}

mlflow_start() {
  local dir backend py port pid
  dir=$(readlink -f "$1")
  backend=$2
  py=${PYTHON:-.venv/bin/python}
  mkdir -p "$dir/artifacts"
  # a free loopback port (the OS picks it; mlflow binds it a moment later)
  port=$("$py" -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
  # own session: stop takes the whole process group (the server's workers too)
  setsid "$py" -m mlflow server --backend-store-uri "$backend" --artifacts-destination "$dir/artifacts" \
    --serve-artifacts --host 127.0.0.1 --port "$port" --workers 1 >"$dir/mlflow.log" 2>&1 </dev/null &
  pid=$!
  echo "$pid" >"$dir/mlflow.pid"
  for _ in $(seq 1 240); do
    if "$py" -c "import urllib.request as u; u.urlopen('http://127.0.0.1:$port/health', timeout=1)" 2>/dev/null; then
      echo "http://127.0.0.1:$port"
      return 0
    fi
    kill -0 "$pid" 2>/dev/null || die "mlflow server exited: $(tail -n 20 "$dir/mlflow.log")"
    sleep 0.5
  done
  mlflow_stop "$dir"
  die "mlflow server not up within 120 s: $(tail -n 20 "$dir/mlflow.log")"
}

mlflow_stop() {
  local dir pid
  dir=$(readlink -f "$1")
  [ -f "$dir/mlflow.pid" ] || return 0
  pid=$(cat "$dir/mlflow.pid")
  kill -TERM -- "-$pid" 2>/dev/null || true
  for _ in $(seq 1 40); do
    kill -0 -- "-$pid" 2>/dev/null || { rm -f "$dir/mlflow.pid"; return 0; }
    sleep 0.25
  done
  kill -KILL -- "-$pid" 2>/dev/null || true
  rm -f "$dir/mlflow.pid"
}

cmd=${1:-}
case "$cmd" in
  postgres-start) [ $# -eq 2 ] || die "usage: $0 postgres-start DIR"; postgres_start "$2" ;;
  postgres-url) [ $# -ge 2 ] || die "usage: $0 postgres-url DIR [DB]"; url "$(readlink -f "$2")" "${3:-optuna}" ;;
  postgres-stop) [ $# -eq 2 ] || die "usage: $0 postgres-stop DIR"; postgres_stop "$2" ;;
  mlflow-start) [ $# -eq 3 ] || die "usage: $0 mlflow-start DIR BACKEND_URI"; mlflow_start "$2" "$3" ;;
  mlflow-stop) [ $# -eq 2 ] || die "usage: $0 mlflow-stop DIR"; mlflow_stop "$2" ;;
  *) die "usage: $0 postgres-start|postgres-url|postgres-stop|mlflow-start|mlflow-stop DIR ..." ;;
esac
