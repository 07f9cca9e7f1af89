"""The blinded video URLs: which file an opaque per-side token stands for, and for whom."""
from __future__ import annotations

from dataclasses import dataclass
from datetime import datetime
from pathlib import Path
from typing import Optional

from ..clock import as_utc
from ..store import judging as sql
from ..store.db import Database
from ..media.fitted import fitted_video
from ..media.videos import video_path
from .cache import serving_cache

__all__ = ["VideoFile", "video_for_token", "stored_video_path"]


@dataclass(frozen=True)
class VideoFile:
    """Where the bytes behind an opaque video token are, and what may be said about them.

    ``path`` is the stored file (``Video.path`` under the video store; older rows without it use the
    content-addressed ``<sha[:2]>/<sha>.mp4``). The file name is a content hash, never shown to anyone.
    """

    path: Path
    side: str
    served_at: datetime


def stored_video_path(db: Database, video_id: int, video_dir: str | Path) -> Optional[Path]:
    """Where stored video ``video_id``'s file is (for admins, who see which agent made it), or None."""
    with sql.reader(db) as conn:
        found = sql.video_file(conn, video_id)
    if found is None:
        return None
    sha, rel, _ = found
    path = (Path(video_dir) / rel) if rel else video_path(video_dir, sha)
    return path if path.is_file() else None


def video_for_token(db: Database, token: str, annotator_id: Optional[int], video_dir: str | Path) -> Optional[VideoFile]:
    """The file behind ``token`` if it was served to ``annotator_id``; None otherwise (the caller answers 404).

    A token never changes meaning once issued, and a browser streaming a video sends many Range requests for it:
    the answer is remembered (:attr:`ServingCache.tokens`)."""
    if not token or annotator_id is None or len(token) > 64:
        return None
    tokens = serving_cache(db).tokens
    hit = tokens.get(token)
    if hit is not None:
        return hit[1] if hit[0] == annotator_id else None
    with sql.reader(db) as conn:
        a = sql.token_row(conn, token)
        if a is None or a.annotator_id != annotator_id:
            return None
        side = "left" if a.left_token == token else "right"
        found = sql.video_file(conn, a.left_video_id if side == "left" else a.right_video_id)
    if found is None:
        return None
    sha, rel, frames = found
    path = (Path(video_dir) / rel) if rel else video_path(video_dir, sha)
    if a.frames is not None and a.frames != frames and path.is_file():  # padded or trimmed to the pair's length
        path = fitted_video(video_dir, sha, path, a.frames)
    vf = VideoFile(path, side, as_utc(a.created_at))
    sql.mark_fetched(db, token, side)  # once a process (a browser's many Range requests hit the cache below)
    tokens.put(token, (a.annotator_id, vf))
    return vf
