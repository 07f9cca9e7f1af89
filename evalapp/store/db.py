"""Database setup: one engine per app, SQLite tuned for concurrent judging.

Why: with pysqlite's default transaction handling, concurrent read-modify-write updates are
silently lost. SQLite here runs in WAL mode with a busy timeout, SQLAlchemy emits BEGIN itself,
and write transactions (``Database.write()``) start with ``BEGIN IMMEDIATE`` so that the write
lock is taken before anything is read. Any other SQLAlchemy URL (PostgreSQL) works unchanged.

On SQLite, ``write()`` also takes a per-process lock (one per database URL) before ``BEGIN
IMMEDIATE``: the threads of one server then queue in Python, woken the moment the writer before them
commits, instead of in SQLite's busy handler, whose back-off sleeps (up to 100 ms) ruin tail latency.
Writers in other processes still meet SQLite's lock and busy timeout, so correctness never depends on it.
"""
from __future__ import annotations

import sqlite3
import threading
from contextlib import contextmanager
from typing import Iterator

from sqlalchemy import create_engine, event
from sqlalchemy.engine import Connection, Engine, make_url
from sqlalchemy.exc import OperationalError, SQLAlchemyError
from sqlalchemy.orm import Session, sessionmaker

# Re-exported so that callers outside the store catch database errors without importing SQLAlchemy themselves.
DatabaseError = SQLAlchemyError
DatabaseUnavailable = OperationalError

BUSY_TIMEOUT_MS = 10_000

# One lock per database URL in this process (several ``Database`` objects on one file share it).
# Re-entrant: a nested ``write()`` in one thread behaves as before (SQLite decides), it does not hang here.
_write_locks: dict[str, threading.RLock] = {}
_write_locks_guard = threading.Lock()


def safe_url(url: str) -> str:
    """The URL with any password masked (for messages)."""
    try:
        return make_url(url).render_as_string(hide_password=True)
    except Exception:  # noqa: BLE001 - a URL that does not parse is reported as such
        return "<unparseable database URL>"


def _write_lock(url: str) -> threading.RLock:
    with _write_locks_guard:
        return _write_locks.setdefault(url, threading.RLock())


def _tune_sqlite(engine: Engine) -> None:
    @event.listens_for(engine, "connect")
    def _on_connect(dbapi_conn: sqlite3.Connection, _record: object) -> None:
        dbapi_conn.isolation_level = None  # let SQLAlchemy's "begin" event emit BEGIN
        cur = dbapi_conn.cursor()
        cur.execute("PRAGMA journal_mode=WAL")
        cur.execute(f"PRAGMA busy_timeout={BUSY_TIMEOUT_MS}")
        cur.execute("PRAGMA foreign_keys=ON")
        cur.execute("PRAGMA synchronous=NORMAL")  # safe with WAL; fsync at checkpoints
        cur.close()

    @event.listens_for(engine, "begin")
    def _on_begin(conn: Connection) -> None:
        mode = conn.get_execution_options().get("sqlite_begin", "DEFERRED")
        conn.exec_driver_sql(f"BEGIN {mode}")


class Database:
    """Engine + session factories. ``session()`` for reads, ``write()`` for write transactions."""

    def __init__(self, url: str) -> None:
        self.url = url
        self.is_sqlite = url.startswith("sqlite")
        kwargs = {"connect_args": {"timeout": BUSY_TIMEOUT_MS / 1000, "check_same_thread": False}} if self.is_sqlite else {}
        self.engine = create_engine(url, **kwargs)
        if self.is_sqlite:
            _tune_sqlite(self.engine)
            write_engine = self.engine.execution_options(sqlite_begin="IMMEDIATE")
        else:
            write_engine = self.engine
        self._read = sessionmaker(bind=self.engine, expire_on_commit=False)
        self._write = sessionmaker(bind=write_engine, expire_on_commit=False)
        self._lock = _write_lock(url) if self.is_sqlite else None

    @contextmanager
    def session(self) -> Iterator[Session]:
        """A read session (deferred transaction, rolled back at the end)."""
        with self._read() as s:
            yield s

    @contextmanager
    def write(self) -> Iterator[Session]:
        """A write transaction: BEGIN IMMEDIATE on SQLite (after this process's write lock); commits on
        success, rolls back on error."""
        if self._lock is None:
            with self._write() as s, s.begin():
                yield s
            return
        with self._lock, self._write() as s, s.begin():
            yield s

    def dispose(self) -> None:
        self.engine.dispose()
