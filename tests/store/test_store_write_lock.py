"""SQLite's write lock held by another connection (another server process, the CLI): ``Database.write()`` polls
for it, starts once it is free, gives up with the store's error after the busy timeout, and leaves the
connection's busy timeout as it was for the statements of the transaction and for later ones."""
from __future__ import annotations

import sqlite3
import threading
import time

import pytest
from sqlalchemy import text

from evalapp.store import db as dbmod
from evalapp.store.db import Database, DatabaseUnavailable


@pytest.fixture
def sqlite_db(tmp_path):
    d = Database(f"sqlite:///{tmp_path / 'w.sqlite'}")
    with d.engine.begin() as conn:
        conn.execute(text("CREATE TABLE t (id INTEGER PRIMARY KEY, v INTEGER)"))
    yield d
    d.dispose()


def hold_lock(path, seconds: float) -> tuple[threading.Thread, dict]:
    """Another connection (not this process's write lock) takes the write lock now and commits after ``seconds``."""
    other = sqlite3.connect(path, isolation_level=None, check_same_thread=False)
    other.execute("BEGIN IMMEDIATE")
    other.execute("INSERT INTO t (v) VALUES (1)")
    done = {}

    def release():
        time.sleep(seconds)
        done["at"] = time.perf_counter()
        other.execute("COMMIT")
        other.close()

    t = threading.Thread(target=release)
    t.start()
    return t, done


def db_path(d: Database) -> str:
    return d.engine.url.database


def test_a_writer_waits_for_another_connections_lock_then_starts(sqlite_db):
    t, done = hold_lock(db_path(sqlite_db), 0.3)
    t0 = time.perf_counter()
    with sqlite_db.write() as s:
        inside = s.execute(text("PRAGMA busy_timeout")).scalar()  # the session begins at its first statement
        started = time.perf_counter()
        s.execute(text("INSERT INTO t (v) VALUES (2)"))
    t.join()
    assert started >= done["at"] > t0  # it did wait, and started only after the other commit
    assert inside == dbmod.BUSY_TIMEOUT_MS  # the statements inside keep SQLite's busy timeout
    with sqlite_db.engine.connect() as conn:
        assert conn.execute(text("SELECT v FROM t ORDER BY id")).scalars().all() == [1, 2]


def test_a_writer_gives_up_after_the_busy_timeout_and_stores_nothing(sqlite_db, monkeypatch):
    monkeypatch.setattr(dbmod, "BUSY_TIMEOUT_MS", 300)
    with sqlite_db.engine.connect() as conn:  # the pool's one connection, which write() checks out again
        raw = conn.connection.driver_connection
    statements: list[str] = []
    raw.set_trace_callback(statements.append)
    t, done = hold_lock(db_path(sqlite_db), 3.0)
    t0 = time.perf_counter()
    with pytest.raises(DatabaseUnavailable, match="locked"):
        with sqlite_db.write() as s:
            s.execute(text("INSERT INTO t (v) VALUES (2)"))
    waited = time.perf_counter() - t0
    released_before_giving_up = "at" in done
    t.join()
    raw.set_trace_callback(None)
    # It gave up after its own timeout, while the other connection still held the lock (not after the whole hold);
    # wall-clock upper bounds are left to benchmarks/sqlite_writers.py, a loaded test machine stretches them.
    assert waited >= 0.29 and not released_before_giving_up
    # Not SQLite's own timeout on top: every BEGIN ran with the busy timeout 0, restored only afterwards.
    begins = [i for i, st in enumerate(statements) if st.startswith("BEGIN IMMEDIATE")]
    assert len(begins) >= 2  # it polled
    assert statements[: begins[0]] == ["PRAGMA busy_timeout=0"]
    assert set(statements[begins[0] : begins[-1] + 1]) == {"BEGIN IMMEDIATE"}
    assert statements[begins[-1] + 1 :] == ["PRAGMA busy_timeout=300"]
    with sqlite_db.engine.connect() as conn:
        assert conn.execute(text("SELECT v FROM t")).scalars().all() == [1]
        assert conn.execute(text("PRAGMA busy_timeout")).scalar() == 300  # restored on the pooled connection


def test_the_poll_schedule_starts_short_and_stays_short():
    first, longest = dbmod.WRITE_POLL_S
    assert 0 < first <= longest <= 0.002  # SQLite's handler sleeps up to 100 ms between tries


def test_sqlites_own_handler_is_still_there_when_polling_is_off(sqlite_db):
    t, done = hold_lock(db_path(sqlite_db), 0.2)
    engine = sqlite_db.engine.execution_options(sqlite_begin="IMMEDIATE", sqlite_poll=False)
    with engine.begin() as conn:
        conn.execute(text("INSERT INTO t (v) VALUES (3)"))
        started = time.perf_counter()
    t.join()
    assert started >= done["at"]
