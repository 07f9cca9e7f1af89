"""The episodes being played in one server process (:class:`PlayRegistry`): at most one unfinished episode per
player, at most ``max_sessions`` stepping at once, and the ended ones kept for their page a while."""
from __future__ import annotations

import threading
import time
from pathlib import Path
from typing import TYPE_CHECKING, Optional

from ..errors import Conflict, Forbidden, Gone, InvalidInput, Unavailable
from ..rollout.register import clean_stray
from .session import MODES, PlaySession, PlaySettings, check_task

if TYPE_CHECKING:
    from ..agents.references import References
    from ..store.db import Database

DEFAULTS = PlaySettings()


class PlayRegistry:
    """The episodes being played in this server process, by id; at most one unfinished episode per player."""

    def __init__(self, db: Database, video_dir: str | Path, references: References,
                 settings: PlaySettings = DEFAULTS):
        self.db, self.video_dir, self.references, self.settings = db, Path(video_dir), references, settings
        self._lock = threading.Lock()
        self._sessions: dict[str, PlaySession] = {}
        self._starting: set[int] = set()  # players whose world is being made
        self._cleaned = False

    def start(self, user_id: int, user_name: str, task: str, episode: int, base_seed: int = 0,
              mode: str = "video", steps: Optional[int] = None) -> PlaySession:
        check_task(task)
        if mode not in MODES:
            raise InvalidInput(f"mode must be one of {', '.join(MODES)}, got {str(mode)[:40]!r}")
        with self._lock:
            mine = self._unfinished(user_id)
            if mine is not None or user_id in self._starting:
                where = "" if mine is None else f" ({mine.task}, episode {mine.episode}, step {mine.step})"
                raise Conflict(f"you already have an unfinished episode{where}: resume it or discard it first")
            live = [s for s in self._sessions.values() if s.state in ("running", "finishing")]
            if len(live) + len(self._starting) >= self.settings.max_sessions:
                raise Unavailable(f"{len(live) + len(self._starting)} episodes are being played; this server runs "
                                  f"at most {self.settings.max_sessions} at once: try again later")
            if not self._cleaned:  # what a previous server process left half-written goes before anything new
                clean_stray(self.db, self.video_dir)
                self._cleaned = True
            self._starting.add(user_id)
        try:  # making the world takes a while: other players' requests do not wait for it
            s = PlaySession(self, user_id, user_name, task, episode, base_seed, mode, steps)
            with self._lock:
                self._sessions[s.id] = s
            return s
        finally:
            with self._lock:
                self._starting.discard(user_id)

    def _unfinished(self, user_id: int) -> Optional[PlaySession]:
        return next((s for s in self._sessions.values() if s.user_id == user_id and s.state == "running"), None)

    def unfinished(self, user_id: int) -> Optional[PlaySession]:
        with self._lock:
            return self._unfinished(user_id)

    def get(self, sid: str, user_id: int) -> PlaySession:
        s = self._sessions.get(sid)
        if s is None:
            raise Gone("no such episode here: it was lost when the server restarted (or never existed); "
                       "nothing of it was stored. Start a new one.")
        if s.user_id != user_id:
            raise Forbidden("this episode is someone else's")
        return s

    def ended(self, session: PlaySession) -> None:
        """An episode ended: what only playing needed goes now (the world, its frames, actions and encoder: several
        MiB), and of the ended episodes only the newest ``keep_ended``, for at most ``keep_ended_s``, stay for the
        page to read their result; an older one answers 410 like an episode never seen."""
        session.release()
        now = time.monotonic()
        session.ended_at = now
        with self._lock:
            ended = sorted((s for s in self._sessions.values() if s.ended_at is not None), key=lambda s: s.ended_at)
            stale = [s for s in ended if now - s.ended_at > self.settings.keep_ended_s]
            stale += [s for s in ended if s not in stale][:max(0, len(ended) - len(stale) - self.settings.keep_ended)]
            for s in stale:
                self._sessions.pop(s.id, None)

    def held(self) -> tuple[int, int]:
        """(episodes running, ended episodes still held) in this process."""
        with self._lock:
            done = sum(s.ended_at is not None for s in self._sessions.values())
            return len(self._sessions) - done, done

    def close(self) -> None:
        """Discard every unfinished episode (the server is stopping)."""
        for s in list(self._sessions.values()):
            s.discard("discarded: the server stopped; nothing was stored")
