"""The one clock of evalapp: aware UTC datetimes everywhere (SQLite hands naive ones back)."""
from __future__ import annotations

from datetime import datetime, time, timezone
from typing import Optional


def utcnow() -> datetime:
    """Now, as an aware UTC datetime."""
    return datetime.now(timezone.utc)


def as_utc(t: Optional[datetime]) -> Optional[datetime]:
    """``t`` as an aware UTC datetime; a naive one is read as UTC (that is how the store writes them)."""
    if t is None:
        return None
    return t.replace(tzinfo=timezone.utc) if t.tzinfo is None else t.astimezone(timezone.utc)


def day_start(now: datetime) -> datetime:
    """Midnight UTC of ``now``'s day: a daily cap counts from there."""
    return datetime.combine(now.astimezone(timezone.utc).date(), time(0), tzinfo=timezone.utc)
