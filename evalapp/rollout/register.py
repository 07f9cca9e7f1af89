"""Putting rollout videos into the store without ever leaving half a file behind.

Atomicity, in order:
1. frames are encoded into ``VIDEO_DIR/.tmp/rollout-<pid>-<id>.mp4`` (:func:`evalapp.media.writer.new_tmp_path`);
2. a journal ``.tmp/rollout-<pid>-<id>.pending`` names the final place ``<sha[:2]>/<sha>.mp4``;
3. ``os.replace`` moves the file there; 4. one write transaction inserts the video row; 5. the journal goes.
A process killed anywhere leaves only files named with its pid. :func:`clean_stray` (run at the start of
every rollout and worker) removes those of dead processes, and for a journal whose video row never
committed also the moved file, so the store holds exactly the registered videos.
"""
from __future__ import annotations

import os
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Optional

from ..arena.trajectories import stored_actions
from ..formats.trajectory import Trajectory
from ..media.probe import probe
from ..media.video_format import SERVING
from ..media.videos import sha256_file
from ..media.writer import FPS
from ..store.db import Database
from ..store.rollouts import path_in_use, record_rollout_video

_TMP_NAME = re.compile(r"^rollout-(\d+)-[0-9a-f]+\.(mp4|pending)$")


def _alive(pid: int) -> bool:
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    # a zombie (killed child not reaped yet) is dead for our purpose
    try:
        with open(f"/proc/{pid}/stat", "rb") as f:
            return f.read().split(b") ")[-1][:1] != b"Z"
    except OSError:
        return True


def clean_stray(db: Database, video_dir: str | Path) -> list[str]:
    """Remove what killed rollouts left behind: their temp files, and moved files whose row never committed.
    Returns the paths removed (relative to ``video_dir``)."""
    video_dir = Path(video_dir)
    d = video_dir / ".tmp"
    removed = []
    if not d.is_dir():
        return removed
    for f in sorted(d.iterdir()):
        m = _TMP_NAME.match(f.name)
        if not m or _alive(int(m.group(1))):
            continue
        if m.group(2) == "pending":
            try:
                rel = f.read_text().strip()
            except OSError:
                rel = ""
            if rel and re.fullmatch(r"[0-9a-f]{2}/[0-9a-f]{64}\.mp4", rel):
                target = video_dir / rel
                if not path_in_use(db, rel) and target.exists():
                    target.unlink()
                    removed.append(rel)
        f.unlink(missing_ok=True)
        removed.append(str(f.relative_to(video_dir)))
    return removed


@dataclass(frozen=True)
class Registered:
    video_id: int
    path: str
    action: str  # "created" | "replaced" | "updated"


def register_video(db: Database, video_dir: str | Path, tmp: Path, agent: str, agent_kind: str, task: str, seed: int,
                   episode: int, level: Optional[int], success: Optional[bool], frames: int, size: tuple[int, int],
                   force: bool = False, fps: int = FPS, trajectory: Optional[Trajectory] = None) -> Registered:
    """Move ``tmp`` (written by :class:`VideoWriter` at the serving size) into the content-addressed store and
    insert its video row (origin "rollout") with the actions that made it (``trajectory``, in the same
    transaction). ``size`` is the size the world was rendered at (not recorded: the file is in the serving
    format).

    With ``force``, an earlier rollout video of the same agent/task/seed/episode is replaced (its row
    deleted, unless annotators were already served it: then it stays, so judgments keep what they saw).
    """
    video_dir = Path(video_dir)
    info = probe(tmp, decode_all=False)  # it opens, its first frame decodes, it is H.264 yuv420p
    if info.codec != "h264" or info.frames != frames or (info.width, info.height) != SERVING.size:
        raise RuntimeError(f"rollout video {tmp.name}: expected {frames} H.264 frames of {SERVING.width}x"
                           f"{SERVING.height}, found {info.frames} {info.codec} {info.width}x{info.height}")
    sha = sha256_file(tmp)
    rel = f"{sha[:2]}/{sha}.mp4"
    journal = tmp.with_suffix(".pending")
    journal.write_text(rel)
    final = video_dir / rel
    final.parent.mkdir(parents=True, exist_ok=True)
    os.replace(tmp, final)
    row = record_rollout_video(db, sha=sha, rel=rel, agent=agent, agent_kind=agent_kind, task=task, seed=seed,
                               episode=episode, level=level, success=success, frames=frames, fps=fps,
                               size=SERVING.size, size_bytes=final.stat().st_size, force=force, fmt=SERVING.key,
                               trajectory=None if trajectory is None else stored_actions(trajectory))
    journal.unlink(missing_ok=True)
    for old_rel in row.dropped:  # a replaced video's file goes, unless another row still uses it
        if old_rel != rel and not path_in_use(db, old_rel):
            (video_dir / old_rel).unlink(missing_ok=True)
    return Registered(row.video_id, rel, row.action)
