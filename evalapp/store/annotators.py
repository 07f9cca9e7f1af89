"""Annotators and their sign-in tokens; the gold pairs' rows (their rules and annotator quality are
``evalapp.arena.quality``'s).

Why hashed: a sign-in link is a bearer credential. Only its SHA-256 is stored, so a copy of the
database does not let anyone sign in; a token of 32 random bytes needs no slow hash (there is
nothing to brute-force), and the unique index on ``token_hash`` makes a lookup one index probe.

Access ends in one place: every change of an annotator's credentials (a new link, disabling, removing) moves
``credential_generation`` on and replaces the token hash in the same transaction, and the two lookups the web
layer makes per request (:func:`session_user`, :func:`token_user`) accept only the current generation of an
annotator who is neither disabled nor removed. Removing is a soft delete: the row stays (``removed_at``), because
assignments and judgments reference it and the exports name who judged.
"""
from __future__ import annotations

import hashlib
import secrets
from typing import NamedTuple, Optional, Union

from sqlalchemy import bindparam, func, select
from sqlalchemy.exc import IntegrityError
from sqlalchemy.orm import Session, aliased

from ..clock import utcnow
from ..errors import Conflict, InvalidInput, NotFound
from ..names import check_name
from .db import Database
from .judging import reader
from .models import Agent, Annotator, GoldPair, Judgment, Video

__all__ = ["AnnotatorExists", "InvalidAnnotator", "NoSuchAnnotator", "AccessEnded", "Credential", "hash_token",
           "create_annotator", "new_token", "disable_annotator", "enable_annotator", "remove_annotator",
           "session_user", "token_user", "find_by_token", "get_annotator", "count_annotators", "list_annotators", "access_of",
           "set_excluded", "video_tasks", "gold_pair_id", "insert_gold_pair", "list_gold_pairs"]


class AnnotatorExists(Conflict):
    """An annotator with this name is already registered."""


class InvalidAnnotator(InvalidInput):
    """A name an annotator cannot have."""


class NoSuchAnnotator(NotFound):
    """No annotator has this name or id (or, where an admin is asked for, it is not one)."""


class AccessEnded(Conflict):
    """The annotator is disabled (``enable`` gives a new link) or removed (for good), so this cannot be done."""


class Credential(NamedTuple):
    """Who a valid session cookie or token belongs to, and the credential generation it is valid for."""

    id: int
    name: str
    is_admin: bool
    generation: int


Who = Union[int, str]  # an annotator's id (the admin pages) or name (the CLI)


def hash_token(token: str) -> str:
    return hashlib.sha256(token.encode("utf-8")).hexdigest()


def create_annotator(db: Database, name: str, is_admin: bool = False) -> tuple[Annotator, str]:
    """Register ``name``; return the row and the plain sign-in token (shown once, never stored)."""
    name = (name or "").strip()
    if not name:
        raise InvalidAnnotator("an annotator needs a non-empty name")
    if len(name) > 120:
        raise InvalidAnnotator("an annotator's name is at most 120 characters")
    name = check_name("annotator", name, InvalidAnnotator)
    token = secrets.token_urlsafe(32)
    try:
        with db.write() as s:
            taken = s.scalar(select(Annotator).where(Annotator.name == name))
            if taken is not None:
                why = " (removed: the name stays with their judgments; choose another)" if taken.removed_at else ""
                raise AnnotatorExists(f"an annotator named {name!r} already exists{why}")
            annotator = Annotator(name=name, token_hash=hash_token(token), is_admin=bool(is_admin))
            s.add(annotator)
            s.flush()
    except IntegrityError as e:  # a concurrent add of the same name (non-SQLite databases)
        raise AnnotatorExists(f"an annotator named {name!r} already exists") from e
    return annotator, token


def access_of(a: Annotator) -> str:
    """"active", "disabled" or "removed"."""
    return "removed" if a.removed_at is not None else "disabled" if a.disabled else "active"


def _fetch(s: Session, who: Who) -> Annotator:
    if isinstance(who, int):
        a = s.get(Annotator, who)
        if a is None:
            raise NoSuchAnnotator(f"there is no annotator {who}")
        return a
    a = s.scalar(select(Annotator).where(Annotator.name == (who or "").strip()))
    if a is None:
        raise NoSuchAnnotator(f"there is no annotator named {who!r}")
    return a


def _next_credential(a: Annotator) -> str:
    """Move ``a`` to a new credential generation with a new token; return the token (shown once). Every cookie
    and token of the generations before stops working."""
    token = secrets.token_urlsafe(32)
    a.token_hash = hash_token(token)
    a.credential_generation = int(a.credential_generation or 0) + 1
    return token


def _refuse_ended(a: Annotator) -> None:
    if a.removed_at is not None:
        raise AccessEnded(f"the annotator {a.name!r} was removed; their judgments are kept, but they cannot sign "
                          "in again (add them under a new name)")
    if a.disabled:
        raise AccessEnded(f"the annotator {a.name!r} is disabled; `evalapp annotator enable {a.name}` gives them a "
                          "new link")


def new_token(db: Database, who: Who, admin_only: bool = False) -> tuple[Annotator, str]:
    """Give the annotator ``who`` a fresh sign-in token and return it (shown once); the old link, every session it
    opened and the old Bearer token stop working. For a lost or leaked link, and for `evalapp up`. NoSuchAnnotator
    if there is no such annotator (or, with ``admin_only``, it is not an admin); AccessEnded if disabled/removed."""
    with db.write() as s:
        a = _fetch(s, who)
        if admin_only and not a.is_admin:
            raise NoSuchAnnotator(f"the annotator {a.name!r} is not an admin")
        _refuse_ended(a)
        token = _next_credential(a)
        s.flush()
        return a, token


def disable_annotator(db: Database, who: Who) -> Annotator:
    """End the annotator's access now (every session and token) until :func:`enable_annotator`; judgments kept."""
    with db.write() as s:
        a = _fetch(s, who)
        if a.removed_at is not None:
            _refuse_ended(a)
        a.disabled = True
        _next_credential(a)  # the token is never shown: nobody holds a valid one
        s.flush()
        return a


def enable_annotator(db: Database, who: Who) -> tuple[Annotator, str]:
    """Let a disabled annotator in again, with a new link (their old one stays dead); returns the token."""
    with db.write() as s:
        a = _fetch(s, who)
        if a.removed_at is not None:
            _refuse_ended(a)
        a.disabled = False
        token = _next_credential(a)
        s.flush()
        return a, token


def remove_annotator(db: Database, who: Who) -> Annotator:
    """Remove the annotator for good: access ends now and cannot be given back. A soft delete: the row stays with
    ``removed_at`` set, so their judgments stay (in the leaderboards unless excluded, and in the exports, by name)."""
    with db.write() as s:
        a = _fetch(s, who)
        if a.removed_at is None:
            a.removed_at = utcnow()
            _next_credential(a)
        s.flush()
        return a


# Per request, so built once (see evalapp.store.judging): a primary-key or unique-index probe each.
_ACTIVE = (Annotator.disabled.is_(False)) & (Annotator.removed_at.is_(None))
_CRED_COLS = (Annotator.id, Annotator.name, Annotator.is_admin, Annotator.credential_generation)
_Q_SESSION = select(*_CRED_COLS).where(Annotator.id == bindparam("id"),
                                        Annotator.credential_generation == bindparam("generation"), _ACTIVE)
_Q_TOKEN = select(*_CRED_COLS).where(Annotator.token_hash == bindparam("token_hash"), _ACTIVE)


def session_user(db: Database, annotator_id: int, generation: int) -> Optional[Credential]:
    """The annotator a session cookie names, if it was made under their current generation and access is open."""
    with reader(db) as conn:
        row = conn.execute(_Q_SESSION, {"id": annotator_id, "generation": generation}).first()
    return None if row is None else Credential(row[0], row[1], bool(row[2]), int(row[3]))


def token_user(db: Database, token: Optional[str]) -> Optional[Credential]:
    """The annotator whose current sign-in token is ``token`` (None also for empty/absurd input or ended access)."""
    if not token or len(token) > 200:
        return None
    with reader(db) as conn:
        row = conn.execute(_Q_TOKEN, {"token_hash": hash_token(token)}).first()
    return None if row is None else Credential(row[0], row[1], bool(row[2]), int(row[3]))


def find_by_token(db: Database, token: Optional[str]) -> Optional[Annotator]:
    """The annotator whose current sign-in token is ``token``, or None (also for empty/absurd input, and for a
    disabled or removed annotator)."""
    if not token or len(token) > 200:
        return None
    with db.session() as s:
        a = s.scalar(select(Annotator).where(Annotator.token_hash == hash_token(token)))
        return a if a is not None and access_of(a) == "active" else None


def get_annotator(db: Database, annotator_id: int) -> Optional[Annotator]:
    with db.session() as s:
        return s.get(Annotator, annotator_id)


def count_annotators(db: Database) -> int:
    with db.session() as s:
        return int(s.scalar(select(func.count(Annotator.id))) or 0)


def list_annotators(db: Database, limit: Optional[int] = None, offset: int = 0,
                    ids: Optional[list[int]] = None) -> list[dict]:
    """Every annotator (removed ones too: their judgments stay), or ``limit`` of them from ``offset`` on, or those
    of ``ids``, by id, with the number of judgments made and their ``access`` ("active", "disabled", "removed"),
    for the admin pages."""
    with db.session() as s:
        q = select(Annotator).order_by(Annotator.id).offset(offset).limit(limit)
        rows = s.scalars(q.where(Annotator.id.in_(ids)) if ids is not None else q).all()
        counted = select(Judgment.annotator_id, func.count()).group_by(Judgment.annotator_id)
        if limit is not None or ids is not None:
            counted = counted.where(Judgment.annotator_id.in_([a.id for a in rows]))
        counts = dict(s.execute(counted).all())
        return [
            {"id": a.id, "name": a.name, "is_admin": a.is_admin, "excluded": a.excluded, "access": access_of(a),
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
