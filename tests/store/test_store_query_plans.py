"""The queries on /api/next's and /api/judgments' path stay index walks as judgments pile up.

benchmarks/app.py measures the latency at 1k and 100k stored judgments; this checks the cause it found once
(``repeat_of_id IS NULL`` made SQLite drive a repeat lookup from that index and sort the study: 117 ms p99 at
100k) cannot come back unnoticed: SQLite's plan for each per-request query, on a real database file, scans no
judgment or assignment table and builds no temporary sort.

On PostgreSQL the planner picks a sequential scan for the few rows of a test database whatever the indexes, so
the plan is asked for with ``enable_seqscan`` and ``enable_sort`` off: it still scans or sorts only where no index
can serve the query (the planner then has no other plan), which is the property that matters at 100k judgments.
The same per-request queries must have such a plan: no ``Seq Scan`` of judgment, assignment or video, no index
scan of them without an Index Cond (a walk of the whole index), no ``Sort`` node, and a study's judgment-id range
from two index probes, not an aggregate over the study.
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
    return _pg_plan(db, query) if db.is_postgres else _sqlite_plan(db, query)


def _pg_plan(db, query):
    """The plan's nodes as ``"<node type> on <table> <alias>"``, with `` [cond]`` where an index scan has an
    Index Cond (without one it walks the whole index)."""
    comp = query.compile(dialect=db.engine.dialect)
    args = {**comp.params, **{k: v for k, v in VALUES.items() if k in comp.params}}
    with db.engine.connect() as conn:
        conn.exec_driver_sql("SET enable_seqscan = off")
        conn.exec_driver_sql("SET enable_sort = off")
        tree = conn.exec_driver_sql("EXPLAIN (FORMAT JSON) " + str(comp), args).scalar()[0]["Plan"]
    steps, todo = [], [tree]
    while todo:
        node = todo.pop()
        todo.extend(node.get("Plans", ()))
        where = f" on {node['Relation Name']} {node.get('Alias', '')}" if "Relation Name" in node else ""
        steps.append(node["Node Type"] + where.rstrip() + (" [cond]" if "Index Cond" in node else ""))
    return steps


PG_TABLES = ("judgment", "assignment", "video")
# min and max of a study's judgment ids: one index probe each (PostgreSQL's min/max rewrite, like SQLite's)
PG_NO_AGGREGATE = {"_Q_JUDGMENT_ID_RANGE"}


def _bad_steps(db, plan, name=""):
    if db.is_postgres:
        bad = []
        for step in plan:
            kind, _, rest = step.partition(" on ")
            table = rest.split(" ")[0]
            if kind == "Seq Scan" and table in PG_TABLES:
                bad.append(step)
            elif "Index" in kind and table in PG_TABLES and not step.endswith("[cond]"):
                bad.append(step)
            elif kind in ("Sort", "Incremental Sort") or (kind == "Aggregate" and name in PG_NO_AGGREGATE):
                bad.append(step)
        return bad
    return [step for step in plan
            if step.startswith(("SCAN judgment", "SCAN assignment", "SCAN lv", "SCAN rv")) or "TEMP B-TREE" in step]


def _sqlite_plan(db, query):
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
    bad = _bad_steps(db, plan, name)
    assert not bad, f"{name}: {plan}"


def test_the_check_sees_a_scan(db):
    """The test above can fail: on SQLite the repeat lookup written the plain way (as it once was) is caught; on
    PostgreSQL (which plans that one well) a lookup that no index serves: the study's judgments by outcome."""
    from sqlalchemy import select

    from evalapp.store.models import Assignment, Judgment
    if db.is_postgres:
        unindexed = (select(Judgment.id).where(Judgment.outcome == bindparam("token"))
                     .order_by(Judgment.created_at).limit(16))
        assert _bad_steps(db, _plan(db, unindexed))
        return
    plain = (select(Assignment.id).join(Judgment, Judgment.assignment_id == Assignment.id)
             .where(Judgment.id >= bindparam("from_id"), Judgment.study_id + 0 == bindparam("study"),
                    Assignment.repeat_of_id.is_(None))
             .order_by(Judgment.id).limit(16))
    assert any("TEMP B-TREE" in step for step in _plan(db, plain))
