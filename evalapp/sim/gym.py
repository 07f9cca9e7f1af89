"""Every SkillForge task of the embedded world as a Gymnasium environment, ``SkillForge/<task_id>-v0``.

    import gymnasium
    import evalapp.sim.gym  # registers the 30 tasks
    env = gymnasium.make("SkillForge/collect_wood-v0", size=(640, 360), seed=3)
    obs, info = env.reset()
    obs, reward, terminated, truncated, info = env.step(env.action_space.sample())

(``gymnasium.make("evalapp.sim.gym:SkillForge/collect_wood-v0")`` imports this module itself.) The spaces are
MineRL's, as ``gymnasium.spaces.Dict``: the action has each button as ``Discrete(2)`` and ``camera`` as a
``Box(-180, 180, (2,))`` of degrees (pitch, yaw); the observation has ``pov`` (``Box`` uint8, H x W x 3),
``inventory`` (every item -> count), ``equipped_items`` (each slot's ``type``, ``damage``, ``maxDamage``),
``life_stats`` and ``location_stats``, numbers as shape-(1,) Boxes (as MineDojo has them), flags as
``Discrete(2)``, names as ``Text``. ``reward`` is the rubric levels gained this step, so an episode's return is the
programmatic level reached; ``terminated`` once the task's top rung and its success are both reached (nothing left
to show: ``tasks.base.finished``); ``truncated`` at the step limit (the task's, or ``max_steps``); ``info`` is the
world's (``level``, ``max_level``, ``success``, ``events``, ``step``, ``gui`` while a screen is open, ...). ``reset(seed=s)`` builds world ``s``, the
same every time; ``reset()`` draws the next world seed from the env's generator (the ``seed`` given to make
first). Knows nothing of agents or videos: a thin layer over :class:`~evalapp.sim.env.SimEnv`.
"""
from __future__ import annotations

import json

import string
from typing import Any, Optional

import gymnasium
import numpy as np
from gymnasium import spaces

from .actions import BUTTONS
from .env import SimEnv, make_env
from .items import ITEM_NAMES
from .observation import life, location
from .tasks import SIM_TASK_IDS
from .tasks.base import finished

NAMESPACE = "SkillForge"
MAX_COUNT = 37 * 64  # 36 slots and the offhand, full stacks
FAR = 3.0e7  # Minecraft's world border: positions are finite
_NAME = spaces.Text(max_length=64, min_length=0, charset=string.ascii_lowercase + string.digits + "_")
_FLAGS = ("is_alive",)
_LIFE_LIMITS = {"life": (0, 20), "food": (0, 20), "saturation": (0, 20), "xp": (0, 2**31 - 1), "air": (0, 300),
                "score": (0, 2**31 - 1), "armor": (0, 20)}
_LOCATION_LIMITS = {"xpos": (-FAR, FAR), "ypos": (-FAR, FAR), "zpos": (-FAR, FAR), "pitch": (-90, 90),
                    "yaw": (-FAR, FAR), "time_of_day": (0, 24000), "sea_level": (0, 256)}
_LOCATION_NAMES = ("biome", "riding")  # riding: "" when on foot


def env_id(task: str) -> str:
    return f"{NAMESPACE}/{task}-v0"


def action_space() -> spaces.Dict:
    """MineRL's action space: every button Discrete(2), camera [pitch, yaw] degrees in [-180, 180]."""
    return spaces.Dict({**{b: spaces.Discrete(2) for b in BUTTONS},
                        "camera": spaces.Box(-180.0, 180.0, (2,), np.float32)})


def _number(lo: float, hi: float, dtype: type) -> spaces.Box:
    return spaces.Box(dtype(lo), dtype(hi), (1,), dtype)


def observation_space(size: tuple[int, int]) -> spaces.Dict:
    """MineRL's observation space for frames of ``size`` = (width, height)."""
    w, h = size
    slot = spaces.Dict({"type": _NAME, "damage": _number(0, 2**31 - 1, np.int64),
                        "maxDamage": _number(0, 2**31 - 1, np.int64)})
    sample_life, sample_location = _sample_stats()
    life_space = {k: spaces.Discrete(2) if k in _FLAGS else
                  _number(*_LIFE_LIMITS[k], np.float64 if isinstance(v, float) else np.int64)
                  for k, v in sample_life.items()}
    location_space = {k: _NAME if k in _LOCATION_NAMES else spaces.Discrete(2) if isinstance(v, bool) else
                      _number(*_LOCATION_LIMITS[k], np.float64 if isinstance(v, float) else np.int64)
                      for k, v in sample_location.items()}
    return spaces.Dict({
        "pov": spaces.Box(0, 255, (h, w, 3), np.uint8),
        "inventory": spaces.Dict({i: _number(0, MAX_COUNT, np.int64) for i in ITEM_NAMES}),
        "equipped_items": spaces.Dict({s: slot for s in ("mainhand", "offhand", "head", "chest", "legs", "feet")}),
        "life_stats": spaces.Dict(life_space),
        "location_stats": spaces.Dict(location_space),
    })


_STATS: list = []


def _sample_stats() -> tuple[dict, dict]:
    """One life_stats and one location_stats dict, for their keys and value types (read once)."""
    if not _STATS:
        env = make_env(None, seed=0, render_size=(16, 16))
        env.reset()
        _STATS.extend([life(env.player), location(env.player, env.world)])
    return _STATS[0], _STATS[1]


def _box(value: float, dtype: type) -> np.ndarray:
    return np.array([value], dtype)


def gym_observation(obs: dict) -> dict:
    """A SimEnv observation in the Gymnasium space's types (new arrays every call: nothing is shared)."""
    equipped = {slot: {"type": d["type"], "damage": _box(d["damage"], np.int64),
                       "maxDamage": _box(d["maxDamage"], np.int64)} for slot, d in obs["equipped_items"].items()}
    lifes = {k: int(v) if k in _FLAGS else _box(v, np.float64 if isinstance(v, float) else np.int64)
             for k, v in obs["life_stats"].items()}
    where = {k: (v or "") if k in _LOCATION_NAMES else int(v) if isinstance(v, bool) else
             _box(v, np.float64 if isinstance(v, float) else np.int64) for k, v in obs["location_stats"].items()}
    counts = np.fromiter(obs["inventory"].values(), np.int64, len(obs["inventory"])).reshape(-1, 1)
    return {"pov": obs["pov"], "inventory": dict(zip(obs["inventory"], counts)), "equipped_items": equipped,
            "life_stats": lifes, "location_stats": where}


def _info(info: dict) -> dict:
    """The world's info, ``gui`` only while a screen is open, as JSON text: a vector env stacks each key's values
    across its envs and steps, and cannot stack a None with a dict, nor a dict whose entries change type (the
    carried stack is None or a dict)."""
    gui = info.pop("gui", None)
    if gui is not None:
        info["gui"] = json.dumps(gui)
    return info


class SkillForgeEnv(gymnasium.Env):
    """One SkillForge task of the embedded world. ``size`` = (width, height) of ``pov``; ``seed``: the world of the
    first ``reset()``; ``max_steps``: the step limit (default: the task's); ``start``: "group" (the group's shared
    start, where the arena's rollouts play the task, so a policy is tried where it is judged) or "task" (the task's
    own start, where its reference video is recorded); other keywords go to ``make_env``."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 20}

    def __init__(self, task: str, size: tuple[int, int] = (640, 360), seed: Optional[int] = None,
                 max_steps: Optional[int] = None, render_mode: Optional[str] = None, start: str = "group",
                 **kw: Any):
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        self.sim: SimEnv = make_env(task, seed=0 if seed is None else int(seed), render_size=tuple(size),
                                    max_steps=max_steps, start=start, **kw)
        self.task_id, self.render_mode = task, render_mode
        self._first_seed = seed
        self.action_space = action_space()
        self.observation_space = observation_space(tuple(size))
        self._pov: Optional[np.ndarray] = None

    def reset(self, *, seed: Optional[int] = None, options: Optional[dict] = None) -> tuple[dict, dict]:
        if seed is None and self._first_seed is not None:
            seed, self._first_seed = self._first_seed, None
        super().reset(seed=seed)
        world = int(seed) if seed is not None else int(self.np_random.integers(0, 2**31 - 1))
        obs, info = self.sim.reset(seed=world)
        self._pov = obs["pov"]
        return gym_observation(obs), _info(info)

    def step(self, action: dict) -> tuple[dict, float, bool, bool, dict]:
        obs, reward, _, truncated, info = self.sim.step(action)
        self._pov = obs["pov"]
        terminated = finished(info)
        return gym_observation(obs), reward, terminated, bool(truncated and not terminated), _info(info)

    def render(self) -> Optional[np.ndarray]:
        return None if self.render_mode is None or self._pov is None else self._pov.copy()


def register_all() -> list[str]:
    """Register ``SkillForge/<task>-v0`` for every task of the embedded world (again: a no-op). Returns the ids."""
    ids = []
    for task in SIM_TASK_IDS:
        ids.append(env_id(task))
        if ids[-1] not in gymnasium.registry:
            gymnasium.register(ids[-1], entry_point="evalapp.sim.gym:SkillForgeEnv", kwargs={"task": task})
    return ids


ENV_IDS = register_all()
