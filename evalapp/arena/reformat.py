"""Bring stored videos that are not in the serving format (rows made before it existed, or in an older one) into it.

Only rows in :data:`~evalapp.media.video_format.SERVING` are ever served (blinding: no byte but the pictures may tell agents
apart), so an instance upgraded past the format migration serves nothing it stored before until its videos are
re-encoded. Each video is re-encoded from its stored file, and its row points at the new file; its id, agent,
task, world seed, level and judgments stay as they were. A file outside the limits is named and left unserved.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Optional

from ..media.probe import VideoError
from ..media.video_format import SERVING
from ..media.videos import store_video, video_path
from ..store.db import Database
from ..store.reformat import count_in_other_format, set_video_file, videos_in_other_format

__all__ = ["ReformatReport", "unformatted_count", "reformat_videos"]


@dataclass
class ReformatReport:
    done: list[tuple[int, str]] = field(default_factory=list)  # (video id, "old path -> new path")
    failed: list[tuple[int, str]] = field(default_factory=list)  # (video id, why)

    def summary(self) -> str:
        lines = [f"re-encoded {len(self.done)} videos into {SERVING.describe()}"
                 + (f"; {len(self.failed)} left unserved" if self.failed else "")]
        lines += [f"  video {vid}: NOT re-encoded: {why}" for vid, why in self.failed]
        return "\n".join(lines)


def unformatted_count(db: Database) -> int:
    """Stored videos that are not in the serving format (and so are not served)."""
    return count_in_other_format(db, SERVING.key)


def reformat_videos(db: Database, video_dir: str | Path,
                    progress: Optional[Callable[[str], None]] = None) -> ReformatReport:
    """Re-encode every video not in the serving format; a row changes only once its new file is in the store."""
    video_dir = Path(video_dir)
    report = ReformatReport()
    for vid, path, sha in videos_in_other_format(db, SERVING.key):
        src = video_dir / path if path else video_path(video_dir, sha)
        try:
            if not src.is_file():
                raise VideoError(f"its stored file {src} is missing")
            stored = store_video(src, video_dir)
        except VideoError as e:
            report.failed.append((vid, str(e)))
            continue
        set_video_file(db, vid, stored.columns())
        report.done.append((vid, f"{path or src.name} -> {stored.path}"))
        if progress is not None:
            progress(f"  video {vid}: re-encoded ({stored.probe.frames} frames)")
    return report
