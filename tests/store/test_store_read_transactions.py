"""How the store reads: on PostgreSQL outside any transaction (autocommit; at READ COMMITTED each statement takes its
own snapshot anyway, so a read transaction would only add a BEGIN and a ROLLBACK round trip), on SQLite inside one
deferred transaction (one WAL snapshot for the whole read). Writes keep their transaction on both."""
from __future__ import annotations

import time

from sqlalchemy import text

from evalapp.store.db import Database

# now() is the start of the transaction, statement_timestamp() the start of the statement: equal for a statement
# that runs on its own, different for a later statement inside a transaction.
ON_ITS_OWN = text("SELECT now() = statement_timestamp()")


def _second_statement_alone(conn) -> bool:
    conn.execute(text("SELECT 1"))
    time.sleep(0.02)
    return bool(conn.execute(ON_ITS_OWN).scalar())


def _commit_between_two_reads_is_not_seen(db: Database, conn) -> None:
    before = conn.execute(text("SELECT count(*) FROM t")).scalar()
    with db.write() as w:
        w.execute(text("INSERT INTO t (v) VALUES (1)"))
    assert conn.execute(text("SELECT count(*) FROM t")).scalar() == before


def test_reads_run_as_the_backend_wants_and_writes_stay_transactions(database, tmp_path):
    db = Database(database.url(tmp_path))
    try:
        with db.engine.begin() as conn:
            conn.execute(text("CREATE TABLE t (v INTEGER)"))
        if database.is_postgres:
            with db.session() as s:
                assert _second_statement_alone(s.connection())
            with db.connect() as conn:
                assert _second_statement_alone(conn)
            with db.write() as s:
                assert not _second_statement_alone(s.connection())
            with db.write(serial=False) as s:
                assert not _second_statement_alone(s.connection())
        else:
            # one snapshot per read
            with db.session() as s:
                _commit_between_two_reads_is_not_seen(db, s.connection())
            with db.connect() as conn:
                _commit_between_two_reads_is_not_seen(db, conn)
        with db.write() as w:  # and a write is all or nothing
            w.execute(text("INSERT INTO t (v) VALUES (2)"))
        with db.connect() as conn:
            assert conn.execute(text("SELECT count(*) FROM t WHERE v = 2")).scalar() == 1
    finally:
        db.dispose()
