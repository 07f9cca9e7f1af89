"""Annotators and their sign-in tokens.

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

from .db import Database
from .models import Annotator, Judgment

__all__ = ["AnnotatorExists", "hash_token", "create_annotator", "find_by_token", "get_annotator", "list_annotators",
           "set_excluded"]


class AnnotatorExists(ValueError):
    """An annotator with this name is already registered."""


def hash_token(token: str) -> str:
    return hashlib.sha256(token.encode("utf-8")).hexdigest()


def create_annotator(db: Database, name: str, is_admin: bool = False) -> tuple[Annotator, str]:
    """Register ``name``; return the row and the plain sign-in token (shown once, never stored)."""
    name = (name or "").strip()
    if not name:
        raise ValueError("an annotator needs a non-empty name")
    if len(name) > 120:
        raise ValueError("an annotator's name is at most 120 characters")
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
            raise LookupError(f"there is no annotator {annotator_id}")
        a.excluded = bool(excluded)
        return a
