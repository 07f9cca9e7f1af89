"""A person plays one episode of a task in the embedded world: the world steps on the server, the page sends input.

A :class:`PlaySession` runs its episode on a thread of its own at 20 steps/s (the video's frame rate), each step
taking the latest input (:mod:`.input`) through :func:`evalapp.agents.episodes.step_world`, and keeps the newest
frame for the page to fetch. The world is that of episode k of the rollouts (:func:`evalapp.agents.seeds.world_seed`), so the video pairs with every agent's video of episode k.
Each frame is encoded into the rollout video writer while the episode runs; on Finish, or at the step limit, the
episode becomes one of:

* ``mode="video"``: a rollout video of agent ``HUMAN`` (same H.264 writer, programmatic level, registration and
  ``video_actions`` row as an agent's rollout, so it is judged and ranked like any agent's);
* ``mode="reference"``: the task's reference video for GROOT (:meth:`evalapp.agents.references.References.put`), with its
  actions beside it.

Nothing half-written is ever stored: an episode left without contact pauses (the world waits for its player), can
be resumed, and is discarded (its temp file removed) when it stays abandoned; a server restart loses the episode
(its temp file is named with the dead pid, which :func:`evalapp.rollout.register.clean_stray` removes) and the page says so.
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

from ..errors import Conflict, EvalappError, Gone, InvalidInput, NotFound
from ..formats.trajectory import Trajectory, compact_action, sparse_rewards
from ..suggest import did_you_mean
from ..agents.episodes import step_world
from ..agents.registry import HUMAN
from ..agents.seeds import world_seed
from ..media.writer import FPS, VideoWriter, new_tmp_path
from ..rollout.register import register_video
from .input import InputPost, LatestInput

if TYPE_CHECKING:
    from .registry import PlayRegistry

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
        from ..agents.filming import ARENA_START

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
        s = step_world(self.env, a)
        info = s.info
        self.actions.append(compact_action(a))
        self.rewards.append(s.reward)
        pov = s.obs["pov"]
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
