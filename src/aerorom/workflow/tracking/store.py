"""Opening the MLflow store: a damaged SQLite file is refused before anything is written to it, several processes
creating a new store at once do not race, and a full disk is named.

- *A corrupted store was written to.* MLflow opens a SQLite file whose pages are damaged and logs into it; a file
  that is no database at all fails deep in SQLAlchemy. :func:`open_client` runs SQLite's ``quick_check`` first
  (once per store and process) and refuses either in one line.
- *Concurrent first use lost runs.* Two apps starting on a store that does not exist yet both ran MLflow's schema
  migrations and one failed. The client (whose constructor creates or upgrades the schema) is built under an
  exclusive ``fcntl.flock`` on ``<store>.lock`` beside the file, so the second waits and then finds the tables.
- *A full disk* surfaced as a SQLAlchemy ``OperationalError`` inside an ``MlflowException``;
  :func:`disk_full_named` turns it into ``OSError(ENOSPC)`` naming the store (and an artifact copy's failure
  naming the artifact folder), which the apps print as one line; MLflow's own log record of it (the whole
  SQLAlchemy traceback) is dropped, since the error is reported anyway (its chain holds the same traceback).
"""

from __future__ import annotations

import errno
import fcntl
import logging
import os
import sqlite3
from collections.abc import Iterator
from contextlib import closing, contextmanager
from pathlib import Path
from typing import Any

_SQLITE = "sqlite:///"
_SQLITE_HEADER = b"SQLite format 3\x00"
#: SQLite's message for SQLITE_FULL (a write found no space), as sqlite3 and SQLAlchemy pass it on
_SQLITE_FULL = "database or disk is full"
_clients: dict[str, tuple[int | None, Any]] = {}  # uri -> (the database file's inode, its client)


class StoreError(ValueError):
    """The MLflow store cannot be used as it is (damaged, not a database); the message names the file."""


def sqlite_path(uri: str) -> Path | None:
    """The database file of a ``sqlite:///`` tracking URI, else None (a server, PostgreSQL...)."""
    return Path(uri[len(_SQLITE) :]) if uri.startswith(_SQLITE) else None


def check_sqlite_store(db: Path) -> None:
    """Refuse a SQLite store that is not a database or fails ``PRAGMA quick_check``; a missing or empty file is
    a new store and passes."""
    if not db.exists() or db.stat().st_size == 0:
        return
    fix = "restore it from a backup, or point tracking.uri at another store"
    with open(db, "rb") as handle:
        if handle.read(len(_SQLITE_HEADER)) != _SQLITE_HEADER:
            raise StoreError(f"MLflow store {db} is not a SQLite database; {fix}")
    try:
        with closing(sqlite3.connect(f"file:{db}?mode=ro", uri=True, timeout=60)) as con:
            rows = [row[0] for row in con.execute("PRAGMA quick_check").fetchall()]
    except sqlite3.DatabaseError as exc:
        raise StoreError(f"MLflow store {db} is damaged (SQLite: {exc}); {fix}") from None
    if rows != ["ok"]:
        raise StoreError(f"MLflow store {db} is damaged (SQLite quick_check: {rows[0]}); {fix}")


@contextmanager
def store_lock(db: Path) -> Iterator[None]:
    """Exclusive lock on ``<db>.lock`` (beside the store) for the block; released when the process ends."""
    db.parent.mkdir(parents=True, exist_ok=True)
    fd = os.open(db.with_name(db.name + ".lock"), os.O_RDWR | os.O_CREAT, 0o666)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX)
        yield
    finally:
        os.close(fd)  # closing the descriptor releases the lock


class _FullDiskReportedByCaller(logging.Filter):
    """Drops MLflow's ERROR record of a full disk: the exception itself reaches the app (see the module doc)."""

    def filter(self, record: logging.LogRecord) -> bool:
        exc = record.exc_info[1] if record.exc_info else None
        return _SQLITE_FULL not in record.getMessage() and (exc is None or disk_full(exc, "") is None)


_MLFLOW_DB_LOGGER = "mlflow.store.db.utils"


def open_client(uri: str) -> Any:
    """An ``MlflowClient`` on ``uri`` (tracking and registry); a SQLite store is checked and its schema created or
    upgraded under :func:`store_lock`, once per process and database file: a Hydra multirun's jobs share the client
    (a new one verifies the schema again, ~0.15 s a job); a file replaced since (another inode) gets a new one."""
    from mlflow.tracking import MlflowClient

    db = sqlite_path(uri)
    if db is None:
        return MlflowClient(tracking_uri=uri, registry_uri=uri)
    mlflow_log = logging.getLogger(_MLFLOW_DB_LOGGER)
    if not any(isinstance(f, _FullDiskReportedByCaller) for f in mlflow_log.filters):
        mlflow_log.addFilter(_FullDiskReportedByCaller())
    inode = db.stat().st_ino if db.exists() else None
    if uri in _clients and _clients[uri][0] == inode:
        return _clients[uri][1]
    with disk_full_named(uri), store_lock(db):
        check_sqlite_store(db)
        client = MlflowClient(tracking_uri=uri, registry_uri=uri)  # creates or upgrades the schema
    _clients[uri] = (db.stat().st_ino, client)
    return client


def exception_chain(exc: BaseException) -> Iterator[BaseException]:
    """``exc`` and the exceptions it was raised from or during, each once."""
    seen: set[int] = set()
    while exc is not None and id(exc) not in seen:
        seen.add(id(exc))
        yield exc
        exc = exc.__cause__ or exc.__context__  # type: ignore[assignment]


def disk_full(exc: BaseException, store: str, artifacts: str | None = None) -> OSError | None:
    """``OSError(ENOSPC)`` naming where MLflow found no space, if that is what ``exc`` says; else None."""
    for link in exception_chain(exc):
        if isinstance(link, OSError) and link.errno == errno.ENOSPC:
            return OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), link.filename or artifacts or store)
        if _SQLITE_FULL in str(link):
            return OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(sqlite_path(store) or store))
    return None


@contextmanager
def disk_full_named(uri: str, artifacts: str | None = None) -> Iterator[None]:
    """Inside the block, MLflow failing on a full disk raises ``OSError(ENOSPC)`` naming the store or folder."""
    try:
        yield
    except Exception as exc:
        full = disk_full(exc, uri, artifacts)
        if full is None:
            raise
        raise full from exc
