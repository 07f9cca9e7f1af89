"""Who may play the embedded world on /play: admins always, annotators only with a row an admin added."""
from __future__ import annotations

from sqlalchemy import select

from .annotators import NoSuchAnnotator
from .db import Database
from .models import Annotator, PlayPermission


def may_play(db: Database, annotator_id: int) -> bool:
    with db.session() as s:
        a = s.get(Annotator, annotator_id)
        return a is not None and (bool(a.is_admin) or s.get(PlayPermission, annotator_id) is not None)


def set_play_permission(db: Database, name: str, allowed: bool, granted_by: str = "") -> bool:
    """Allow (or stop allowing) the annotator ``name`` to play; returns whether a row changed.
    NoSuchAnnotator when no annotator has that name."""
    with db.write() as s:
        a = s.scalar(select(Annotator).where(Annotator.name == (name or "").strip()))
        if a is None:
            raise NoSuchAnnotator(f"there is no annotator named {name!r}")
        row = s.get(PlayPermission, a.id)
        if allowed and row is None:
            s.add(PlayPermission(annotator_id=a.id, granted_by=granted_by[:120]))
            return True
        if not allowed and row is not None:
            s.delete(row)
            return True
        return False


def players(db: Database) -> list[dict]:
    """Every annotator with whether they may play and why ("admin", "allowed" or "")."""
    with db.session() as s:
        allowed = set(s.scalars(select(PlayPermission.annotator_id)))
        return [{"name": a.name, "may_play": bool(a.is_admin) or a.id in allowed,
                 "why": "admin" if a.is_admin else ("allowed" if a.id in allowed else "")}
                for a in s.scalars(select(Annotator).order_by(Annotator.name))]
