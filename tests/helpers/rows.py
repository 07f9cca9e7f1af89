"""Judgments inserted as real rows (agents, videos, study, annotators, assignments, judgments)."""
from __future__ import annotations

import secrets
from datetime import datetime, timedelta, timezone

from sqlalchemy import select

from evalapp.store.catalog import get_or_create_agent
from evalapp.store.models import Annotator, Assignment, Judgment, Study, Video


def add_video(s, agent: str, task: str, n: int = 0) -> Video:
    a = get_or_create_agent(s, agent)
    sha = secrets.token_hex(32)
    v = Video(sha256=sha, source_sha256=sha, agent_id=a.id, task_id=task, original_name=f"{agent}/{task}/{n}.mp4",
              path=f"{sha[:2]}/{sha}.mp4", frames=20, duration_s=1.0, width=64, height=48, codec="h264")
    s.add(v)
    s.flush()
    return v


def add_judgments(db, judgments, annotator: str = "ann", excluded: bool = False, study: str = "default",
                  start: datetime | None = None) -> list[int]:
    """``judgments``: (left agent, right agent, outcome, task) in judging order; returns judgment ids."""
    t0 = start or datetime(2026, 1, 1, tzinfo=timezone.utc)
    ids = []
    with db.write() as s:
        st = s.scalar(select(Study).where(Study.name == study))
        if st is None:
            st = Study(name=study)
            s.add(st)
            s.flush()
        ann = s.scalar(select(Annotator).where(Annotator.name == annotator))
        if ann is None:
            ann = Annotator(name=annotator, token_hash=secrets.token_hex(32), excluded=excluded)
            s.add(ann)
            s.flush()
        for i, (left, right, outcome, task) in enumerate(judgments):
            lv, rv = add_video(s, left, task, i), add_video(s, right, task, i)
            when = t0 + timedelta(minutes=i)
            asg = Assignment(study_id=st.id, annotator_id=ann.id, task_id=task, left_video_id=lv.id,
                             right_video_id=rv.id, left_token=secrets.token_hex(16), right_token=secrets.token_hex(16),
                             created_at=when, expires_at=when + timedelta(minutes=30))
            s.add(asg)
            s.flush()
            j = Judgment(assignment_id=asg.id, study_id=st.id, annotator_id=ann.id, outcome=outcome,
                         left_level=1 if outcome == "left" else 0, right_level=0, left_watched_ms=1000 + i,
                         right_watched_ms=900 + i, created_at=when + timedelta(seconds=30))
            s.add(j)
            s.flush()
            ids.append(j.id)
    return ids


def rename(db, model, old: str, new: str) -> None:
    """Give a stored agent/annotator/study a name the app would refuse today (data stored before the name rule)."""
    with db.write() as s:
        row = s.scalar(select(model).where(model.name == old))
        row.name = new
