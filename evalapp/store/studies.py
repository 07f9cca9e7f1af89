"""The ``study`` table: study rows in and out (the rules of what a study may be are ``evalapp.arena.studies``').

A study is returned as a :class:`StudyRow` (a named tuple of the table's columns), read through a plain Core
connection on the hot path (``study_by_name`` / ``first_active_study`` run on every ``/api/next``).
"""
from __future__ import annotations

from typing import Any, NamedTuple, Optional

from sqlalchemy import bindparam, func, select
from sqlalchemy.engine import Connection
from sqlalchemy.exc import IntegrityError

from .db import Database
from .models import Agent, Study, Task

DEFAULT_STUDY = "default"


class StudyRow(NamedTuple):
    id: int
    name: str
    agents: Optional[list[str]]
    tasks: Optional[list[str]]
    allow_ties: bool
    ask_levels: bool
    scheduler: str
    repeat_fraction: float
    gold_fraction: float
    active: bool
    created_at: Any
    public: bool = False
    participant_params: Optional[list[str]] = None
    quota: Optional[int] = None
    daily_cap: Optional[int] = None
    min_watch_s: Optional[float] = None
    min_watch_share: Optional[float] = None
    completion_code: str = ""
    completion_url: str = ""
    instructions: str = ""
    require_desktop: bool = False
    allow_both_bad: bool = False
    criteria: Optional[list[str]] = None
    ask_reason: bool = False
    length_rules: Optional[dict[str, str]] = None
    places: Optional[int] = None
    return_url: str = ""


STUDY_COLS = (Study.id, Study.name, Study.agents, Study.tasks, Study.allow_ties, Study.ask_levels, Study.scheduler,
              Study.repeat_fraction, Study.gold_fraction, Study.active, Study.created_at, Study.public,
              Study.participant_params, Study.quota, Study.daily_cap, Study.min_watch_s, Study.min_watch_share,
              Study.completion_code, Study.completion_url, Study.instructions, Study.require_desktop,
              Study.allow_both_bad, Study.criteria, Study.ask_reason, Study.length_rules, Study.places,
              Study.return_url)
_Q_STUDY_BY_NAME = select(*STUDY_COLS).where(Study.name == bindparam("name"))
_Q_FIRST_ACTIVE = select(*STUDY_COLS).where(Study.active.is_(True)).order_by(Study.id).limit(1)
_Q_ACTIVE = select(*STUDY_COLS).where(Study.active.is_(True)).order_by(Study.id)
_Q_ALL = select(*STUDY_COLS).order_by(Study.id)
_Q_COUNT = select(func.count(Study.id))


def _row(r: Any) -> Optional[StudyRow]:
    return None if r is None else StudyRow(*r)


def study_by_name(conn: Connection, name: str) -> Optional[StudyRow]:
    return _row(conn.execute(_Q_STUDY_BY_NAME, {"name": name}).first())


def first_active_study(conn: Connection) -> Optional[StudyRow]:
    return _row(conn.execute(_Q_FIRST_ACTIVE).first())


def count_studies(conn: Connection) -> int:
    return int(conn.scalar(_Q_COUNT) or 0)


def active_studies(conn: Connection) -> list[StudyRow]:
    return [StudyRow(*r) for r in conn.execute(_Q_ACTIVE)]


def all_studies(db: Database) -> list[StudyRow]:
    """Every study, oldest first."""
    with db.connect() as conn:
        return [StudyRow(*r) for r in conn.execute(_Q_ALL)]


def find_study(db: Database, name: str) -> Optional[StudyRow]:
    with db.connect() as conn:
        return study_by_name(conn, name)


def study_names(db: Database) -> list[str]:
    with db.session() as s:
        return list(s.scalars(select(Study.name)))


def study_id(db: Database, name: str) -> Optional[int]:
    with db.session() as s:
        return s.scalar(select(Study.id).where(Study.name == name))


def agent_name_set(db: Database) -> set[str]:
    with db.session() as s:
        return set(s.scalars(select(Agent.name)))


def task_ids_and_groups(db: Database) -> list[tuple[str, str]]:
    """(task id, group) of every task, by id."""
    with db.session() as s:
        return [(r.id, r.group) for r in s.execute(select(Task.id, Task.group).order_by(Task.id))]


def create_default_study(db: Database) -> tuple[StudyRow, bool]:
    """The study called ``default`` (all agents, all tasks, forced choice, uniform pairs) and whether it was created."""
    found = find_study(db, DEFAULT_STUDY)
    if found is not None:
        return found, False
    try:
        with db.write() as s:
            if s.scalar(select(Study.id).where(Study.name == DEFAULT_STUDY)) is not None:
                created = False
            else:
                s.add(Study(name=DEFAULT_STUDY, agents=None, tasks=None, allow_ties=False, ask_levels=False,
                            scheduler="uniform", repeat_fraction=0.0, gold_fraction=0.0, active=True))
                created = True
    except IntegrityError:  # created concurrently
        created = False
    return find_study(db, DEFAULT_STUDY), created


def ensure_default_study(db: Database) -> StudyRow:
    """The study called ``default``, created if missing."""
    return create_default_study(db)[0]


def insert_study(db: Database, values: dict[str, Any]) -> Optional[StudyRow]:
    """A new study row with ``values`` (already checked); None if a study of that name exists."""
    try:
        with db.write() as s:
            if s.scalar(select(Study.id).where(Study.name == values["name"])) is not None:
                return None
            s.add(Study(**values))
    except IntegrityError:  # created concurrently (databases without BEGIN IMMEDIATE)
        return None
    return find_study(db, values["name"])


def save_study(db: Database, name: str, values: dict[str, Any]) -> StudyRow:
    """Overwrite the given columns of study ``name`` (already checked); returns it."""
    with db.write() as s:
        st = s.scalar(select(Study).where(Study.name == name))
        for k, v in values.items():
            setattr(st, k, v)
    return find_study(db, name)
