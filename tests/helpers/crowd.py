"""Helpers for the crowd-study tests: a public study on the web arena, participants opening its link."""
from __future__ import annotations

import json
from datetime import timedelta

from sqlalchemy import update

from tests.helpers.arena import CSRF_META

PROLIFIC = ("PROLIFIC_PID", "STUDY_ID", "SESSION_ID")


def ids(pid: str, study: str = "STUDY1", session: str | None = None) -> dict:
    return {"PROLIFIC_PID": pid, "STUDY_ID": study, "SESSION_ID": session or f"sess-{pid}"}


def crowd_study(arena, name: str = "crowd", **fields):
    """A public study (quota 3 unless given) on the arena's videos; returns its dict."""
    from evalapp.arena.studies import create_study
    fields.setdefault("quota", 3)
    return create_study(arena.db, name, public=True, **fields)


def participant(app, name: str, query: dict):
    """A test client that opened the study link with ``query``; ``.csrf`` is the page's CSRF token."""
    c = app.test_client()
    r = c.get(f"/s/{name}", query_string=query)
    assert r.status_code == 200, r.get_data(as_text=True)[-500:]
    c.csrf = CSRF_META.search(r.get_data(as_text=True)).group(1)
    return c


def vote(c, assignment: int, outcome: str = "left", **extra):
    body = {"assignment": assignment, "outcome": outcome, **extra}
    return c.post("/api/judgments", data=json.dumps(body), content_type="application/json",
                  headers={"X-CSRFToken": c.csrf})


def backdate(db, assignment_id: int, seconds: float) -> None:
    """Move the assignment's served-at time ``seconds`` into the past (time passing, without sleeping)."""
    from evalapp.store.models import Assignment
    with db.write() as s:
        a = s.get(Assignment, assignment_id)
        s.execute(update(Assignment).where(Assignment.id == assignment_id)
                  .values(created_at=a.created_at - timedelta(seconds=seconds)))
