"""Rows of the videos stored in another format than the serving one, and pointing a row at its new file.

The serving format's key is passed in (``Video.format``): the store keeps rows, :mod:`evalapp.media` knows the
formats, and :mod:`evalapp.arena.reformat` re-encodes the files.
"""
from __future__ import annotations

from typing import Optional

from sqlalchemy import func, or_, select

from .db import Database
from .models import Video

__all__ = ["count_in_other_format", "videos_in_other_format", "set_video_file"]


def _stale(fmt: str) -> object:
    return or_(Video.format.is_(None), Video.format != fmt)


def count_in_other_format(db: Database, fmt: str) -> int:
    """Stored videos whose format is not ``fmt`` (or unknown)."""
    with db.session() as s:
        return int(s.scalar(select(func.count()).select_from(Video).where(_stale(fmt))) or 0)


def videos_in_other_format(db: Database, fmt: str) -> list[tuple[int, Optional[str], str]]:
    """(id, stored path, sha256) of the videos whose format is not ``fmt``, by id."""
    with db.session() as s:
        return [tuple(r) for r in s.execute(select(Video.id, Video.path, Video.sha256).where(_stale(fmt))
                                            .order_by(Video.id))]


def set_video_file(db: Database, video_id: int, columns: dict) -> None:
    """Point video ``video_id``'s row at another stored file (``columns``: the file's, as ``StoredVideo.columns()``)."""
    with db.write() as s:
        v = s.get(Video, video_id)
        for column, value in columns.items():
            setattr(v, column, value)
