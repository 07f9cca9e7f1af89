"""The SQL of crowd studies: participants (the annotator a platform's participant id opens), the counts a quota
and a daily cap are held to, and what a vote's rules need (the rules are ``evalapp.arena.crowd``'s and
``evalapp.arena.votes``').

The counts are read inside the judgment's ``BEGIN IMMEDIATE`` transaction (:func:`evalapp.store.judging.writer`), so
concurrent votes of one participant are counted one after another and a quota cannot be overshot.
"""
from __future__ import annotations

import secrets
from datetime import datetime
from typing import Any, NamedTuple, Optional

from sqlalchemy import bindparam, func, select, update
from sqlalchemy.engine import Connection
from sqlalchemy.exc import IntegrityError

from ..clock import as_utc, utcnow
from .annotators import hash_token
from .db import Database
from .judging import reader
from .models import Annotator, Assignment, Judgment, Participant, Study, Video
from .video_format import SERVING

__all__ = ["ParticipantRow", "VoteRules", "participant_of", "find_participant", "add_participant", "mark",
           "study_done", "done_since", "vote_rules", "participants_of_study"]


class ParticipantRow(NamedTuple):
    id: int
    study_id: int
    study: str
    annotator_id: int
    participant_id: str
    platform_study_id: str
    session_id: str
    generation: int
    access_open: bool
    started_at: Optional[datetime]
    completed_at: Optional[datetime]


class VoteRules(NamedTuple):
    """A study's rules for one vote, with the assignment's served-at time and its videos' lengths."""

    study_id: int
    quota: Optional[int]
    daily_cap: Optional[int]
    min_watch_s: Optional[float]
    min_watch_share: Optional[float]
    allow_both_bad: bool
    criteria: Optional[list]
    ask_reason: bool
    served_at: datetime
    left_duration_s: float
    right_duration_s: float


_P_COLS = (Participant.id, Participant.study_id, Study.name, Participant.annotator_id, Participant.participant_id,
           Participant.platform_study_id, Participant.session_id, Annotator.credential_generation,
           Annotator.disabled.is_(False) & Annotator.removed_at.is_(None), Participant.started_at,
           Participant.completed_at)
_Q_P = (select(*_P_COLS).join(Study, Study.id == Participant.study_id)
        .join(Annotator, Annotator.id == Participant.annotator_id))
_Q_OF = _Q_P.where(Participant.annotator_id == bindparam("annotator"))
_Q_FIND = _Q_P.where(Participant.study_id == bindparam("study"), Participant.participant_id == bindparam("pid"))
_Q_STUDY_DONE = select(func.count(Judgment.id)).where(
    Judgment.annotator_id == bindparam("annotator"), Judgment.study_id + 0 == bindparam("study"))
_Q_DONE_SINCE = select(func.count(Judgment.id)).where(
    Judgment.annotator_id == bindparam("annotator"), Judgment.study_id + 0 == bindparam("study"),
    Judgment.created_at >= bindparam("since", type_=Judgment.created_at.type))
_LV, _RV = Video.__table__.alias("lv"), Video.__table__.alias("rv")
_Q_RULES = (select(Study.id, Study.quota, Study.daily_cap, Study.min_watch_s, Study.min_watch_share,
                   Study.allow_both_bad, Study.criteria, Study.ask_reason, Assignment.created_at,
                   _LV.c.duration_s, _RV.c.duration_s, Assignment.frames)
            .join(Study, Study.id == Assignment.study_id)
            .join(_LV, _LV.c.id == Assignment.left_video_id).join(_RV, _RV.c.id == Assignment.right_video_id)
            .where(Assignment.id == bindparam("assignment")))


def _row(r: Any) -> Optional[ParticipantRow]:
    if r is None:
        return None
    return ParticipantRow(*r[:8], bool(r[8]), as_utc(r[9]), as_utc(r[10]))


def participant_of(db: Database, annotator_id: int) -> Optional[ParticipantRow]:
    """The participant an annotator was made for, or None for an annotator an admin added."""
    with reader(db) as conn:
        return _row(conn.execute(_Q_OF, {"annotator": annotator_id}).first())


def find_participant(db: Database, study_id: int, participant_id: str) -> Optional[ParticipantRow]:
    with reader(db) as conn:
        return _row(conn.execute(_Q_FIND, {"study": study_id, "pid": participant_id}).first())


def add_participant(db: Database, study_id: int, participant_id: str, platform_study_id: str,
                    session_id: str) -> ParticipantRow:
    """The participant (and its annotator, named ``<participant id>@s<study id>``, with a token nobody is given)
    for this id in this study: made now, or the one a concurrent first visit made."""
    try:
        with db.write() as s:
            exists = s.scalar(select(Participant.id).where(Participant.study_id == study_id,
                                                           Participant.participant_id == participant_id))
            if exists is None:
                a = Annotator(name=f"{participant_id}@s{study_id}", token_hash=hash_token(secrets.token_urlsafe(32)))
                s.add(a)
                s.flush()
                s.add(Participant(study_id=study_id, annotator_id=a.id, participant_id=participant_id,
                                  platform_study_id=platform_study_id, session_id=session_id))
    except IntegrityError:  # made concurrently (databases without BEGIN IMMEDIATE)
        pass
    return find_participant(db, study_id, participant_id)


def mark(db: Database, participant_row_id: int, what: str) -> None:
    """Record when the participant first pressed Start (``"started"``) or was shown the completion (``"completed"``)."""
    col = {"started": Participant.started_at, "completed": Participant.completed_at}[what]
    with db.write() as s:
        s.execute(update(Participant).where(Participant.id == participant_row_id, col.is_(None))
                  .values({col.key: utcnow()}))


def study_done(conn: Connection, annotator_id: int, study_id: int) -> int:
    """The annotator's judgments in the study."""
    return int(conn.scalar(_Q_STUDY_DONE, {"annotator": annotator_id, "study": study_id}) or 0)


def done_since(conn: Connection, annotator_id: int, study_id: int, since: datetime) -> int:
    """The annotator's judgments in the study stored at or after ``since``."""
    return int(conn.scalar(_Q_DONE_SINCE, {"annotator": annotator_id, "study": study_id, "since": since}) or 0)


def vote_rules(conn: Connection, assignment_id: int) -> Optional[VoteRules]:
    r = conn.execute(_Q_RULES, {"assignment": assignment_id}).first()
    if r is None:
        return None
    # a pair trimmed to a length is watched to that length; a padded side's held frames need no watching
    served = r[11] / SERVING.fps if r[11] else float("inf")
    return VoteRules(r[0], r[1], r[2], r[3], r[4], bool(r[5]), r[6], bool(r[7]), as_utc(r[8]),
                     min(float(r[9] or 0), served), min(float(r[10] or 0), served))


def participants_of_study(db: Database, study_id: int) -> list[ParticipantRow]:
    """Every participant of the study, first visit first."""
    with reader(db) as conn:
        return [_row(r) for r in conn.execute(_Q_P.where(Participant.study_id == study_id).order_by(Participant.id))]
