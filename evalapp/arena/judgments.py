"""What a valid judgment is, and recording one (the service behind ``POST /api/judgments``).

**Race-safe.** The judgment is written in one ``BEGIN IMMEDIATE`` transaction that re-reads the assignment; the
unique constraint on ``judgment.assignment_id`` backs it up on databases without SQLite's write lock. A second
POST for the same assignment returns the first judgment and stores nothing. **Blinded.** :func:`judgment_view`
carries no agent and no video id.
"""
from __future__ import annotations

from datetime import timedelta
from typing import Any, Optional

from .. import errors
from ..clock import as_utc, utcnow
from ..store import judging as sql
from ..store.db import Database
from . import votes
from .studies import StudyClosed

__all__ = ["OUTCOMES", "MAX_WATCHED_MS", "JudgingError", "NoAssignment", "NotYours", "Expired", "InvalidJudgment",
           "TooLateToUndo", "UNDO_S", "judgment_view", "submit_judgment", "undo_judgment"]

OUTCOMES = ("left", "right", "tie", "both_bad")  # both_bad: only where the study offers it; rated as a tie
MAX_WATCHED_MS = 24 * 3600 * 1000  # a day; anything above is a client bug, not a viewing time


class JudgingError(errors.EvalappError):
    """A judgment an annotator sent that cannot be stored; ``status`` is the HTTP status to answer."""


class NoAssignment(JudgingError, errors.NotFound):
    status = 404


class NotYours(JudgingError, errors.Forbidden):
    status = 403


class Expired(JudgingError, errors.Gone):
    status = 410


class InvalidJudgment(JudgingError, errors.InvalidInput):
    status = 400


UNDO_S = 10.0  # how long after a vote its Undo is offered (the page shows the button as long)
UNDO_SLACK_S = 5.0  # a click at the last moment, a slow network


class TooLateToUndo(JudgingError, errors.Conflict):
    """The vote is older than the undo window, or there is no vote to undo."""


def _own_row(conn: Any, assignment_id: int, annotator_id: int) -> Any:
    """The assignment's row as judging reads it (``sql.submit_row``), when it exists and is this annotator's."""
    row = sql.submit_row(conn, assignment_id)
    if row is None:
        raise NoAssignment(f"there is no assignment {assignment_id}")
    if row.annotator_id != annotator_id:
        raise NotYours(f"assignment {assignment_id} was served to another annotator")
    return row


def undo_judgment(db: Database, annotator_id: int, assignment_id: int, ttl_s: float = 1800.0) -> dict[str, Any]:
    """Take back the annotator's vote on ``assignment_id`` within :data:`UNDO_S` of casting it: the judgment is
    deleted and the assignment stays open (for ``ttl_s`` more), so the next vote on it is the one stored. Never two
    judgments of one pair: the export shows the final answer. Returns ``{"assignment", "undone", "done"}``."""
    now = utcnow()
    with sql.writer(db, serial=False) as conn:
        row = _own_row(conn, assignment_id, annotator_id)
        if row.judgment is None:
            raise TooLateToUndo(f"assignment {assignment_id} has no vote to undo")
        age = (now - as_utc(row.judgment.created_at)).total_seconds()
        if age > UNDO_S + UNDO_SLACK_S:
            raise TooLateToUndo(f"a vote can be undone for {UNDO_S:g} s; this one was cast {age:.0f} s ago")
        sql.lock_study(conn, row.study_id, "judging")
        sql.undo_judgment_row(conn, assignment_id, annotator_id, now,
                              max(as_utc(row.expires_at), now + timedelta(seconds=ttl_s)))
        return {"assignment": assignment_id, "undone": True, "done": sql.count_done(conn, annotator_id, row.study_id)}


def judgment_view(j: sql.JudgmentValues) -> dict[str, Any]:
    """A stored judgment as its annotator may see it (no agents, no video ids)."""
    created = as_utc(j.created_at)
    return {
        "id": j.id, "assignment": j.assignment_id, "outcome": j.outcome,
        "levels": {"left": j.left_level, "right": j.right_level},
        "watched_ms": {"left": j.left_watched_ms, "right": j.right_watched_ms},
        "criteria": j.criteria, "reason": j.reason,
        "created_at": created.isoformat() if created else None,
    }


def _check_level(side: str, value: Any, n_levels: int) -> Optional[int]:
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, int):
        raise InvalidJudgment(f"levels.{side} must be an integer rubric level, not {type(value).__name__}")
    if not 0 <= value < n_levels:
        raise InvalidJudgment(f"levels.{side} must be between 0 and {n_levels - 1} (this task's rubric has "
                              f"{n_levels} levels), got {value}")
    return value


def _check_watched(side: str, value: Any) -> Optional[int]:
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, float)) or value != value:
        raise InvalidJudgment(f"watched_ms.{side} must be a number of milliseconds")
    if not 0 <= value <= MAX_WATCHED_MS:
        raise InvalidJudgment(f"watched_ms.{side} must be between 0 and {MAX_WATCHED_MS}, got {value}")
    return int(value)


def _check(row: sql.SubmitRow, assignment_id: int, outcome: str, levels: dict[str, Any],
           watched_ms: dict[str, Any]) -> dict[str, Any]:
    """The judgment's values, if the study and the task's rubric allow them (else :class:`InvalidJudgment`)."""
    if not row.open_to_annotator:
        raise StudyClosed(f"the study of assignment {assignment_id} was closed: this pair can no longer be judged; "
                          "thank you")
    expires_at = as_utc(row.expires_at)
    if expires_at <= utcnow():
        raise Expired(f"assignment {assignment_id} expired at {expires_at.isoformat()}; "
                      "fetch a new pair from /api/next")
    if outcome == "tie" and not row.allow_ties:
        raise InvalidJudgment("this study is forced choice: the outcome must be left or right")
    n_levels = len(row.rubric or [])
    left_level = _check_level("left", levels.get("left"), n_levels)
    right_level = _check_level("right", levels.get("right"), n_levels)
    if row.ask_levels and (left_level is None or right_level is None):
        raise InvalidJudgment("this study asks for the rubric level each video reached: "
                              "send levels.left and levels.right")
    return dict(assignment_id=assignment_id, study_id=row.study_id, annotator_id=row.annotator_id, outcome=outcome,
                left_level=left_level, right_level=right_level,
                left_watched_ms=_check_watched("left", watched_ms.get("left")),
                right_watched_ms=_check_watched("right", watched_ms.get("right")), created_at=utcnow())


def submit_judgment(db: Database, annotator_id: int, assignment_id: int, outcome: str,
                    levels: Optional[dict[str, Any]] = None,
                    watched_ms: Optional[dict[str, Any]] = None, criteria: Any = None,
                    reason: Any = None) -> tuple[dict[str, Any], bool]:
    """Store the annotator's answer to ``assignment_id``; return ``(judgment_view, created)``.

    ``judgment_view`` includes ``done``, the annotator's number of judgments afterwards. The same
    assignment judged again returns the first judgment with ``created=False`` and stores nothing.
    Raises :class:`NoAssignment` (no such assignment), :class:`NotYours` (served to someone else),
    :class:`Expired` (past its expiry, unanswered), :class:`InvalidJudgment` (a value the study or
    the task's rubric does not allow), or one of :mod:`evalapp.arena.votes`' (not earned yet, quota or daily cap
    met, criteria or reason the study does not take).
    """
    if outcome not in OUTCOMES:
        raise InvalidJudgment(f"outcome must be one of {', '.join(OUTCOMES)}, got {outcome!r}")
    try:
        # On PostgreSQL the study's judging lock instead of the global write lock (evalapp.store.judging.lock_study):
        # what is checked and written here is the study's. A retry racing this one loses on the unique assignment_id.
        with sql.writer(db, serial=False) as conn:
            row = _own_row(conn, assignment_id, annotator_id)
            if row.judgment is not None:
                return dict(judgment_view(row.judgment), done=sql.count_done(conn, annotator_id, row.study_id)), False
            sql.lock_study(conn, row.study_id, "judging")  # before the quota and cap are counted
            values = _check(row, assignment_id, outcome, levels or {}, watched_ms or {})
            values.update(votes.check_vote(
                conn, assignment_id, annotator_id, outcome,
                {"left": values["left_watched_ms"], "right": values["right_watched_ms"]}, criteria, reason,
                values["created_at"]))
            jid = sql.insert_judgment(conn, **values)
            view = judgment_view(sql.JudgmentValues(jid, assignment_id, outcome, values["left_level"],
                                                    values["right_level"], values["left_watched_ms"],
                                                    values["right_watched_ms"], values["created_at"],
                                                    values["criteria"], values["reason"]))
            return dict(view, done=sql.count_done(conn, annotator_id, row.study_id)), True
    except sql.Duplicate:  # lost a race on the unique assignment_id (databases without BEGIN IMMEDIATE)
        with sql.reader(db) as conn:
            existing = sql.judgment_of(conn, assignment_id)
            if existing is None:
                raise
            study_id = sql.submit_row(conn, assignment_id).study_id
            return dict(judgment_view(existing), done=sql.count_done(conn, annotator_id, study_id)), False
