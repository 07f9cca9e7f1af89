"""Reference videos: what GROOT is asked to do (one per task) and the free-travel bias video.

The paper conditions GROOT on a reference video of the task "generated from another biome" and, for the
condition scale, on a 128-frame video of free travel. Here a task's reference is made by the world's
scripted expert in another biome (plains <-> forest, where both hold the task's blocks) or else in the
task's own biome with a reference seed that no evaluation episode uses. The 128 frames kept are those
leading up to the moment the expert reached its best rubric level (the first 128 if it never progressed),
so the clip shows the skill being done. The bias video: 128 frames of walking, turning and jumping in
free play. All of them live in ``INSTANCE/references/`` (``<task>.mp4``, ``bias.mp4`` and
``manifest.json``), are listed for admins and can be replaced by an imported video.
"""
from __future__ import annotations

import json
import os
import secrets
from collections import deque
from pathlib import Path
from typing import TYPE_CHECKING, Optional

import numpy as np

from ..clock import utcnow
from ..errors import InvalidInput
from ..media.writer import VideoWriter, read_frames
from ..suggest import did_you_mean
from .seeds import BIAS_SEED, reference_seed, shared_start_reference_seed, task_reference_seed

if TYPE_CHECKING:
    from ..sim.env import SimEnv
    from ..sim.experts.base import Expert

FRAMES = 128
REF_SIZE = (640, 360)
ALT_BIOME = {"plains": "forest", "forest": "plains"}
BIAS = "bias"
SEARCH_STEPS = 600  # the expert may take this long to show the task


class ReferenceVideoError(InvalidInput):
    """A reference video that cannot be made or imported; the message says why and what to do."""




class References:
    """The reference videos of one instance (``folder``), decoded on demand and cached per process."""

    def __init__(self, folder: str | Path, size: tuple[int, int] = REF_SIZE):
        self.folder = Path(folder)
        self.size = size
        self._frames: dict[str, np.ndarray] = {}

    # ------------------------------------------------------------------ manifest
    def _manifest_path(self) -> Path:
        return self.folder / "manifest.json"

    def manifest(self) -> dict:
        try:
            return json.loads(self._manifest_path().read_text())
        except (OSError, ValueError):
            return {}

    def _update_manifest(self, key: str, entry: dict) -> None:
        m = self.manifest()
        m[key] = entry
        tmp = self.folder / f".manifest-{os.getpid()}-{secrets.token_hex(4)}.json"
        tmp.write_text(json.dumps(m, indent=2, sort_keys=True))
        os.replace(tmp, self._manifest_path())

    def path(self, key: str) -> Path:
        return self.folder / f"{key}.mp4"

    def exists(self, key: str) -> bool:
        return self.path(key).is_file() and key in self.manifest()

    def list(self) -> list[dict]:
        m = self.manifest()
        return [{"key": k, **v, "file": str(self.path(k))} for k, v in sorted(m.items()) if self.path(k).is_file()]

    # ------------------------------------------------------------------ making
    def ensure(self, key: str) -> Path:
        """The reference of ``key`` (a task id or "bias"), made now if missing."""
        if not self.exists(key):
            self.make(key)
        return self.path(key)

    def make(self, key: str) -> dict:
        frames, entry = (make_bias() if key == BIAS else make_task_reference(key, self.size))
        return self._store(key, frames, entry)

    def import_video(self, key: str, file: str | Path) -> dict:
        """Replace the reference of ``key`` by (the first 128 frames of) ``file``, re-encoded to H.264."""
        file = Path(file)
        if key != BIAS:
            from ..sim.tasks import SPECS

            if key not in SPECS:
                raise ReferenceVideoError(f"unknown task {key!r}{did_you_mean(key, SPECS)}")
        try:
            frames = read_frames(file, limit=FRAMES)
        except (OSError, ValueError) as e:
            raise ReferenceVideoError(f"{file}: cannot decode as a video ({e})") from None
        except Exception as e:  # noqa: BLE001 - PyAV's own errors (not a video file at all)
            raise ReferenceVideoError(f"{file}: cannot decode as a video ({type(e).__name__}: {e})") from None
        h, w = frames.shape[1:3]
        entry = {"origin": "imported", "source": file.name, "frames": int(len(frames))}
        if w % 2 or h % 2:
            frames = frames[:, : h - h % 2, : w - w % 2]
        return self._store(key, frames, entry)

    def put(self, key: str, frames: np.ndarray, entry: dict, actions: Optional[list[dict]] = None) -> dict:
        """Make (T, H, W, 3) uint8 ``frames`` the reference of task ``key`` (a person's played episode), with the
        MineRL actions behind them as ``<key>.actions.jsonl`` beside the video (one stored step a line)."""
        from ..sim.tasks import SPECS

        if key not in SPECS:
            raise ReferenceVideoError(f"unknown task {key!r}{did_you_mean(key, SPECS)}")
        if actions is not None:
            self.folder.mkdir(parents=True, exist_ok=True)
            tmp = self.folder / f".{key}-{os.getpid()}-{secrets.token_hex(4)}.jsonl"
            tmp.write_text("".join(json.dumps(a, sort_keys=True) + "\n" for a in actions))
            os.replace(tmp, self.folder / f"{key}.actions.jsonl")
        else:
            (self.folder / f"{key}.actions.jsonl").unlink(missing_ok=True)
        return self._store(key, frames, {**entry, "actions": None if actions is None else f"{key}.actions.jsonl"})

    def _store(self, key: str, frames: np.ndarray, entry: dict) -> dict:
        self.folder.mkdir(parents=True, exist_ok=True)
        h, w = frames.shape[1:3]
        tmp = self.folder / f".{key}-{os.getpid()}-{secrets.token_hex(4)}.mp4"
        writer = VideoWriter(tmp, (w, h))
        try:
            for f in frames:
                writer.write(f)
            writer.close()
            os.replace(tmp, self.path(key))
        except BaseException:
            writer.abort()
            raise
        entry = {**entry, "frames": int(len(frames)), "width": int(w), "height": int(h),
                 "created_at": utcnow().isoformat(timespec="seconds")}
        self._update_manifest(key, entry)
        self._frames.pop(key, None)
        return entry

    # ------------------------------------------------------------------ using
    def frames(self, key: str) -> np.ndarray:
        """(T, H, W, 3) uint8 frames of the reference (made first if missing)."""
        if key not in self._frames:
            self._frames[key] = read_frames(self.ensure(key), limit=FRAMES)
        return self._frames[key]


def _expert_clip(task: str, biome: Optional[str], seed: int, size: tuple[int, int],
                 search_steps: int = SEARCH_STEPS) -> tuple[np.ndarray, int, bool]:
    from ..sim.env import make_env
    from ..sim.experts import make_expert

    env = make_env(task, seed=seed, render_size=size, max_steps=search_steps)
    if biome is not None:
        env.biome = biome  # a biome variant of the same task (the paper: "another biome")
    return _film_expert(env, make_expert(task), search_steps)


def _film_expert(env: SimEnv, expert: Expert, search_steps: int) -> tuple[np.ndarray, int, bool]:
    """The 128 frames up to the expert's best level in ``env`` (its first 128 if it never progressed)."""
    from ..sim.tasks.base import finished

    from .episodes import Step, run_players

    obs, info = env.reset()
    expert.reset(env)
    buf: deque = deque(maxlen=FRAMES)
    best = {"level": 0, "clip": None, "success": False}
    first: list[np.ndarray] = []

    def after(s: Step) -> bool:
        buf.append(s.obs["pov"])
        if len(first) < FRAMES:
            first.append(s.obs["pov"])
        lvl = int(s.info.get("level", 0))
        if lvl > best["level"]:
            best.update(level=lvl, success=bool(s.info.get("success")),
                        clip=list(buf) if len(first) >= FRAMES else None)  # None: the first 128 frames show it
        return s.truncated or (finished(s.info) and len(first) >= FRAMES)  # top rung and success, whichever last

    run_players([env], [expert], search_steps, [obs], [info], after)
    best_level, best_clip, success = best["level"], best["clip"], best["success"]
    clip = best_clip if best_clip is not None else first
    return np.stack(clip), best_level, success


def reference_biome(task: str) -> Optional[str]:
    """The biome a task's generated references are filmed in first: its own start's biome swapped by ALT_BIOME
    (the paper's "another biome"), or None where there is no variant (then the task's own biome is used)."""
    from ..sim.tasks import get_task

    return ALT_BIOME.get(get_task(task).precondition.biome)


def make_task_reference(task: str, size: tuple[int, int] = REF_SIZE, index: Optional[int] = None,
                        search_steps: int = SEARCH_STEPS) -> tuple[np.ndarray, dict]:
    """128 frames of the scripted expert doing ``task`` in another biome (or another seed): the task's one
    reference (``index`` None) or the ``index``-th of several (``task_reference_seed``)."""
    from ..sim.experts import EXPERTS
    from ..sim.tasks import get_task

    try:
        t = get_task(task)
    except ValueError as e:
        raise ReferenceVideoError(str(e)) from None
    if task not in EXPERTS:
        raise ReferenceVideoError(f"no scripted expert for task {task!r} to make its reference video; import one with "
                              f"`evalapp references import FILE --task {task}`")
    seed = reference_seed(task) if index is None else task_reference_seed(task, index)
    native = t.precondition.biome
    alt = reference_biome(task)
    if alt is not None:
        frames, level, success = _expert_clip(task, alt, seed, size, search_steps)
        if level > 0:
            return frames, {"origin": "generated", "biome": alt, "seed": seed, "level": level, "success": success}
    frames, level, success = _expert_clip(task, None, seed, size, search_steps)
    return frames, {"origin": "generated", "biome": native, "seed": seed, "level": level, "success": success}


def make_shared_start_reference(task: str, index: int = 0, size: tuple[int, int] = (128, 128),
                                search_steps: int = SEARCH_STEPS) -> tuple[np.ndarray, dict]:
    """128 frames of the shared-start expert doing ``task`` from the shared start (evalapp/sim/tasks/shared.py) in
    reference world ``index``: what the goal-following matrix gives an agent, so that a reference differs from
    another task's only by what is done, not by where."""
    from ..sim.env import SimEnv
    from ..sim.experts.shared import make_shared_start_expert
    from ..sim.tasks.shared import SHARED_BIOME, shared_start_task

    try:
        spec = shared_start_task(task)
    except ValueError as e:
        raise ReferenceVideoError(str(e)) from None
    seed = shared_start_reference_seed(task, index)
    env = SimEnv(spec, seed=seed, render_size=size, max_steps=search_steps)
    frames, level, success = _film_expert(env, make_shared_start_expert(task), search_steps)
    return frames, {"origin": "generated", "biome": SHARED_BIOME, "seed": seed, "level": level, "success": success}


def make_bias(size: tuple[int, int] = REF_SIZE) -> tuple[np.ndarray, dict]:
    """128 frames of free travel in the plains: walk, sprint, look around, jump over steps."""
    from ..sim.actions import noop
    from ..sim.env import make_env

    from .episodes import Step, run_episodes

    seed = BIAS_SEED
    env = make_env(None, seed=seed, render_size=size, max_steps=FRAMES)
    obs, info = env.reset()
    rng = np.random.default_rng(seed)
    frames, turn = [], [0.0]

    def act(t: int, _obs: list, _infos: list) -> list[dict]:
        if t % 16 == 0:
            turn[0] = float(rng.uniform(-6, 6))
        a = noop()
        a["forward"], a["sprint"] = 1, int(t % 40 < 20)
        a["jump"] = int(bool(env.player.body.hit_wall))
        a["camera"] = np.array([float(np.clip(-env.player.pitch, -3, 3)), turn[0]])
        return [a]

    def after(s: Step) -> bool:
        frames.append(s.obs["pov"])
        return False

    run_episodes([env], act, FRAMES, [obs], [info], after)
    return np.stack(frames), {"origin": "generated", "biome": "plains", "seed": seed, "level": None}
