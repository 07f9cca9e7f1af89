"""Annotators and their sign-in tokens; the gold pairs' rows (their rules and annotator quality are
``evalapp.arena.quality``'s).

Why hashed: a sign-in link is a bearer credential. Only its SHA-256 is stored, so a copy of the
database does not let anyone sign in; a token of 32 random bytes needs no slow hash (there is
nothing to brute-force), and the unique index on ``token_hash`` makes a lookup one index probe.
"""
from __future__ import annotations

import hashlib
import secrets
from typing import Optional

from sqlalchemy import func, select
from sqlalchemy.exc import IntegrityError
from sqlalchemy.orm import aliased

from ..errors import Conflict, InvalidInput, NotFound
from ..names import check_name
from .db import Database
from .models import Agent, Annotator, GoldPair, Judgment, Video

__all__ = ["AnnotatorExists", "InvalidAnnotator", "NoSuchAnnotator", "hash_token", "create_annotator", "new_token",
           "find_by_token", "get_annotator", "list_annotators", "set_excluded", "video_tasks", "gold_pair_id",
           "insert_gold_pair", "list_gold_pairs"]


class AnnotatorExists(Conflict, ValueError):
    """An annotator with this name is already registered."""


class InvalidAnnotator(InvalidInput, ValueError):
    """A name an annotator cannot have."""


class NoSuchAnnotator(NotFound, LookupError):
    """No annotator has this name or id (or, where an admin is asked for, it is not one)."""


def hash_token(token: str) -> str:
    return hashlib.sha256(token.encode("utf-8")).hexdigest()


def create_annotator(db: Database, name: str, is_admin: bool = False) -> tuple[Annotator, str]:
    """Register ``name``; return the row and the plain sign-in token (shown once, never stored)."""
    name = (name or "").strip()
    if not name:
        raise InvalidAnnotator("an annotator needs a non-empty name")
    if len(name) > 120:
        raise InvalidAnnotator("an annotator's name is at most 120 characters")
    check_name("annotator", name, InvalidAnnotator)
    token = secrets.token_urlsafe(32)
    try:
        with db.write() as s:
            if s.scalar(select(Annotator.id).where(Annotator.name == name)) is not None:
                raise AnnotatorExists(f"an annotator named {name!r} already exists")
            annotator = Annotator(name=name, token_hash=hash_token(token), is_admin=bool(is_admin))
            s.add(annotator)
            s.flush()
    except IntegrityError as e:  # a concurrent add of the same name (non-SQLite databases)
        raise AnnotatorExists(f"an annotator named {name!r} already exists") from e
    return annotator, token


def new_token(db: Database, name: str, admin_only: bool = False) -> tuple[Annotator, str]:
    """Give the annotator ``name`` a fresh sign-in token and return it (shown once); the old link stops working.
    For a lost link, and for `evalapp up`, which prints a working admin link on every start without adding an
    admin each time. NoSuchAnnotator if there is no such annotator (or, with ``admin_only``, it is not an admin)."""
    token = secrets.token_urlsafe(32)
    with db.write() as s:
        a = s.scalar(select(Annotator).where(Annotator.name == (name or "").strip()))
        if a is None:
            raise NoSuchAnnotator(f"there is no annotator named {name!r}")
        if admin_only and not a.is_admin:
            raise NoSuchAnnotator(f"the annotator {name!r} is not an admin")
        a.token_hash = hash_token(token)
        s.flush()
        return a, token


def find_by_token(db: Database, token: Optional[str]) -> Optional[Annotator]:
    """The annotator whose sign-in token is ``token``, or None (also for empty/absurd input)."""
    if not token or len(token) > 200:
        return None
    with db.session() as s:
        return s.scalar(select(Annotator).where(Annotator.token_hash == hash_token(token)))


def get_annotator(db: Database, annotator_id: int) -> Optional[Annotator]:
    with db.session() as s:
        return s.get(Annotator, annotator_id)


def list_annotators(db: Database) -> list[dict]:
    """Every annotator with the number of judgments made (for the admin pages)."""
    with db.session() as s:
        counts = dict(s.execute(select(Judgment.annotator_id, func.count()).group_by(Judgment.annotator_id)).all())
        rows = s.scalars(select(Annotator).order_by(Annotator.id)).all()
        return [
            {"id": a.id, "name": a.name, "is_admin": a.is_admin, "excluded": a.excluded,
             "created_at": a.created_at, "judgments": int(counts.get(a.id, 0))}
            for a in rows
        ]


def set_excluded(db: Database, annotator_id: int, excluded: bool) -> Annotator:
    """Leave this annotator's judgments out of the leaderboards (kept in the database) or take them back."""
    with db.write() as s:
        a = s.get(Annotator, annotator_id)
        if a is None:
            raise NoSuchAnnotator(f"there is no annotator {annotator_id}")
        a.excluded = bool(excluded)
        return a


# ---------------------------------------------------------------------------------------------- gold pairs

def video_tasks(db: Database, video_ids: list[int]) -> dict[int, str]:
    """video id -> its task id, for those of ``video_ids`` that exist."""
    with db.session() as s:
        return dict(s.execute(select(Video.id, Video.task_id).where(Video.id.in_(list(video_ids)))).all())


def gold_pair_id(db: Database, video_a_id: int, video_b_id: int) -> Optional[int]:
    """The gold pair of these two videos (in either order), if there is one."""
    with db.session() as s:
        return s.scalar(select(GoldPair.id).where(
            ((GoldPair.video_a_id == video_a_id) & (GoldPair.video_b_id == video_b_id))
            | ((GoldPair.video_a_id == video_b_id) & (GoldPair.video_b_id == video_a_id))))


def insert_gold_pair(db: Database, video_a_id: int, video_b_id: int, expected: str) -> int:
    with db.write() as s:
        g = GoldPair(video_a_id=video_a_id, video_b_id=video_b_id, expected=expected)
        s.add(g)
        s.flush()
        return g.id


def list_gold_pairs(db: Database) -> list[dict]:
    """Every gold pair, de-blinded (admin only): videos, their agents and programmatic levels (None where none was
    recorded), the task and the expected answer."""
    va, vb = aliased(Video), aliased(Video)
    aa, ab = aliased(Agent), aliased(Agent)
    with db.session() as s:
        rows = s.execute(
            select(GoldPair.id, GoldPair.video_a_id, GoldPair.video_b_id, GoldPair.expected, va.task_id, aa.name,
                   ab.name, va.level, vb.level).join(va, va.id == GoldPair.video_a_id)
            .join(vb, vb.id == GoldPair.video_b_id)
            .join(aa, aa.id == va.agent_id).join(ab, ab.id == vb.agent_id).order_by(GoldPair.id)).all()
    return [{"id": i, "video_a": a, "video_b": b, "expected": e, "task": t, "agent_a": na, "agent_b": nb,
             "level_a": la, "level_b": lb} for i, a, b, e, t, na, nb, la, lb in rows]
