"""Database setup: one engine per app, SQLite or PostgreSQL, tuned for concurrent judging.

Why: with pysqlite's default transaction handling, concurrent read-modify-write updates are
silently lost. SQLite here runs in WAL mode with a busy timeout, SQLAlchemy emits BEGIN itself,
and write transactions (``Database.write()``) start with ``BEGIN IMMEDIATE`` so that the write
lock is taken before anything is read.

PostgreSQL (``postgresql://`` URLs, driven by psycopg 3) runs at READ COMMITTED, where two such
transactions would interleave. ``write()`` there takes one transaction-level advisory lock
(``pg_advisory_xact_lock``) before anything is read: the same one-writer-at-a-time guarantee as
``BEGIN IMMEDIATE``, across every process and host on the database, released at commit. Readers
never wait for it (the lock is released only after the commit is visible, so ids follow commit order).
``write(serial=False)`` skips it for callers that take a narrower lock themselves: the job queue's
``SELECT ... FOR UPDATE [SKIP LOCKED]``, and pair serving and judging, which take their study's advisory
lock (``evalapp.store.judging.lock_study``). ``lock_timeout`` turns a writer stuck behind another into an error after
``BUSY_TIMEOUT_MS``, as SQLite's busy timeout does.

On SQLite, ``write()`` also takes a per-process lock (one per database URL) before ``BEGIN
IMMEDIATE``: the threads of one server then queue in Python, woken the moment the writer before them
commits, instead of in SQLite's busy handler, whose back-off sleeps (1, 2, 5, 10, 15, 20, 25 ... up to
100 ms each) ruin tail latency. Writers in other processes (``serve --processes N``, the worker, the CLI)
still meet SQLite's lock: ``BEGIN IMMEDIATE`` there is retried by :func:`_begin_immediate` every
``WRITE_POLL_S`` at most, instead of by that handler, so a writer starts within about 2 ms of the lock's
release rather than up to 25-100 ms after it, and gives up after the same ``BUSY_TIMEOUT_MS``.
Correctness never depends on either: SQLite's lock decides.
"""
from __future__ import annotations

import sqlite3
import threading
import time
from contextlib import contextmanager
from typing import Iterator

from sqlalchemy import create_engine, event, text
from sqlalchemy.engine import Connection, Engine, make_url
from sqlalchemy.exc import DataError, OperationalError, SQLAlchemyError
from sqlalchemy.orm import Session, sessionmaker

# Re-exported so that callers outside the store catch database errors without importing SQLAlchemy themselves.
DatabaseError = SQLAlchemyError
DatabaseUnavailable = OperationalError
# A value the database cannot hold (PostgreSQL: a NUL byte in text, an integer past the column's range): bad input.
ValueNotStorable = DataError

BUSY_TIMEOUT_MS = 10_000
# How often a writer blocked by another process retries BEGIN IMMEDIATE: from 0.1 ms, doubling, at most every
# 2 ms. A retry is one failed lock probe (microseconds), so polling this often costs nothing worth measuring;
# ``benchmarks/sqlite_writers.py`` prints the wait it saves against SQLite's own handler.
WRITE_POLL_S = (0.0001, 0.002)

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


# The advisory lock every serial write takes on PostgreSQL (one bigint key; advisory locks are per database).
WRITE_LOCK_KEY = 0x65766170_70777269  # the ASCII of "evappwri"
_TAKE_WRITE_LOCK = text("SELECT pg_advisory_xact_lock(:key)").bindparams(key=WRITE_LOCK_KEY)


def normalise_url(url: str) -> str:
    """``postgresql://`` and ``postgres://`` mean psycopg 3 (SQLAlchemy's default PostgreSQL driver is psycopg2,
    which is not installed); any other URL is returned as given."""
    for prefix in ("postgresql://", "postgres://"):
        if url.startswith(prefix):
            return "postgresql+psycopg://" + url[len(prefix):]
    return url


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
        options = conn.get_execution_options()
        mode = options.get("sqlite_begin", "DEFERRED")
        if mode == "IMMEDIATE":
            _begin_immediate(conn, options.get("sqlite_poll", True))
        else:
            conn.exec_driver_sql(f"BEGIN {mode}")


def _begin_immediate(conn: Connection, poll: bool = True) -> None:
    """BEGIN IMMEDIATE, retried every ``WRITE_POLL_S`` while another connection holds the write lock.

    Only the BEGIN polls (the busy timeout is 0 for it and restored at once): the statements inside the
    transaction keep SQLite's busy timeout. Once ``BUSY_TIMEOUT_MS`` has passed, or on any error but "busy", one last
    attempt goes through SQLAlchemy (still with timeout 0) so that the caller gets SQLAlchemy's
    ``OperationalError``, as from SQLite's handler.
    ``poll=False`` leaves the wait to SQLite's handler (for the benchmark that compares the two)."""
    if not poll:
        conn.exec_driver_sql("BEGIN IMMEDIATE")
        return
    raw = conn.connection.driver_connection
    raw.execute("PRAGMA busy_timeout=0")
    try:
        deadline = time.monotonic() + BUSY_TIMEOUT_MS / 1000
        delay, longest = WRITE_POLL_S
        while True:
            try:
                raw.execute("BEGIN IMMEDIATE")
                return
            except sqlite3.OperationalError as e:
                if e.sqlite_errorcode != sqlite3.SQLITE_BUSY or time.monotonic() + delay > deadline:
                    break
            time.sleep(delay)
            delay = min(2 * delay, longest)
        conn.exec_driver_sql("BEGIN IMMEDIATE")  # at once (timeout 0): succeeds, or raises SQLAlchemy's error
    finally:
        raw.execute(f"PRAGMA busy_timeout={BUSY_TIMEOUT_MS}")


class Database:
    """Engine + session factories. ``session()`` for reads, ``write()`` for write transactions."""

    def __init__(self, url: str) -> None:
        url = normalise_url(url)
        self.url = url
        self.is_sqlite = url.startswith("sqlite")
        self.is_postgres = url.startswith("postgresql")
        if self.is_sqlite:
            kwargs = {"connect_args": {"timeout": BUSY_TIMEOUT_MS / 1000, "check_same_thread": False}}
        elif self.is_postgres:
            kwargs = {"connect_args": {"options": f"-c lock_timeout={BUSY_TIMEOUT_MS}"}}
        else:
            kwargs = {}
        self.engine = create_engine(url, **kwargs)
        if self.is_sqlite:
            _tune_sqlite(self.engine)
            write_engine = self.engine.execution_options(sqlite_begin="IMMEDIATE")
        else:
            write_engine = self.engine
        # Reads on PostgreSQL run in autocommit: at READ COMMITTED every statement takes its own snapshot whether or
        # not a transaction surrounds it, so a read transaction buys nothing and costs a BEGIN and a ROLLBACK, two
        # round trips per read (benchmarks/app.py, docs/deploy.md "Where the CPU goes"). SQLite keeps its deferred
        # read transaction: there it is one WAL snapshot for the whole read, at no extra cost.
        self.read_engine = (self.engine.execution_options(isolation_level="AUTOCOMMIT") if self.is_postgres
                            else self.engine)
        self._read = sessionmaker(bind=self.read_engine, expire_on_commit=False)
        self._write = sessionmaker(bind=write_engine, expire_on_commit=False)
        self._lock = _write_lock(url) if self.is_sqlite else None

    @contextmanager
    def session(self) -> Iterator[Session]:
        """A read session (deferred transaction, rolled back at the end)."""
        with self._read() as s:
            yield s

    @contextmanager
    def connect(self) -> Iterator[Connection]:
        """A read connection (Core), as ``session()`` reads."""
        with self.read_engine.connect() as conn:
            yield conn

    @contextmanager
    def write(self, serial: bool = True) -> Iterator[Session]:
        """A write transaction: BEGIN IMMEDIATE on SQLite (after this process's write lock), the write advisory
        lock on PostgreSQL unless ``serial=False`` (the caller row-locks what it changes); commits on success,
        rolls back on error."""
        if self._lock is None:
            with self._write() as s, s.begin():
                if serial and self.is_postgres:
                    s.execute(_TAKE_WRITE_LOCK)
                yield s
            return
        with self._lock, self._write() as s, s.begin():
            yield s

    def dispose(self) -> None:
        self.engine.dispose()
