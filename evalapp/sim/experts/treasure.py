"""Explore the treasure: walk up the path, open the door, walk in to the chest, open it, shift-click the
diamonds into the inventory."""
from __future__ import annotations

from typing import TYPE_CHECKING

from .base import register_expert, walk_to
from .gui import ScriptExpert, Script, act, click_on, look_until, press

if TYPE_CHECKING:
    from ..env import SimEnv


def walk(env: SimEnv, point: tuple, stop: float, limit: int = 200) -> Script:
    for _ in range(limit):
        a = walk_to(env, point, stop=stop)
        if a is None:
            return
        yield a


@register_expert("explore_the_treasure")
class TreasureExpert(ScriptExpert):
    def script(self, env: SimEnv) -> Script:
        w = env.world
        dx, dy, dz = w.landmarks["house_door"]
        cx, cy, cz = w.landmarks["house_chest"]
        yield from walk(env, (dx + 0.5, dy, dz - 1.5), stop=0.4)
        for _ in range(4):
            if w.name(dx, dy, dz).endswith("_open"):
                break
            yield from look_until(env, (dx + 0.5, dy + 1.0, dz + 0.5))
            yield from press(use=1)
        yield from walk(env, (dx + 0.5, dy, dz + 1.5), stop=0.4)
        yield from walk(env, (cx + 0.5, cy, cz - 1.0), stop=0.6)
        for _ in range(6):
            if env.player.gui is not None:
                break
            yield from look_until(env, (cx + 0.5, cy + 0.5, cz + 0.5))
            yield from press(use=1)
        if env.player.gui is None:
            return
        g = env.player.gui
        for i, s in enumerate(g.machine.slots):
            if s is not None and s.item == "diamond":
                yield from click_on(env, "chest", i, shift=True)
        yield from press(ESC=1)
        yield act()
