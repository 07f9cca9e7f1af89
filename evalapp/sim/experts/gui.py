"""Helpers for experts that work through screens with the agent's own actions: the mouse is moved with camera
deltas (VPT's GUI mode: at most ``MAX_DEG`` degrees a step, about 33 pixels), clicks are an ``attack`` / ``use``
press followed by a release, shift-clicks hold ``sneak``.

Experts here are generators: ``script(env)`` yields one action per step (the env's state is read afresh after
each yield), and :class:`ScriptExpert` plays it, then idles.
"""
from __future__ import annotations

import math
from collections.abc import Iterator
from typing import TYPE_CHECKING, Any

import numpy as np

from ..actions import noop
from ..screens import PX_PER_DEGREE, layout
from .base import Expert, aimed_at, look_at

if TYPE_CHECKING:
    from ..env import SimEnv

MAX_DEG = 10.0                     # VPT's largest camera bin
Script = Iterator[dict]


def act(**kw: Any) -> dict:
    a = noop()
    a.update(kw)
    return a


class ScriptExpert(Expert):
    def reset(self, env: SimEnv) -> None:
        super().reset(env)
        self._gen = self.script(env)

    def script(self, env: SimEnv) -> Script:          # pragma: no cover - interface
        raise NotImplementedError

    def act(self, obs: dict[str, Any], env: SimEnv) -> dict:
        try:
            return next(self._gen)
        except StopIteration:
            return noop()


def press(**kw: Any) -> Script:
    """A key press: down for one step, then up."""
    yield act(**kw)
    yield act(**{k: v for k, v in kw.items() if k == "sneak"})


def cursor_to(env: SimEnv, section: str, index: int = 0, limit: int = 60) -> Script:
    """Move the mouse onto a widget of the open screen (its centre, within a pixel)."""
    for _ in range(limit):
        g = env.player.gui
        if g is None:
            return
        tx, ty = layout.find(g.kind, g.book_open, section, index).centre
        dx, dy = tx - g.cursor[0], ty - g.cursor[1]
        if abs(dx) < 1.0 and abs(dy) < 1.0:
            return
        yield act(camera=[float(np.clip(dy / PX_PER_DEGREE, -MAX_DEG, MAX_DEG)),
                          float(np.clip(dx / PX_PER_DEGREE, -MAX_DEG, MAX_DEG))])


def click_on(env: SimEnv, section: str, index: int = 0, button: str = "attack", shift: bool = False) -> Script:
    yield from cursor_to(env, section, index)
    yield from press(**{button: 1, **({"sneak": 1} if shift else {})})


def recipe_index(env: SimEnv, item: str) -> int:
    return [r.output for r in env.player.gui.book()].index(item)


def empty_slot(env: SimEnv) -> int:
    """An empty main-inventory slot (the last one free)."""
    inv = env.player.inventory
    free = [i for i in range(35, 8, -1) if inv.slots[i] is None]
    return free[0] if free else 35


def look_until(env: SimEnv, point: tuple | np.ndarray, limit: int = 40, tol: float = 2.0) -> Script:
    for _ in range(limit):
        if aimed_at(env, point, tol):
            return
        yield act(camera=look_at(env, point))


def place_and_open(env: SimEnv, block: str) -> Script:
    """Put the held work block on the ground two blocks ahead, then right-click it to open its screen."""
    p = env.player
    yaw = math.radians(p.yaw)
    fx, fz = -math.sin(yaw), math.cos(yaw)
    gx, gz = math.floor(p.pos[0] + 2.2 * fx), math.floor(p.pos[2] + 2.2 * fz)
    gy = math.floor(p.pos[1])
    w = env.world
    for _ in range(3):              # the cell must be free; higher ground ahead: place on top of it
        if w.name(gx, gy, gz) in ("air", "grass", "dandelion", "poppy", "cornflower"):
            break
        gy += 1
    yield from look_until(env, (gx + 0.5, gy + 0.02, gz + 0.5))
    for _ in range(4):
        yield from press(use=1)
        if w.name(gx, gy, gz) == block or p.inventory.total(block) == 0:
            break
    for _ in range(6):
        yield from look_until(env, (gx + 0.5, gy + 0.3, gz + 0.5))
        yield from press(use=1)
        if p.gui is not None:
            return
