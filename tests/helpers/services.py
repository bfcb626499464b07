"""Fixtures that start throwaway services for the scale-out tests, through scripts/test_services.sh.

- ``postgres``: a PostgreSQL server (Debian's ``postgresql`` package) in a temporary directory, listening on a Unix
  socket there only (no TCP); databases ``optuna`` and ``mlflow``. As root it runs as the ``postgres`` user.
- ``mlflow_server``: ``mlflow server`` on 127.0.0.1 and a free port, its backend store that PostgreSQL's ``mlflow``
  database, its artifacts served from a temporary directory.

Both are session-scoped (the MLflow server takes ~30 s to migrate a fresh database on the shared 2-core machine),
stopped by finalizers with bounded timeouts, and their directories removed. Tests keep apart by study and
experiment names. Without PostgreSQL installed they skip, except under CI (CI=true), where they fail.

Import the fixtures into a test module: ``from tests.helpers.services import mlflow_server, postgres``.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
SCRIPT = REPO / "scripts" / "test_services.sh"


def _service(*args: str, timeout: float) -> str:
    done = subprocess.run(
        ["bash", str(SCRIPT), *args],
        capture_output=True,
        text=True,
        timeout=timeout,
        env={**os.environ, "PYTHON": sys.executable},
        stdin=subprocess.DEVNULL,
    )
    if done.returncode != 0:
        raise RuntimeError(f"test_services.sh {args[0]} failed: {done.stderr.strip()[-2000:]}")
    return done.stdout.strip().splitlines()[-1] if done.stdout.strip() else ""


def _missing(why: str) -> None:
    """A missing service is a failed setup, not a skipped test: scripts/setup.sh installs every one of them."""
    pytest.fail(f"{why} (run scripts/setup.sh, which installs the services the tests use)")


def _postgres_available() -> bool:
    return shutil.which("pg_ctl") is not None or any(Path("/usr/lib/postgresql").glob("*/bin/pg_ctl"))


@dataclass(frozen=True)
class Postgres:
    socket_dir: Path

    def url(self, database: str = "optuna") -> str:
        """SQLAlchemy URL (Optuna storage, MLflow backend store) of ``database`` on this server."""
        return f"postgresql+psycopg2://aerorom@/{database}?host={self.socket_dir}"


@pytest.fixture(scope="session")
def postgres():
    if not _postgres_available():
        _missing("PostgreSQL is not installed (apt-get install postgresql)")
    try:
        import psycopg2  # noqa: F401  (the driver behind postgresql+psycopg2:// URLs)
    except ImportError:
        _missing("psycopg2 is not installed (pip install psycopg2-binary)")
    # directly under /tmp: the server's user must reach it (pytest's tmp dirs are private to root)
    socket_dir = Path(tempfile.mkdtemp(prefix="aerorom-pg-", dir="/tmp"))
    try:
        _service("postgres-start", str(socket_dir), timeout=120)
        yield Postgres(socket_dir)
    finally:
        try:
            _service("postgres-stop", str(socket_dir), timeout=60)
        finally:
            shutil.rmtree(socket_dir, ignore_errors=True)


@dataclass(frozen=True)
class MlflowServer:
    uri: str  # http://127.0.0.1:PORT
    artifacts: Path  # where the server keeps what clients upload


@pytest.fixture(scope="session")
def mlflow_server(postgres):
    home = Path(tempfile.mkdtemp(prefix="aerorom-mlflow-server-"))
    try:
        uri = _service("mlflow-start", str(home), postgres.url("mlflow"), timeout=180)
        assert uri.startswith("http://127.0.0.1:"), uri
        yield MlflowServer(uri, home / "artifacts")
    finally:
        try:
            _service("mlflow-stop", str(home), timeout=60)
        finally:
            shutil.rmtree(home, ignore_errors=True)
