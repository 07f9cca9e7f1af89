"""MineRL's observation dicts (besides the frame) and the step's ``info``, read from the episode's state."""
from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from .player import EYE_HEIGHT
from .world import SEA_LEVEL

if TYPE_CHECKING:
    from .items import Inventory, ItemStack
    from .player import Player
    from .tasks.base import Scorer, Task
    from .world import World

SATURATION = 5.0             # MineRL reports it; this world does not model saturation


def equipped(inv: Inventory) -> dict:
    def d(s: ItemStack | None) -> dict:
        if s is None:
            return {"type": "air", "damage": 0, "maxDamage": 0}
        return {"type": s.item, "damage": s.damage, "maxDamage": s.kind.max_damage}
    out = {"mainhand": d(inv.mainhand), "offhand": d(inv.offhand)}
    for k, v in inv.armor.items():
        out[k] = d(v)
    return out


def life(p: Player) -> dict:
    return {"life": float(p.health), "food": int(p.food), "saturation": SATURATION, "xp": 0, "is_alive": bool(p.alive),
            "air": int(max(0, p.air)), "score": 0, "armor": p.inventory.armor_points()}


def location(p: Player, w: World) -> dict:
    x, y, z = (float(v) for v in p.pos)
    wx, wz = w.wrap(math.floor(x), math.floor(z))
    return {"xpos": x, "ypos": y, "zpos": z, "pitch": float(p.pitch), "yaw": float(p.yaw), "biome": w.biome,
            "is_raining": bool(w.raining), "time_of_day": int(w.time_of_day),
            "can_see_sky": bool(y + EYE_HEIGHT >= w.heightmap[wx, wz]), "sea_level": SEA_LEVEL,
            "in_water": bool(p.body.in_water), "eyes_in_water": bool(p.body.eyes_in_water),
            "on_ground": bool(p.body.on_ground), "riding": p.riding.kind if p.riding is not None else None,
            "sleeping": bool(p.sleeping)}


def observe(pov: np.ndarray, player: Player, world: World) -> dict:
    return {"pov": pov, "inventory": player.inventory.counts(), "equipped_items": equipped(player.inventory),
            "life_stats": life(player), "location_stats": location(player, world)}


def step_info(events: list[str], steps: int, world: World, task: Task | None, scorer: Scorer | None,
              gui: dict | None = None) -> dict:
    """``gui`` is the open screen (name, cursor, carried stack, slots) or None, and ``isGuiOpen`` says which."""
    info = {"events": list(events), "step": steps, "tick": int(world.time), "isGuiOpen": gui is not None,
            "gui": gui}
    if scorer is not None:
        info.update(task=task.id, level=scorer.level, max_level=task.max_level, success=bool(scorer.success))
    return info
