"""Crowd studies: a public link opens one annotator per platform participant, and a participant judges up to the
study's quota (at most its daily cap a day), then gets the completion code.

* **Who.** The link carries the platform's ids in its query (Prolific's ``PROLIFIC_PID``, ``STUDY_ID``,
  ``SESSION_ID`` unless the study names others). A participant id opens (first time: makes) its own annotator, so a
  participant never sees another's pairs or progress. Ids are checked: a malformed one is a 400; a participant id
  that comes with another platform study or session than the one it was first seen with is a 403 (knowing someone's
  participant id is not enough to open their work).
* **Gate.** Before each pair (:func:`gate`): met quota -> the completion, met daily cap -> come back tomorrow.
  The same counts are checked again inside the judgment's write transaction (:mod:`evalapp.arena.votes`), which is
  what holds them under concurrent clients.
"""
from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Any, Mapping, Optional
from urllib.parse import quote, urlencode

from .. import errors
from ..clock import day_start, utcnow
from ..store import crowd as sql
from ..store import studies as study_rows
from ..store.crowd import ParticipantRow, StudyFull, TooManyNew
from ..store.db import Database
from ..store.judging import reader
from ..store.studies import StudyRow
from .crowd_settings import PROLIFIC_PARAMS
from .serving import find_study
from .studies import NoStudy, StudyClosed

__all__ = ["StudyRow", "ParticipantRow", "StudyFull", "TooManyNew", "ID_PATTERN", "CrowdError", "Gate", "params_of", "public_link",
           "link_ids", "peek_participant", "open_participant", "gate",
           "participant_for", "vote_options", "start", "completion_for"]

ID_PATTERN = re.compile(r"[A-Za-z0-9_-]{1,64}")  # Prolific ids are 24 hex digits; MTurk's upper-case alphanumerics


class CrowdError(errors.InvalidInput):
    """A study link opened with missing or malformed ids (400)."""


class ForgedIds(errors.Forbidden):
    """A participant id that comes with another platform study or session than its own (403)."""


class NotPublic(errors.NotFound):
    """No public study of that name (404): closed, private or unknown look the same to a stranger."""


@dataclass(frozen=True)
class Gate:
    """What an annotator's next request for a pair gets: ``study`` to serve from (None: the first open one) and
    ``progress`` toward a quota, or instead the ``completion`` (quota met) or a ``capped`` message."""

    study: Optional[str]
    progress: Optional[dict[str, Any]] = None
    completion: Optional[dict[str, str]] = None
    capped: Optional[str] = None
    vote: Optional[dict[str, Any]] = None  # what the judging page asks beside the vote (:func:`vote_options`)


def params_of(st: StudyRow) -> list[str]:
    """The study's [participant, study, session] query parameter names ("" where not asked)."""
    return list(st.participant_params or PROLIFIC_PARAMS)


def _public_study(db: Database, name: str) -> StudyRow:
    st = study_rows.find_study(db, name) if isinstance(name, str) and len(name) <= 120 else None
    if st is None or not st.public or not st.active:
        raise NotPublic(f"there is no open public study called {str(name)[:120]!r}")
    return st


def public_link(db: Database, name: str, base: str) -> str:
    """The study's public link with the platform's placeholders (Prolific's ``{{%PROLIFIC_PID%}}`` form)."""
    st = study_rows.find_study(db, name)
    if st is None:
        from .studies import get_study
        get_study(db, name)  # NoStudy, with a suggestion
    if not st.public:
        raise CrowdError(f"the study {name!r} is not public: `evalapp study set {name} --public --quota N` first")
    query = urlencode({p: f"{{{{%{p}%}}}}" for p in params_of(st) if p}, safe="{}%")
    return f"{base.rstrip('/')}/s/{quote(st.name, safe='')}?{query}"


def _id(args: Mapping[str, str], param: str) -> str:
    if not param:
        return ""
    value = args.get(param)
    if value is None or value == "":
        raise CrowdError(f"this study link needs the {param} parameter in its address (from the crowd platform)")
    if not ID_PATTERN.fullmatch(value):
        raise CrowdError(f"{param} must be 1 to 64 letters, digits, '-' or '_', got {value[:40]!r}")
    return value


def link_ids(db: Database, name: str, args: Mapping[str, str]) -> tuple[StudyRow, dict[str, str]]:
    """The public study ``name`` and its link's ids from ``args`` (``{query parameter: value}``, the study's own
    parameters only), checked; nothing is made. Raises NotPublic (404), CrowdError (400)."""
    st = _public_study(db, name)
    return st, {param: _id(args, param) for param in params_of(st) if param}


def peek_participant(db: Database, name: str, args: Mapping[str, str]) -> tuple[StudyRow, Optional[ParticipantRow]]:
    """As :func:`open_participant`, but without making one: None for ids the study has not seen yet."""
    st, _ = link_ids(db, name, args)
    return st, sql.find_participant(db, st.id, _id(args, params_of(st)[0]))


def open_participant(db: Database, name: str, args: Mapping[str, str], address_key: str = "",
                     per_address: Optional[int] = None, window_s: float = 600.0) -> tuple[StudyRow, ParticipantRow]:
    """The public study ``name`` and the participant its link's ``args`` name: made on the first visit, the same one
    after (see the module doc). A new participant must fit the study's places and the limit of ``per_address`` new
    participants from ``address_key`` (a client address, hashed) within ``window_s``. Raises NotPublic (404),
    CrowdError (400), ForgedIds (403), StudyFull (409), TooManyNew (429)."""
    st, _ = link_ids(db, name, args)
    pid_param, study_param, session_param = params_of(st)
    pid, platform_study, session = _id(args, pid_param), _id(args, study_param), _id(args, session_param)
    p = sql.find_participant(db, st.id, pid) or sql.add_participant(
        db, st.id, pid, platform_study, session, sql.Admission(st.places, address_key, per_address, window_s))
    if p.platform_study_id != platform_study or p.session_id != session:
        raise ForgedIds(f"this {pid_param} was first used with another {study_param or 'study'} or "
                        f"{session_param or 'session'}: open the study from your own crowd platform link")
    if not p.access_open:
        raise errors.Forbidden("your access to this study was ended by its organisers")
    return st, p


def participant_for(db: Database, annotator_id: int) -> Optional[ParticipantRow]:
    return sql.participant_of(db, annotator_id)


def _completion(st: StudyRow) -> dict[str, str]:
    return {"code": st.completion_code or "", "url": st.completion_url or ""}


def vote_options(st: StudyRow) -> dict[str, Any]:
    """The study's extra questions and watch rule, as the judging page needs them."""
    return {"both_bad": bool(st.allow_both_bad), "criteria": list(st.criteria or []), "reason": bool(st.ask_reason),
            "min_watch_s": st.min_watch_s, "min_watch_share": st.min_watch_share}


def gate(db: Database, annotator_id: int, study: Optional[str]) -> Gate:
    """What the annotator's next ``/api/next`` answers (see :class:`Gate`). A participant judges only their own study
    (another study named is a 403). Marks a participant completed the first time the completion is given."""
    p = sql.participant_of(db, annotator_id)
    if p is not None:
        if study is not None and study != p.study:
            raise errors.Forbidden(f"your link is for the study {p.study!r}, not {study!r}")
        study = p.study
    with reader(db) as conn:
        try:
            st = find_study(db, conn, study)
            if p is not None and not st.public:
                raise StudyClosed("made private")
        except NoStudy:
            if p is None:
                raise
            raise StudyClosed("this study is closed: thank you for taking part") from None
        vote = vote_options(st)
        if not st.quota and not st.daily_cap:
            return Gate(study, vote=vote)
        done = sql.study_done(conn, annotator_id, st.id)
        today = sql.done_since(conn, annotator_id, st.id, day_start(utcnow())) if st.daily_cap else 0
        unearned = _unearned(conn, p, annotator_id, st) if st.quota and done >= st.quota else None
    progress = {"done": done, "quota": st.quota}
    if unearned is not None:
        return Gate(st.name, progress, capped=unearned, vote=vote)
    if st.quota and done >= st.quota:
        if p is not None and p.completed_at is None:
            sql.mark(db, p.id, "completed")
        return Gate(st.name, progress, completion=_completion(st), vote=vote)
    if st.daily_cap and today >= st.daily_cap:
        return Gate(st.name, progress, capped=f"You have made {today} judgments today, this study's daily limit: "
                                              "thank you! Come back tomorrow (UTC) for more.", vote=vote)
    return Gate(st.name, progress, vote=vote)


def _unearned(conn: Any, p: Optional[ParticipantRow], annotator_id: int, st: StudyRow) -> Optional[str]:
    """Why a participant who made the quota gets no completion code (a vote short of the watch rule), or None."""
    from .votes import watch_record

    if p is None or p.completed_at is not None:  # a code once shown stays shown
        return None
    short = watch_record(conn, annotator_id, st)
    if short is None:
        return None
    return (f"You made this study's {st.quota} judgments, but {short}: the completion code is only for judgments "
            "made after watching as the instructions asked. Please contact the researchers.")


def start(db: Database, p: ParticipantRow) -> None:
    """The participant pressed Start on the instructions page."""
    sql.mark(db, p.id, "started")


def completion_for(db: Database, annotator_id: int, name: str) -> tuple[StudyRow, dict[str, Any]]:
    """The participant's study and ``{"done", "quota", "code", "url"}``; the code and URL only once the quota is met
    (a 403 for anyone but the study's own participant)."""
    p = sql.participant_of(db, annotator_id)
    if p is None or p.study != name:
        raise errors.Forbidden("this page is for the study's participants: open your crowd platform link")
    st = study_rows.find_study(db, name)
    with reader(db) as conn:
        done = sql.study_done(conn, annotator_id, st.id)
        unearned = _unearned(conn, p, annotator_id, st) if st.quota and done >= st.quota else None
    met = bool(st.quota) and done >= st.quota and unearned is None
    if met and p.completed_at is None:
        sql.mark(db, p.id, "completed")
    return st, {"done": done, "quota": st.quota, "met": met, "unearned": unearned,
                **(_completion(st) if met else {"code": "", "url": ""})}
