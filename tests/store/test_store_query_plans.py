"""The queries on /api/next's and /api/judgments' path stay index walks as judgments pile up.

benchmarks/app.py measures the latency at 1k and 100k stored judgments; this checks the cause it found once
(``repeat_of_id IS NULL`` made SQLite drive a repeat lookup from that index and sort the study: 117 ms p99 at
100k) cannot come back unnoticed: SQLite's plan for each per-request query, on a real database file, scans no
judgment or assignment table and builds no temporary sort.
"""
from __future__ import annotations

from datetime import datetime, timezone

import pytest
from sqlalchemy import bindparam

import evalapp.store.judging as judging

PER_REQUEST = ("_Q_HISTORY", "_Q_REPEAT_FROM", "_Q_JUDGMENT_ID_RANGE", "_Q_REPEATED_BY", "_Q_DONE", "_Q_PENDING",
               "_Q_SEEN", "_Q_CLASH", "_Q_JUDGMENT", "_Q_SUBMIT", "_Q_BY_TOKEN", "_Q_VIDEO_FILE",
               "_Q_LEFT_SINCE")
VALUES = {"after": 10, "study": 1, "from_id": 5, "annotator": 1, "original": 3, "assignment": 7, "token": "t",
          "video": 2, "a": 1, "b": 2, "now": datetime(2026, 1, 1, tzinfo=timezone.utc)}


def _plan(db, query):
    comp = query.compile(dialect=db.engine.dialect)
    args = []
    for name in comp.positiontup:
        if name in VALUES:
            value = VALUES[name]
            args.append(value.isoformat(" ") if isinstance(value, datetime) else value)
        else:
            args.append(comp.params[name])   # a literal the compiler bound (the 0 of ``study_id + 0``)
    with db.engine.connect() as conn:
        return [row[-1] for row in conn.exec_driver_sql("EXPLAIN QUERY PLAN " + str(comp), tuple(args))]


@pytest.mark.parametrize("name", PER_REQUEST)
def test_per_request_queries_walk_indexes(db, name):
    plan = _plan(db, getattr(judging, name))
    bad = [step for step in plan
           if step.startswith(("SCAN judgment", "SCAN assignment", "SCAN lv", "SCAN rv")) or "TEMP B-TREE" in step]
    assert not bad, f"{name}: {plan}"


def test_the_check_sees_a_scan(db):
    """The test above can fail: the repeat lookup written the plain way (as it once was) is caught."""
    from sqlalchemy import select

    from evalapp.store.models import Assignment, Judgment
    plain = (select(Assignment.id).join(Judgment, Judgment.assignment_id == Assignment.id)
             .where(Judgment.id >= bindparam("from_id"), Judgment.study_id + 0 == bindparam("study"),
                    Assignment.repeat_of_id.is_(None))
             .order_by(Judgment.id).limit(16))
    assert any("TEMP B-TREE" in step for step in _plan(db, plain))
