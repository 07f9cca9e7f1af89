"""Scripted experts: policies that read the env's privileged state and return MineRL action dicts.

An expert has ``reset(env)`` (called after ``env.reset``) and ``act(obs, env) -> dict``. The helpers
here turn goals ("look at this point", "walk to that block") into actions the way a player would:
the camera turns at most ``max_turn`` degrees a step, so the video looks like a person playing.
"""
from __future__ import annotations

import math
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np

from ..actions import noop

if TYPE_CHECKING:
    from ..env import SimEnv

EXPERTS: dict = {}


def register_expert(task_id: str) -> Callable[[type[Expert]], type[Expert]]:
    """Class decorator: ``@register_expert("collect_wood")`` makes it the scripted policy of that task."""
    def deco(cls: type[Expert]) -> type[Expert]:
        if task_id in EXPERTS:
            raise ValueError(f"expert for {task_id!r} registered twice")
        EXPERTS[task_id] = cls
        return cls
    return deco


def angles_to(eye: np.ndarray, point: np.ndarray | tuple) -> tuple[float, float]:
    """(yaw, pitch) in Minecraft degrees that look from ``eye`` at ``point``."""
    d = np.asarray(point, np.float64) - np.asarray(eye, np.float64)
    yaw = math.degrees(math.atan2(-d[0], d[2])) % 360
    pitch = -math.degrees(math.atan2(d[1], math.hypot(d[0], d[2])))
    return yaw, pitch


def turn_towards(env: SimEnv, yaw: float | None = None, pitch: float | None = None,
                 max_turn: float = 12.0) -> np.ndarray:
    """The camera action [dpitch, dyaw] that turns the player towards yaw/pitch (None keeps it)."""
    p = env.player
    dy = 0.0 if yaw is None else ((yaw - p.yaw + 180) % 360) - 180
    dp = 0.0 if pitch is None else pitch - p.pitch
    return np.array([np.clip(dp, -max_turn, max_turn), np.clip(dy, -max_turn, max_turn)])


def look_at(env: SimEnv, point: np.ndarray | tuple, max_turn: float = 12.0) -> np.ndarray:
    yaw, pitch = angles_to(env.player.eye, point)
    return turn_towards(env, yaw, pitch, max_turn)


def aimed_at(env: SimEnv, point: np.ndarray | tuple, tol_deg: float = 4.0) -> bool:
    yaw, pitch = angles_to(env.player.eye, point)
    p = env.player
    return abs(((yaw - p.yaw + 180) % 360) - 180) < tol_deg and abs(pitch - p.pitch) < tol_deg


def walk_to(env: SimEnv, point: np.ndarray | tuple, stop: float = 1.0, sprint: bool = False,
            max_turn: float = 12.0) -> dict | None:
    """Turn towards ``point`` and walk (jumping over one-block steps). None once within ``stop`` blocks."""
    p = env.player
    d = np.asarray(point, np.float64) - p.pos
    dist = math.hypot(d[0], d[2])
    if dist <= stop:
        return None
    a = noop()
    yaw, _ = angles_to(p.eye, (point[0], p.eye[1], point[2]))
    a["camera"] = turn_towards(env, yaw, 0.0 if abs(p.pitch) > 30 else None, max_turn)
    diff = abs(((yaw - p.yaw + 180) % 360) - 180)
    if diff < 45:
        a["forward"] = 1
        a["sprint"] = int(sprint)
        if p.body.hit_wall or p.body.in_water:
            a["jump"] = 1
    return a


class Expert:
    """Base class: override ``act``. ``self.t`` counts steps since reset."""

    def reset(self, env: SimEnv) -> None:
        self.t = 0
        self.mem: dict = {}

    def act(self, obs: dict[str, Any], env: SimEnv) -> dict:        # pragma: no cover - interface
        raise NotImplementedError

    def __call__(self, obs: dict[str, Any], env: SimEnv) -> dict:
        a = self.act(obs, env)
        self.t += 1
        return a
