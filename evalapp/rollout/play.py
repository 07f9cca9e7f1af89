"""A person plays one episode of a task in the embedded world: the world steps on the server, the page sends input.

A :class:`PlaySession` runs its episode on a thread of its own at 20 steps/s (the video's frame rate), each step
taking the latest input (:mod:`.play_input`), and keeps the newest frame for the page to fetch. The world is that
of episode k of the rollouts (:func:`.runner.world_seed`), so the video pairs with every agent's video of episode k.
Each frame is encoded into the rollout video writer while the episode runs; on Finish, or at the step limit, the
episode becomes one of:

* ``mode="video"``: a rollout video of agent ``HUMAN`` (same H.264 writer, programmatic level, registration and
  ``video_actions`` row as an agent's rollout, so it is judged and ranked like any agent's);
* ``mode="reference"``: the task's reference video for GROOT (:meth:`.references.References.put`), with its
  actions beside it.

Nothing half-written is ever stored: an episode left without contact pauses (the world waits for its player), can
be resumed, and is discarded (its temp file removed) when it stays abandoned; a server restart loses the episode
(its temp file is named with the dead pid, which :func:`.video.clean_stray` removes) and the page says so.
"""
from __future__ import annotations

import queue
import secrets
import threading
import time
from collections import deque
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Optional

import numpy as np

from ..errors import Conflict, EvalappError, Forbidden, Gone, InvalidInput, NotFound, Unavailable
from ..formats.trajectory import Trajectory, compact_action, sparse_rewards
from ..suggest import did_you_mean
from .agents import HUMAN
from .play_input import InputPost, LatestInput
from .runner import world_seed
from ..media.writer import FPS, VideoWriter, new_tmp_path
from .register import clean_stray, register_video

if TYPE_CHECKING:
    from ..store.db import Database
    from .references import References

MODES = ("video", "reference")
REFERENCE_FRAMES = 128  # what GROOT encodes of a reference video (references.FRAMES)
# A frame request waits for the next world step at most this long (one step and its slack), and at most this many
# are open at once on one episode: the page has one in flight, so more are a script, refused (429) without work.
# Why: each waiting request holds a server thread, and the threads are every user's (a static file waited 1.7 s
# behind 16 requests asking for a step far ahead).
FRAME_WAIT_S = 2.0 / FPS
FRAME_WAITERS = 2


class TooManyFrameRequests(EvalappError):
    """More frame requests of one episode open at once than a page makes (429)."""

    status = 429


@dataclass(frozen=True)
class PlaySettings:
    size: tuple[int, int] = (640, 360)  # the render size; a played video is stored in the serving format (640x360)
    steps: int = 600                    # the rollouts' default length: 30 s
    pause_s: float = 2.0                # no request from the page this long: the world waits
    abandon_s: float = 900.0            # paused this long: the episode is discarded
    max_sessions: int = 4               # episodes stepping at once in this server process
    keep_ended: int = 16                # ended episodes whose result the page may still read, newest kept
    keep_ended_s: float = 600.0         # ... and for at most this long after they ended
    jpeg_quality: int = 80


def check_task(task: str) -> None:
    """NotFound (with a did-you-mean) unless the embedded world implements ``task``."""
    from ..sim.tasks import SPECS, TASKS

    if task in TASKS:
        return
    if task in SPECS:
        raise InvalidInput(f"task {task!r} is a SkillForge task the embedded world does not implement yet "
                           f"(playable: {', '.join(sorted(TASKS))})")
    raise NotFound(f"unknown task {str(task)[:80]!r}{did_you_mean(str(task), list(TASKS))}")


class _Encoder:
    """The rollout writer on a thread of its own, so encoding overlaps the next world step."""

    def __init__(self, path: Path):
        self.writer = VideoWriter(path)  # the serving format, whatever size the world is rendered at
        self._q: queue.Queue = queue.Queue(maxsize=2 * FPS)
        self.error: Optional[BaseException] = None
        self._t = threading.Thread(target=self._run, name="play-encoder", daemon=True)
        self._t.start()

    def _run(self) -> None:
        while (frame := self._q.get()) is not None:
            if self.error is None:
                try:
                    self.writer.write(frame)
                except BaseException as e:  # noqa: BLE001 - reported by close()
                    self.error = e

    def write(self, frame: np.ndarray) -> None:
        self._q.put(frame)

    def close(self) -> int:
        self._q.put(None)
        self._t.join()
        if self.error is not None:
            raise self.error
        return self.writer.close()

    def abort(self) -> None:
        self._q.put(None)
        self._t.join()
        self.writer.abort()


class PlaySession:
    """One episode being played. ``state``: running | finishing | finished | discarded | failed."""

    def __init__(self, registry: PlayRegistry, user_id: int, user_name: str, task: str, episode: int,
                 base_seed: int, mode: str, steps: Optional[int] = None):
        from ..sim.env import make_env
        from ..sim.tasks import TASKS
        from .runner import ARENA_START

        s = registry.settings
        self.registry, self.settings = registry, s
        self.steps = int(steps or s.steps)  # the episode's length unless Finish comes first
        self.id = secrets.token_urlsafe(12)
        self.tab = secrets.token_urlsafe(12)
        self.user_id, self.user_name = user_id, user_name
        self.task, self.episode, self.base_seed, self.mode = task, episode, base_seed, mode
        self.seed = world_seed(base_seed, task, episode)
        self.rubric = tuple(TASKS[task].rubric)
        self.env = make_env(task, seed=self.seed, render_size=tuple(s.size), max_steps=self.steps,
                            start=ARENA_START)
        obs, info = self.env.reset()
        self.start_pos = [float(x) for x in self.env.player.pos]
        self.input = LatestInput()
        self.actions: list[dict] = []
        self.rewards: list[float] = []
        self.state, self.message, self.result = "running", "", None
        self.paused = False
        self.ended_at: Optional[float] = None
        self.last_contact = time.monotonic()
        self._cond = threading.Condition()
        self._waiters = 0  # frame requests waiting on _cond
        self._stop = threading.Event()
        self._done = threading.Lock()  # one completion (Finish, the step limit or a discard), whoever comes first
        self._publish(obs["pov"], info)
        self._jpeg: tuple[int, bytes] = (-1, b"")
        if mode == "video":
            self._encoder: Optional[_Encoder] = _Encoder(new_tmp_path(registry.video_dir))
        else:
            self._encoder = None
            self._recent: deque = deque(maxlen=REFERENCE_FRAMES)
            self._first: list[np.ndarray] = []
            self._clip: Optional[tuple[int, list]] = None  # (first step, frames) leading to the best level
        self._thread = threading.Thread(target=self._run, name=f"play-{task}", daemon=True)
        self._thread.start()

    # ------------------------------------------------------------------ the world's thread
    def _publish(self, pov: np.ndarray, info: dict) -> None:
        p = self.env.player
        with self._cond:
            self.pov, self.step = pov, self.env.steps
            self.position = [round(float(x), 3) for x in p.pos]
            self.hotbar, self.screen = int(p.inventory.selected) + 1, p.screen
            self.level, self.max_level = int(info.get("level") or 0), int(info.get("max_level") or 0)
            self.success = bool(info.get("success"))
            self.shown_seq = self.input.applied_seq
            self._cond.notify_all()

    def _run(self) -> None:
        period, next_t = 1.0 / FPS, None
        try:
            while not self._stop.is_set():
                now = time.monotonic()
                idle = now - self.last_contact
                if idle > self.settings.pause_s:
                    if not self.paused:
                        self.paused = True
                        self.input.release_all()
                    if idle > self.settings.abandon_s:
                        self.discard(f"discarded: no contact from the page for {self.settings.abandon_s:.0f} s; "
                                     "nothing was stored", wait=False)
                        return
                    self._stop.wait(0.1)
                    next_t = None
                    continue
                self.paused = False
                next_t = now if next_t is None else next_t
                if next_t > now:
                    self._stop.wait(next_t - now)
                    continue
                self._step_once()
                if self.env.steps >= self.steps:
                    threading.Thread(target=self._complete_quietly, daemon=True).start()
                    return
                next_t += period
                if next_t < time.monotonic() - 2 * period:  # running behind: slow down, never burst to catch up
                    next_t = time.monotonic()
        except BaseException as e:  # noqa: BLE001 - the episode cannot go on; the page is told why
            self.discard(f"the world failed ({type(e).__name__}: {e}); nothing was stored", wait=False)

    def _step_once(self) -> None:
        a = self.input.take()
        obs, reward, _te, _tr, info = self.env.step(a)
        self.actions.append(compact_action(a))
        self.rewards.append(reward)
        pov = obs["pov"]
        if self._encoder is not None:
            self._encoder.write(pov)
        else:
            self._recent.append(pov)
            if len(self._first) < REFERENCE_FRAMES:
                self._first.append(pov)
            if int(info.get("level") or 0) > self.level and len(self.actions) >= REFERENCE_FRAMES:
                self._clip = (len(self.actions) - len(self._recent), list(self._recent))
        self._publish(pov, info)

    # ------------------------------------------------------------------ what the page calls
    def touch(self, tab: str) -> None:
        if tab != self.tab:
            raise Conflict("this episode is open in another tab (or was resumed there): play it there, or close "
                           "that tab and resume it here")
        self.last_contact = time.monotonic()

    def post_input(self, tab: str, post: InputPost) -> None:
        self.touch(tab)
        self._check_open()
        self.input.post(post)

    def _check_open(self) -> None:
        if self.state in ("discarded", "failed"):
            raise Gone(f"this episode was {self.state}: {self.message}")
        if self.state != "running":
            raise Conflict(f"this episode is {self.state}")

    def frame(self, tab: str, after: int, timeout: float = FRAME_WAIT_S) -> tuple[bytes, dict]:
        """The first frame newer than step ``after`` as JPEG, and its state: waits for the next world step at most
        (a step further ahead than the world is counts as the next one), for at most ``timeout``, and only while
        fewer than ``FRAME_WAITERS`` other requests are open on this episode (else :class:`TooManyFrameRequests`)."""
        self.touch(tab)
        with self._cond:
            if self._waiters >= FRAME_WAITERS:
                raise TooManyFrameRequests(f"{self._waiters} frame requests of this episode are open: the page needs "
                                           "one at a time")
            after = min(after, self.step)
            self._waiters += 1
            try:
                self._cond.wait_for(lambda: self.step > after or self.state != "running", min(timeout, FRAME_WAIT_S))
            finally:
                self._waiters -= 1
            step, pov, meta = self.step, self.pov, self.status()
        if self._jpeg[0] != step and pov is not None:
            self._jpeg = (step, self._encode(pov))
        return self._jpeg[1], meta

    def _encode(self, pov: np.ndarray) -> bytes:
        import cv2

        ok, buf = cv2.imencode(".jpg", np.ascontiguousarray(pov[:, :, ::-1]),
                               [cv2.IMWRITE_JPEG_QUALITY, self.settings.jpeg_quality])
        return buf.tobytes()

    def status(self) -> dict:
        return {"session": self.id, "task": self.task, "episode": self.episode, "seed": self.seed, "mode": self.mode,
                "state": self.state, "message": self.message, "paused": self.paused, "step": self.step,
                "steps": self.steps, "seconds_left": round((self.steps - self.step) / FPS, 2),
                "level": self.level, "max_level": self.max_level, "level_name": self.rubric[self.level],
                "success": self.success, "input_seq": self.shown_seq, "hotbar": self.hotbar,
                "screen": self.screen, "position": self.position,
                "start_position": [round(x, 3) for x in self.start_pos], "result": self.result}

    def resume(self) -> str:
        """A new tab token (the old tab's requests are refused from now on); only once the old tab went quiet."""
        self._check_open()
        if not self.paused:
            raise Conflict("this episode is being played in another tab right now; close that tab first "
                           f"(it pauses {self.settings.pause_s:.0f} s after its last request)")
        self.tab = secrets.token_urlsafe(12)
        self.last_contact = time.monotonic()
        return self.tab

    def finish(self, tab: str) -> dict:
        self.touch(tab)
        if self.state == "finished":
            return self.result
        self._check_open()
        if self.step == 0:
            raise InvalidInput("nothing played yet: play at least one step, or discard the episode")
        return self._complete()

    # ------------------------------------------------------------------ ending
    def _stop_world(self) -> None:
        self._stop.set()
        if threading.current_thread() is not self._thread:
            self._thread.join()

    def _complete_quietly(self) -> None:
        try:
            self._complete()
        except Exception:  # noqa: BLE001 - the state says what failed
            pass

    def _complete(self) -> dict:
        with self._done:
            if self.state == "finished":
                return self.result
            self._check_open()
            self.state = "finishing"
            self._stop_world()
            try:
                self.result = self._store()
            except BaseException as e:
                self.state, self.message = "failed", f"storing the episode failed ({type(e).__name__}: {e})"
                if self._encoder is not None:
                    self._encoder.abort()
                self._notify()
                raise
            self.state = "finished"
            self._notify()
            self.registry.ended(self)
            return self.result

    def _store(self) -> dict:
        t = Trajectory(tuple(self.actions), "play", reset_frame=False, rewards=sparse_rewards(self.rewards),
                       total_reward=float(sum(self.rewards)))
        base = {"task": self.task, "episode": self.episode, "seed": self.seed, "steps": len(self.actions),
                "level": self.level, "max_level": self.max_level, "success": self.success,
                "start_position": [round(x, 3) for x in self.start_pos], "position": self.position}
        if self._encoder is not None:
            frames = self._encoder.close()
            path = self._encoder.writer.path
            try:
                reg = register_video(self.registry.db, self.registry.video_dir, path, HUMAN, "human", self.task,
                                     self.seed, self.episode, self.level, self.success, frames,
                                     tuple(self.settings.size), trajectory=t)
            finally:
                path.unlink(missing_ok=True)  # only left if registering failed half way
            return {**base, "mode": "video", "agent": HUMAN, "video_id": reg.video_id, "frames": frames}
        start, clip = self._clip if self._clip is not None else (0, self._first)
        entry = {"origin": "played", "by": self.user_name, "seed": self.seed, "episode": self.episode,
                 "level": self.level, "success": self.success}
        self.registry.references.put(self.task, np.stack(clip), entry, actions=list(t.actions[start:start + len(clip)]))
        self._recent.clear()
        self._first, self._clip = [], None
        return {**base, "mode": "reference", "reference": self.task, "frames": len(clip)}

    def discard(self, why: str = "discarded by the player; nothing was stored", wait: bool = True) -> None:
        """Throw the episode away (its temp video file goes). ``wait=False`` (the world's own thread): give up
        when a Finish is under way, which is joining this thread."""
        if not self._done.acquire(blocking=wait):
            return
        try:
            if self.state in ("finished", "discarded", "failed"):
                return
            self.state, self.message = "discarded", why
            self._stop_world()
            if self._encoder is not None:
                self._encoder.abort()
            self._notify()
            self.registry.ended(self)
        finally:
            self._done.release()

    def _notify(self) -> None:
        with self._cond:
            self._cond.notify_all()

    def release(self) -> None:
        """Drop what only a running episode needs; its status and last frame (as JPEG) stay."""
        with self._cond:
            if self.pov is not None and self._jpeg[0] != self.step:
                self._jpeg = (self.step, self._encode(self.pov))
            self.pov = None
        self.env, self._encoder = None, None
        self.actions, self.rewards = [], []
        if self.mode != "video":
            self._recent.clear()
            self._first, self._clip = [], None


class PlayRegistry:
    """The episodes being played in this server process, by id; at most one unfinished episode per player."""

    def __init__(self, db: Database, video_dir: str | Path, references: References,
                 settings: PlaySettings = PlaySettings()):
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
