"""The SQL of crowd studies: participants (the annotator a platform's participant id opens), the counts a quota
and a daily cap are held to, and what a vote's rules need (the rules are ``evalapp.arena.crowd``'s and
``evalapp.arena.votes``').

The counts are read inside the judgment's ``BEGIN IMMEDIATE`` transaction (:func:`evalapp.store.judging.writer`), so
concurrent votes of one participant are counted one after another and a quota cannot be overshot.
"""
from __future__ import annotations

import secrets
from datetime import datetime, timedelta
from typing import Any, NamedTuple, Optional

from sqlalchemy import bindparam, func, select, update
from sqlalchemy.engine import Connection
from sqlalchemy.exc import IntegrityError
from sqlalchemy.orm import Session

from ..clock import as_utc, utcnow
from ..errors import Conflict, EvalappError, Unavailable
from .annotators import hash_token
from .db import Database
from .judging import reader
from .models import Annotator, Assignment, Judgment, Participant, Study, Video

__all__ = ["ParticipantRow", "VoteRules", "Admission", "StudyFull", "TooManyNew", "participant_of", "find_participant", "add_participant", "mark",
           "study_done", "done_since", "vote_rules", "participants_of_study", "Watch", "watches"]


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


class StudyFull(Conflict):
    """The study has all the participants its places allow (409)."""


class TooManyNew(EvalappError):
    """This client address made as many new participants as it may within the window (429)."""

    status = 429

    def __init__(self, message: str, retry_after_s: int) -> None:
        super().__init__(message)
        self.retry_after_s = retry_after_s


class Admission(NamedTuple):
    """What a new participant must fit: the study's ``places`` (None: any number), and at most ``per_address`` new
    participants from ``address_key`` within ``window_s`` (``per_address`` None: no limit)."""

    places: Optional[int] = None
    address_key: str = ""
    per_address: Optional[int] = None
    window_s: float = 600.0


NO_LIMITS = Admission()


def _admit(s: Session, study_id: int, rule: Admission) -> None:
    """Inside the participant's write: its study and address counted with every earlier participant committed
    (one writer at a time), so N concurrent first visits never make more than the places."""
    if rule.places is not None:
        taken = s.scalar(select(func.count(Participant.id)).where(Participant.study_id == study_id))
        if taken >= rule.places:
            raise StudyFull(f"this study is full: all its {rule.places} places are taken")
    if rule.per_address is not None and rule.address_key:
        since = utcnow() - timedelta(seconds=rule.window_s)
        recent = list(s.scalars(select(Participant.created_at).where(
            Participant.address_key == rule.address_key, Participant.created_at >= since)
            .order_by(Participant.created_at).limit(rule.per_address)))
        if len(recent) >= rule.per_address:
            wait = int((as_utc(recent[0]) - since).total_seconds()) + 1
            raise TooManyNew(f"too many new participants from your network address: try again in {wait} s", wait)


def add_participant(db: Database, study_id: int, participant_id: str, platform_study_id: str,
                    session_id: str, rule: Admission = NO_LIMITS) -> ParticipantRow:
    """The participant (and its annotator, named ``<participant id>@s<study id>``, with a token nobody is given)
    for this id in this study: made now, or the one a concurrent first visit made. Where an admin already gave an
    annotator that name, the participant's gets the first free ``<participant id>@s<study id>.<n>``: a named
    annotator's work is never opened by a link, and the participant is never locked out."""
    try:
        with db.write() as s:
            exists = s.scalar(select(Participant.id).where(Participant.study_id == study_id,
                                                           Participant.participant_id == participant_id))
            if exists is None:
                _admit(s, study_id, rule)
                a = Annotator(name=_free_name(s, f"{participant_id}@s{study_id}"),
                              token_hash=hash_token(secrets.token_urlsafe(32)))
                s.add(a)
                s.flush()
                s.add(Participant(study_id=study_id, annotator_id=a.id, participant_id=participant_id,
                                  platform_study_id=platform_study_id, session_id=session_id,
                                  address_key=rule.address_key))
    except IntegrityError:  # made concurrently (databases without BEGIN IMMEDIATE)
        pass
    p = find_participant(db, study_id, participant_id)
    if p is None:  # the concurrent maker failed too: say so rather than fail on nothing
        raise Unavailable("the server could not open your place in this study just now: open the link again")
    return p


def _free_name(s: Session, base: str) -> str:
    """``base``, or ``base.<n>`` with the smallest n no annotator has (read in the participant's write)."""
    taken = set(s.scalars(select(Annotator.name).where(
        (Annotator.name == base) | Annotator.name.startswith(base + ".", autoescape=True))))
    n, name = 1, base
    while name in taken:
        n += 1
        name = f"{base}.{n}"
    return name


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


def vote_rules(conn: Connection, assignment_id: int, fps: int) -> Optional[VoteRules]:
    """The rules a vote on the assignment is checked by; ``fps``: the serving frame rate, which turns a pair's
    trimmed length (frames) into the seconds to watch."""
    r = conn.execute(_Q_RULES, {"assignment": assignment_id}).first()
    if r is None:
        return None
    # a pair trimmed to a length is watched to that length; a padded side's held frames need no watching
    served = r[11] / fps if r[11] else float("inf")
    return VoteRules(r[0], r[1], r[2], r[3], r[4], bool(r[5]), r[6], bool(r[7]), as_utc(r[8]),
                     min(float(r[9] or 0), served), min(float(r[10] or 0), served))


_Q_WATCHES = (select(Judgment.assignment_id, Assignment.created_at, Judgment.created_at, Judgment.left_watched_ms,
                     Judgment.right_watched_ms, _LV.c.duration_s, _RV.c.duration_s,
                     Assignment.left_fetched_at.is_not(None), Assignment.right_fetched_at.is_not(None))
              .join(Assignment, Assignment.id == Judgment.assignment_id)
              .join(_LV, _LV.c.id == Assignment.left_video_id).join(_RV, _RV.c.id == Assignment.right_video_id)
              .where(Judgment.annotator_id == bindparam("annotator"), Judgment.study_id + 0 == bindparam("study"))
              .order_by(Judgment.id))


class Watch(NamedTuple):
    """One stored vote with what the watch rule is checked against."""

    assignment_id: int
    elapsed_ms: float  # served -> voted
    left_watched_ms: Optional[int]
    right_watched_ms: Optional[int]
    left_duration_s: float
    right_duration_s: float
    loaded: tuple[bool, bool]  # whether the browser ever asked for the left and the right video


def watches(conn: Connection, annotator_id: int, study_id: int) -> list[Watch]:
    """The annotator's votes in the study, first first."""
    return [Watch(r[0], max(0.0, (as_utc(r[2]) - as_utc(r[1])).total_seconds() * 1000), r[3], r[4],
                  float(r[5] or 0), float(r[6] or 0), (bool(r[7]), bool(r[8])))
            for r in conn.execute(_Q_WATCHES, {"annotator": annotator_id, "study": study_id})]


def participants_of_study(db: Database, study_id: int) -> list[ParticipantRow]:
    """Every participant of the study, first visit first."""
    with reader(db) as conn:
        return [_row(r) for r in conn.execute(_Q_P.where(Participant.study_id == study_id).order_by(Participant.id))]
