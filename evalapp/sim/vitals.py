"""The player's health: damage (armour, shield blocking, invulnerability ticks, knock-back, death and
respawn), air under water, lava, the per-tick timers of being hurt and swinging, and regeneration."""
from __future__ import annotations

import math
from typing import TYPE_CHECKING

from .player import MAX_AIR

if TYPE_CHECKING:
    from collections.abc import Callable

    from .entities import Mob
    from .player import Player
    from .world import World

MAX_HEALTH = 20.0
HURT_TICKS = 10              # invulnerability after a hit
HURT_FLASH = 6               # frames the screen flashes red
UNARMOURED = ("fall", "drown", "lava", "fire")     # damage armour does not reduce
AIR_REFILL = 4               # air gained per tick above water
DROWN_EVERY = 20             # ticks of no air between drowning hits
DROWN_DAMAGE = 2.0
LAVA_DAMAGE = 4.0
REGEN_EVERY = 80             # ticks between natural regeneration of half a heart
REGEN_MIN_FOOD = 18


class Vitals:
    """Health rules for one episode's ``player`` in ``world``; events go to ``emit``."""

    def __init__(self, player: Player, world: World, emit: Callable[[str], None]):
        self.player, self.world, self.emit = player, world, emit

    def hurt(self, amount: float, source: str, attacker: Mob | None = None) -> bool:
        """Damage the player (armour, shield blocking, invulnerability ticks). True if damage was taken."""
        p = self.player
        if p.hurt_ticks > 0 or not p.alive or amount <= 0:
            return False
        if attacker is not None and p.blocking and self._shield_blocks(attacker):
            return False
        if source not in UNARMOURED:
            armor = p.inventory.armor_points()
            amount = amount * (1 - min(20.0, max(armor / 5.0, armor - amount / 2.0)) / 25.0)
        p.health -= amount
        p.hurt_ticks = HURT_TICKS
        p.hurt_flash = HURT_FLASH
        self.emit(f"damage_taken:{source}")
        if attacker is not None:
            d = p.pos - attacker.pos
            n = max(1e-6, math.hypot(d[0], d[2]))
            p.body.vel[0] += d[0] / n * 0.3
            p.body.vel[2] += d[2] / n * 0.3
            p.body.vel[1] = max(p.body.vel[1], 0.25)
        if p.health <= 0:
            self._die()
        return True

    def _shield_blocks(self, attacker: Mob | None) -> bool:
        """A raised shield stops an attacker in front of it and pushes it back."""
        p = self.player
        d = attacker.pos - p.pos
        look = p.look()
        if d[0] * look[0] + d[2] * look[2] <= 0:
            return False
        self.emit(f"block_damage:{attacker.kind}")
        n = max(1e-6, math.hypot(d[0], d[2]))
        attacker.body.vel[0] += d[0] / n * 0.5
        attacker.body.vel[2] += d[2] / n * 0.5
        p.hurt_ticks = HURT_TICKS
        return True

    def _die(self) -> None:
        """Death: counted, and the player respawns at the world spawn at full health."""
        p = self.player
        self.emit("death")
        p.deaths += 1
        p.health = MAX_HEALTH
        p.air = MAX_AIR
        p.body.pos[:] = self.world.spawn
        p.body.vel[:] = 0
        p.riding = None
        p.sleeping = False

    def tick(self) -> None:
        """Once a tick: the hurt and swing timers, breathing, lava."""
        p = self.player
        if p.hurt_ticks > 0:
            p.hurt_ticks -= 1
        if p.hurt_flash > 0:
            p.hurt_flash -= 1
        p.attack_ticks += 1
        if p.swing > 0:
            p.swing = (p.swing + 1) % 7
        if p.body.eyes_in_water:
            p.air -= 1
            if p.air <= -DROWN_EVERY:
                p.air = 0
                self.hurt(DROWN_DAMAGE, "drown")
        else:
            p.air = min(MAX_AIR, p.air + AIR_REFILL)
        if p.body.in_lava:
            self.hurt(LAVA_DAMAGE, "lava")

    def regenerate(self, step: int) -> None:
        """Half a heart every REGEN_EVERY steps while well fed."""
        p = self.player
        if step % REGEN_EVERY == 0 and p.health < MAX_HEALTH and p.food >= REGEN_MIN_FOOD and p.alive:
            p.health = min(MAX_HEALTH, p.health + 1.0)
