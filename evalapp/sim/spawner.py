"""The episode's entities: spawning items and mobs, placing mobs around the player, ticking them, and the
player picking items up. State: the entity list and the episode's random generator (shared with the rest
of the world so that a seed replays the same episode)."""
from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from ..suggest import did_you_mean
from .entities import MOBS, ItemEntity
from .physics import BOX_LUT, SOLID_LUT, box_free

if TYPE_CHECKING:
    from collections.abc import Callable

    from .entities import Entity, Mob
    from .env import SimEnv
    from .items import ItemStack
    from .player import Player
    from .world import World

PICKUP_REACH_XZ = 1.3        # an item this close (horizontally) ...
PICKUP_BELOW, PICKUP_ABOVE = -0.5, 2.3   # ... and within these heights of the feet is picked up
PLACE_TRIES = 60


AHEAD = {"front": (4.0, 8.0), "far": (14.0, 20.0)}     # where -> distance range of mobs placed ahead


class Spawner:
    def __init__(self, entities: list, rng: np.random.Generator, world: World, player: Player,
                 emit: Callable[[str], None]):
        self.entities, self.rng, self.world, self.player, self.emit = entities, rng, world, player, emit

    def spawn(self, entity: Entity) -> Entity:
        self.entities.append(entity)
        return entity

    def spawn_item(self, stack: ItemStack, pos: np.ndarray, vel: np.ndarray | None = None,
                   pickup_delay: int = 10) -> ItemEntity:
        e = ItemEntity(np.asarray(pos, np.float64).copy(), stack, pickup_delay)
        if vel is None:
            vel = (self.rng.uniform(-0.05, 0.05), 0.2, self.rng.uniform(-0.05, 0.05))
        e.body.vel[:] = vel
        return self.spawn(e)

    def spawn_mob(self, kind: str, pos: np.ndarray, yaw: float = 0.0, **kw) -> Mob:
        if kind not in MOBS:
            raise ValueError(f"unknown mob {kind!r}{did_you_mean(kind, MOBS)}; known: {', '.join(MOBS)}")
        return self.spawn(MOBS[kind](np.asarray(pos, np.float64), yaw, **kw))

    def spawn_mob_around(self, kind: str, where: str, rng: np.random.Generator) -> Mob:
        """Place a mob on free ground near the player ("near": 3-8 blocks all around; "front": 4-8 blocks ahead;
        "far": 14-20 blocks ahead, beyond a bed's 8-block check for monsters)."""
        p, w = self.player, self.world
        cls = MOBS[kind]
        for _ in range(PLACE_TRIES):
            if where in AHEAD:
                a = math.radians(p.yaw + rng.uniform(-35, 35))
                r = rng.uniform(*AHEAD[where])
            else:
                a = rng.uniform(0, 2 * math.pi)
                r = rng.uniform(3, 8)
            x = p.pos[0] - math.sin(a) * r
            z = p.pos[2] + math.cos(a) * r
            y = w.surface_y(int(math.floor(x)), int(math.floor(z)))
            pos = np.array([x, float(y), z])
            if box_free(w.blocks, SOLID_LUT, BOX_LUT, pos, cls.half_w, cls.height) and \
                    w.name(int(math.floor(x)), y, int(math.floor(z))) not in ("water", "lava"):
                yaw = math.degrees(math.atan2(-(p.pos[0] - x), p.pos[2] - z)) if where in AHEAD else rng.uniform(0, 360)
                return self.spawn_mob(kind, pos, yaw)
        return self.spawn_mob(kind, p.pos + np.array([2.0, 0, 2.0]))

    def update(self, env: SimEnv) -> None:
        """Tick every living entity (those spawned meanwhile wait for the next tick), then drop the dead."""
        for e in list(self.entities):
            if e.alive:
                e.update(env)
        self.entities[:] = [e for e in self.entities if e.alive]

    def pickup(self) -> None:
        """The player picks up the items within reach whose pickup delay is over (what fits)."""
        p = self.player
        for e in self.entities:
            if isinstance(e, ItemEntity) and e.alive and e.pickup_delay <= 0:
                d = e.pos - p.pos
                if abs(d[0]) < PICKUP_REACH_XZ and abs(d[2]) < PICKUP_REACH_XZ and PICKUP_BELOW < d[1] < PICKUP_ABOVE:
                    left = p.inventory.pickup(e.stack)
                    if left < e.stack.count:
                        self.emit(f"pickup:{e.stack.item}")
                    if left == 0:
                        e.alive = False
                    else:
                        e.stack.count = left
