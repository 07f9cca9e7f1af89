"""The SQL of pair serving and judgments: the statements /api/next and /api/judgments run, beside the functions
that run them (the rules are ``evalapp.arena``'s).

The hot path runs statements built once with bind parameters (building a SQLAlchemy expression per request costs
more than SQLite takes to answer it), through a plain Core connection (no ORM identity map, no object loading):
:func:`reader` for reads, :func:`writer` for the short ``BEGIN IMMEDIATE`` transactions (``Database.write()``
queues this process's writers in Python first). ``tests/store/test_store_query_plans.py`` checks that every
per-request statement stays an index walk as judgments pile up.
"""
from __future__ import annotations

from contextlib import contextmanager
from datetime import datetime
from typing import Any, Iterator, NamedTuple, Optional

from sqlalchemy import and_, bindparam, func, or_, select, text, update
from sqlalchemy.engine import Connection
from sqlalchemy.exc import IntegrityError

from ..clock import utcnow
from ..errors import Conflict
from .db import Database
from .models import Agent, Annotator, Assignment, GoldPair, Judgment, Participant, Study, Task, Video

__all__ = ["Duplicate", "reader", "writer", "HistoryRow",
           "JudgmentValues", "PendingRow", "VideoRow", "TaskRow", "SubmitRow", "TokenRow"]


class Duplicate(Conflict):
    """A write broke a unique constraint (lost a race with a concurrent request)."""


@contextmanager
def reader(db: Database) -> Iterator[Connection]:
    """A plain read connection (``Database.connect``: on PostgreSQL in autocommit), the pair of :func:`writer`."""
    with db.connect() as conn:
        yield conn


@contextmanager
def writer(db: Database, serial: bool = True) -> Iterator[Connection]:
    """A write transaction's connection; a unique-constraint violation comes out as :class:`Duplicate`.
    ``serial=False``: on PostgreSQL without the global write lock, for a caller that takes its own (see
    ``Database.write``); on SQLite every write transaction is serial anyway."""
    try:
        with db.write(serial=serial) as session:
            yield session.connection()
    except IntegrityError as e:
        raise Duplicate(f"a concurrent request stored this first ({e.orig})") from e


# --------------------------------------------------------------------------- typed rows

class HistoryRow(NamedTuple):
    """A stored judgment as a scheduler's state takes it."""

    id: int
    task_id: str
    left_agent_id: int
    right_agent_id: int
    outcome: str


class PendingRow(NamedTuple):
    id: int
    task_id: str
    left_token: str
    right_token: str
    expires_at: datetime


class VideoRow(NamedTuple):
    id: int
    agent_id: int
    task_id: str
    agent_name: str
    seed: Optional[int]
    frames: int


class TaskRow(NamedTuple):
    id: str
    group: str
    title: str
    description: str
    rubric: Optional[list]


class JudgmentValues(NamedTuple):
    """A stored judgment's own columns (what its annotator may see)."""

    id: int
    assignment_id: int
    outcome: str
    left_level: Optional[int]
    right_level: Optional[int]
    left_watched_ms: Optional[int]
    right_watched_ms: Optional[int]
    created_at: datetime
    criteria: Optional[dict] = None
    reason: Optional[str] = None


class SubmitRow(NamedTuple):
    """An assignment with what judging it needs: owner, study protocol, task rubric, and its judgment if any."""

    annotator_id: int
    study_id: int
    expires_at: datetime
    allow_ties: bool
    ask_levels: bool
    rubric: Optional[list]
    judgment: Optional[JudgmentValues]
    open_to_annotator: bool = True  # the study is open, and public where the annotator is its participant


class TokenRow(NamedTuple):
    annotator_id: int
    left_token: str
    left_video_id: int
    right_video_id: int
    created_at: datetime
    frames: Optional[int] = None  # the length both videos are served at (None: each as stored)


# --------------------------------------------------------------------------- prepared statements

_Q_TASKS = select(Task.id, Task.group, Task.title, Task.description, Task.rubric)
_Q_STAMP = select(select(func.count(Video.id)).scalar_subquery(), select(func.max(Video.id)).scalar_subquery(),
                 select(func.count(Task.id)).scalar_subquery(), select(func.max(Task.updated_at)).scalar_subquery())
# ``study_id + 0``: count along the annotator's judgments, not the whole study's index
_Q_DONE_IN_STUDY = select(func.count(Judgment.id)).where(Judgment.annotator_id == bindparam("annotator"),
                                                         Judgment.study_id + 0 == bindparam("study"))
# the same stamp and the annotator's done count in the study in one round trip
_Q_STAMP_DONE = select(*_Q_STAMP.selected_columns, _Q_DONE_IN_STUDY.scalar_subquery())
_LV, _RV = Video.__table__.alias("lv"), Video.__table__.alias("rv")
# ``study_id + 0``: walk the judgment primary key from ``after`` instead of the whole study's index.
_Q_HISTORY = (
    select(Judgment.id, Assignment.task_id, _LV.c.agent_id, _RV.c.agent_id, Judgment.outcome)
    .join(Assignment, Assignment.id == Judgment.assignment_id)
    .join(_LV, _LV.c.id == Assignment.left_video_id).join(_RV, _RV.c.id == Assignment.right_video_id)
    .join(Annotator, Annotator.id == Judgment.annotator_id)
    .where(Judgment.id > bindparam("after"), Judgment.study_id + 0 == bindparam("study"),
           Annotator.excluded.is_(False))
    .order_by(Judgment.id)
)
# counterbalancing: how often each agent was on the left against each other agent, per study, up to an
# assignment id. Repeats are left out: their sides are the original's swapped on purpose, not a choice.
_Q_LEFT_COUNTS = (
    select(_LV.c.agent_id, _RV.c.agent_id, func.count(Assignment.id))
    .join(_LV, _LV.c.id == Assignment.left_video_id).join(_RV, _RV.c.id == Assignment.right_video_id)
    .where(Assignment.study_id == bindparam("study"), Assignment.id <= bindparam("upto"),
           Assignment.repeat_of_id.is_(None))
    .group_by(_LV.c.agent_id, _RV.c.agent_id)
)
_Q_LAST_ASSIGNMENT = select(func.max(Assignment.id)).where(Assignment.study_id == bindparam("study"))
# the same, for the assignments stored since ``after`` (by any process): a primary-key walk from ``after``
# (``study_id + 0``, ``repeat_of_id + 0``: see _Q_REPEAT_FROM)
_Q_LEFT_SINCE = (
    select(Assignment.id, _LV.c.agent_id, _RV.c.agent_id)
    .join(_LV, _LV.c.id == Assignment.left_video_id).join(_RV, _RV.c.id == Assignment.right_video_id)
    .where(Assignment.id > bindparam("after"), Assignment.study_id + 0 == bindparam("study"),
           (Assignment.repeat_of_id + 0).is_(None))
    .order_by(Assignment.id)
)
# repeats: judged, non-repeat assignments of the study from a random judgment id on (primary-key walk).
# ``repeat_of_id + 0``: with a plain ``repeat_of_id IS NULL`` SQLite drove the join from that index (every
# non-repeat assignment of every study) and sorted: 71 ms at 100k judgments instead of a 16-row walk
_Q_REPEAT_FROM = (
    select(Assignment.id, Assignment.task_id, Assignment.left_video_id, Assignment.right_video_id,
           Assignment.annotator_id)
    .join(Judgment, Judgment.assignment_id == Assignment.id)
    .where(Judgment.id >= bindparam("from_id"), Judgment.study_id + 0 == bindparam("study"),
           (Assignment.repeat_of_id + 0).is_(None))
    .order_by(Judgment.id).limit(16)
)
# two scalar subqueries: SQLite's min/max optimisation (one index probe each) needs one aggregate per SELECT;
# min and max in one SELECT scan the study's whole index
_Q_JUDGMENT_ID_RANGE = select(
    select(func.min(Judgment.id)).where(Judgment.study_id == bindparam("study")).scalar_subquery(),
    select(func.max(Judgment.id)).where(Judgment.study_id == bindparam("study")).scalar_subquery())
_Q_REPEATED_BY = select(Assignment.id).where(
    Assignment.annotator_id == bindparam("annotator"), Assignment.repeat_of_id == bindparam("original")).limit(1)
_Q_GOLD = select(GoldPair.video_a_id, GoldPair.video_b_id)
_INSERT_ASSIGNMENT = Assignment.__table__.insert()
_INSERT_JUDGMENT = Judgment.__table__.insert()
_Q_DONE = select(func.count(Judgment.id)).where(Judgment.annotator_id == bindparam("annotator"))
# Walks the annotator's assignments newest first (``ix_assignment_annotator_id`` holds the rowid, so
# this is an index walk that stops at the first hit). ``study_id + 0`` keeps SQLite from choosing
# ``ix_assignment_study_id`` instead, which would scan the whole study.
_Q_PENDING = (
    select(Assignment.id, Assignment.task_id, Assignment.left_token, Assignment.right_token, Assignment.expires_at)
    .outerjoin(Judgment, Judgment.assignment_id == Assignment.id)
    .where(Assignment.annotator_id == bindparam("annotator"), Assignment.study_id + 0 == bindparam("study"),
           Judgment.id.is_(None), Assignment.expires_at > bindparam("now", type_=Assignment.expires_at.type))
    .order_by(Assignment.id.desc()).limit(1)
)
# "Seen" is per study: a new study (another question, another protocol) may show an annotator a pair they
# judged in an earlier one. Both walk ``ix_assignment_annotator_id`` (``study_id + 0``, as above).
_Q_SEEN = select(Assignment.id, Assignment.left_video_id, Assignment.right_video_id).where(
    Assignment.annotator_id == bindparam("annotator"), Assignment.study_id + 0 == bindparam("study"),
    Assignment.id > bindparam("after"))
_Q_CLASH = select(Assignment.id).where(
    Assignment.annotator_id == bindparam("annotator"), Assignment.study_id + 0 == bindparam("study"),
    or_(and_(Assignment.left_video_id == bindparam("a"), Assignment.right_video_id == bindparam("b")),
        and_(Assignment.left_video_id == bindparam("b"), Assignment.right_video_id == bindparam("a")))).limit(1)
_JUDGMENT_COLS = (Judgment.id, Judgment.assignment_id, Judgment.outcome, Judgment.left_level, Judgment.right_level,
                  Judgment.left_watched_ms, Judgment.right_watched_ms, Judgment.created_at, Judgment.criteria,
                  Judgment.reason)
_Q_JUDGMENT = select(*_JUDGMENT_COLS).where(Judgment.assignment_id == bindparam("assignment"))
_Q_SUBMIT = (
    select(Assignment.annotator_id, Assignment.study_id, Assignment.expires_at, Study.allow_ties,
           Study.ask_levels, Task.rubric, *_JUDGMENT_COLS,
           Study.active & (Study.public | (Participant.id.is_(None))))
    .join(Study, Study.id == Assignment.study_id).join(Task, Task.id == Assignment.task_id)
    .outerjoin(Judgment, Judgment.assignment_id == Assignment.id)
    .outerjoin(Participant, Participant.annotator_id == Assignment.annotator_id)
    .where(Assignment.id == bindparam("assignment"))
)
_Q_BY_TOKEN = select(Assignment.annotator_id, Assignment.left_token, Assignment.left_video_id,
                     Assignment.right_video_id, Assignment.created_at, Assignment.frames).where(
    or_(Assignment.left_token == bindparam("token"), Assignment.right_token == bindparam("token")))
_Q_VIDEO_FILE = select(Video.sha256, Video.path, Video.frames).where(Video.id == bindparam("video"))
_Q_JUDGMENT_STAMP = select(
    select(func.count(Judgment.id)).scalar_subquery(), select(func.max(Judgment.id)).scalar_subquery(),
    select(func.count(Annotator.id)).where(Annotator.excluded.is_(True)).scalar_subquery(),
    select(func.sum(Annotator.id)).where(Annotator.excluded.is_(True)).scalar_subquery())


# --------------------------------------------------------------------------- the judgeable videos

def video_stamp(conn: Connection) -> tuple:
    """Changes whenever a video or a task is added or changed: the key of the judgeable-videos cache."""
    return tuple(conn.execute(_Q_STAMP).one())


def video_stamp_and_done(conn: Connection, annotator_id: int, study_id: int) -> tuple[tuple, int]:
    """:func:`video_stamp` and the annotator's number of judgments in the study, in one round trip."""
    *stamp, done = conn.execute(_Q_STAMP_DONE, {"annotator": annotator_id, "study": study_id}).one()
    return tuple(stamp), int(done or 0)


def judgeable_videos(conn: Connection, agents: Optional[list[str]], tasks: Optional[list[str]],
                     fmt: str) -> list[VideoRow]:
    """The videos in the serving format ``fmt`` (``Video.format``) of these agents (None: all) for these tasks
    (None: all), by id."""
    q = (select(Video.id, Video.agent_id, Video.task_id, Agent.name, Video.seed, Video.frames)
         .join(Agent, Agent.id == Video.agent_id).where(Video.format == fmt))
    if agents is not None:
        q = q.where(Agent.name.in_(list(agents)))
    if tasks is not None:
        q = q.where(Video.task_id.in_(list(tasks)))
    return [VideoRow(*r) for r in conn.execute(q.order_by(Video.id))]


def usual_frames(db: Database, task_id: str, fmt: str) -> Optional[int]:
    """The length most of the task's videos in format ``fmt`` have (the longer on a tie); None without videos."""
    q = (select(Video.frames, func.count(Video.id)).where(Video.task_id == task_id, Video.format == fmt)
         .group_by(Video.frames))
    with db.connect() as conn:
        counts = [(int(n), int(f)) for f, n in conn.execute(q) if f]
    return max(counts)[1] if counts else None


def task_rows(conn: Connection) -> list[TaskRow]:
    return [TaskRow(*r) for r in conn.execute(_Q_TASKS)]


# --------------------------------------------------------------------------- an annotator's assignments

def pending(conn: Connection, annotator_id: int, study_id: int, now: datetime) -> Optional[PendingRow]:
    """The annotator's newest unanswered, unexpired assignment in the study."""
    row = conn.execute(_Q_PENDING, {"annotator": annotator_id, "study": study_id, "now": now}).first()
    return None if row is None else PendingRow(*row)


def seen_pairs(conn: Connection, annotator_id: int, study_id: int, after: int = 0) -> list[tuple[int, int, int]]:
    """(assignment id, left video, right video) of the pairs served to the annotator in the study, with an
    assignment id above ``after`` (the ones stored since a process last looked, by any process)."""
    return [tuple(p) for p in conn.execute(_Q_SEEN, {"annotator": annotator_id, "study": study_id, "after": after})]


def clash(conn: Connection, annotator_id: int, study_id: int, a: int, b: int) -> bool:
    """Whether the pair (a, b), in either order, was already served to the annotator in the study."""
    return conn.scalar(_Q_CLASH, {"annotator": annotator_id, "study": study_id, "a": a, "b": b}) is not None


def already_repeated(conn: Connection, annotator_id: int, original: int) -> bool:
    """Whether the annotator was already served a repeat of assignment ``original``."""
    return conn.execute(_Q_REPEATED_BY, {"annotator": annotator_id, "original": original}).first() is not None


def count_done(conn: Connection, annotator_id: int, study_id: Optional[int] = None) -> int:
    """The annotator's judgments, in one study or (``study_id`` None) in all."""
    if study_id is None:
        return int(conn.scalar(_Q_DONE, {"annotator": annotator_id}) or 0)
    return int(conn.scalar(_Q_DONE_IN_STUDY, {"annotator": annotator_id, "study": study_id}) or 0)


def count_judgments(db: Database, annotator_id: int, study_id: Optional[int] = None) -> int:
    """How many judgments this annotator has made (in ``study_id``, or in all studies)."""
    with reader(db) as conn:
        return count_done(conn, annotator_id, study_id)


def insert_assignment(conn: Connection, **values: Any) -> int:
    """A new assignment row; its id."""
    return conn.execute(_INSERT_ASSIGNMENT, values).inserted_primary_key[0]


# --------------------------------------------------------------------------- a study's assignments and judgments

def left_counts(conn: Connection, study_id: int) -> tuple[dict[tuple[int, int], int], int]:
    """(left agent, right agent) -> non-repeat assignments served so in the study, and the last assignment id
    those counts include (0: none yet), read in one transaction."""
    upto = int(conn.scalar(_Q_LAST_ASSIGNMENT, {"study": study_id}) or 0)
    rows = conn.execute(_Q_LEFT_COUNTS, {"study": study_id, "upto": upto})
    return {(left, right): int(n) for left, right, n in rows}, upto


def left_since(conn: Connection, study_id: int, after: int) -> list[tuple[int, int, int]]:
    """(assignment id, left agent, right agent) of the study's non-repeat assignments with an id above ``after``."""
    return [tuple(r) for r in conn.execute(_Q_LEFT_SINCE, {"study": study_id, "after": after})]


# PostgreSQL: transaction-scoped advisory locks per study, one for serving (the choice of sides and the new
# assignment) and one for judging (the quota and daily-cap checks and the new judgment), taken instead of the
# global write lock: a study's assignments, and its judgments, are then made one at a time across every server
# process and their ids follow commit order within the study, which is what the incremental readers (left/right
# counts, scheduler history) walk. SQLite's BEGIN IMMEDIATE already serialises all writers.
_STUDY_LOCK_BASE = {"serving": 0x5EA7 << 32, "judging": 0x5EA8 << 32}


def lock_study(conn: Connection, study_id: int, what: str = "serving") -> None:
    """Hold the study's ``what`` lock ("serving" or "judging") until this write transaction ends (a no-op on SQLite,
    see above)."""
    if conn.dialect.name == "postgresql":
        conn.execute(text("SELECT pg_advisory_xact_lock(:key)"), {"key": _STUDY_LOCK_BASE[what] + study_id})


def history(db: Database, study_id: int, after: int) -> list[HistoryRow]:
    """The study's judgments with id > ``after`` (excluded annotators left out), in order."""
    with reader(db) as conn:
        return [HistoryRow(*r) for r in conn.execute(_Q_HISTORY, {"after": after, "study": study_id})]


def judgment_id_range(conn: Connection, study_id: int) -> tuple[Optional[int], Optional[int]]:
    lo, hi = conn.execute(_Q_JUDGMENT_ID_RANGE, {"study": study_id}).one()
    return lo, hi


def judged_from(conn: Connection, study_id: int, from_id: int) -> list[tuple[int, str, int, int, int]]:
    """Up to 16 judged, non-repeat assignments of the study from judgment ``from_id`` on:
    (assignment id, task id, left video, right video, annotator id)."""
    return [tuple(r) for r in conn.execute(_Q_REPEAT_FROM, {"from_id": from_id, "study": study_id})]


def gold_video_pairs(conn: Connection) -> list[tuple[int, int]]:
    return [tuple(r) for r in conn.execute(_Q_GOLD)]


def submit_row(conn: Connection, assignment_id: int) -> Optional[SubmitRow]:
    row = conn.execute(_Q_SUBMIT, {"assignment": assignment_id}).first()
    if row is None:
        return None
    judgment = JudgmentValues(*row[6:-1]) if row[6] is not None else None
    return SubmitRow(*row[:6], judgment, bool(row[-1]))


def insert_judgment(conn: Connection, **values: Any) -> int:
    """A new judgment row; its id (:class:`Duplicate` at the end of the :func:`writer` if one exists)."""
    return conn.execute(_INSERT_JUDGMENT, values).inserted_primary_key[0]


def undo_judgment_row(conn: Connection, assignment_id: int, annotator_id: int, now: datetime,
                      expires_at: datetime) -> Optional[tuple[int, datetime]]:
    """Delete the judgment of the assignment and keep the assignment open until ``expires_at`` (the caller checked
    who may); the deleted judgment's (id, created_at), or None when it had none."""
    row = conn.execute(select(Judgment.id, Judgment.created_at).where(
        Judgment.assignment_id == assignment_id, Judgment.annotator_id == annotator_id)).first()
    if row is None:
        return None
    conn.execute(Judgment.__table__.delete().where(Judgment.id == row[0]))
    conn.execute(Assignment.__table__.update().where(Assignment.id == assignment_id)
                 .values(expires_at=expires_at))
    return int(row[0]), row[1]


def judgment_of(conn: Connection, assignment_id: int) -> Optional[JudgmentValues]:
    row = conn.execute(_Q_JUDGMENT, {"assignment": assignment_id}).first()
    return None if row is None else JudgmentValues(*row)


def judgment_stamp(db: Database) -> tuple:
    """Changes whenever a judgment is stored or an annotator is (un)excluded: a cache key for leaderboards."""
    with reader(db) as conn:
        return tuple(conn.execute(_Q_JUDGMENT_STAMP).one())


# --------------------------------------------------------------------------- video tokens

def mark_fetched(db: Database, token: str, side: str) -> None:
    """Note when the annotator's browser first asked for the ``side`` video of the assignment ``token`` names."""
    col = Assignment.left_fetched_at if side == "left" else Assignment.right_fetched_at
    by = Assignment.left_token if side == "left" else Assignment.right_token
    with writer(db, serial=False) as conn:
        conn.execute(update(Assignment).where(by == token, col.is_(None)).values({col.key: utcnow()}))


def token_row(conn: Connection, token: str) -> Optional[TokenRow]:
    row = conn.execute(_Q_BY_TOKEN, {"token": token}).first()
    return None if row is None else TokenRow(*row)


def video_file(conn: Connection, video_id: int) -> Optional[tuple[str, str, int]]:
    """(sha256, path under the video store, frames) of a video."""
    row = conn.execute(_Q_VIDEO_FILE, {"video": video_id}).first()
    return None if row is None else (row[0], row[1], int(row[2] or 0))
