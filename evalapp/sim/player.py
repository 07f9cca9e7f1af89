"""The player: body, view angles, health, air, inventory and the state of held buttons."""
from __future__ import annotations

import math

import numpy as np

from .items import Inventory
from .physics import Body

EYE_HEIGHT = 1.62
SNEAK_EYE_HEIGHT = 1.27
MAX_AIR = 300


class Player:
    def __init__(self, pos: np.ndarray, yaw: float = 0.0):
        self.body = Body(pos, 0.3, 1.8)
        self.yaw = float(yaw)
        self.pitch = 0.0
        self.health = 20.0
        self.food = 20
        self.air = MAX_AIR
        self.alive = True
        self.inventory = Inventory()
        self.gui = None                     # the open screen (screens.Screen) or None
        self.open_container = None          # the block position of the open screen's block
        self.enchant_seed = 0               # Minecraft's per-player seed of the enchanting offers
        self.sneaking = False
        self.sprinting = False
        self.sleeping = False
        self.sleep_ticks = 0
        self.riding = None                  # a Boat
        self.break_target = None            # (x, y, z)
        self.break_progress = 0.0
        self.break_delay = 0
        self.last_broken = None             # (x, y, z) of the last block the player broke
        self.using = None                   # "bow" | "trident" | "shield" | None
        self.use_hand = "mainhand"
        self.use_ticks = 0
        self.use_repeat = 0
        self.attack_ticks = 100             # ticks since the last swing (attack cooldown)
        self.swing = 0                      # swing animation counter
        self.hurt_ticks = 0
        self.hurt_flash = 0
        self.spawn = np.array(pos, dtype=np.float64)
        self.deaths = 0
        self.night_vision = False

    @property
    def pos(self) -> np.ndarray:
        return self.body.pos

    @property
    def eye(self) -> np.ndarray:
        e = self.body.pos.copy()
        e[1] += 0.3 if self.sleeping else (SNEAK_EYE_HEIGHT if self.sneaking else EYE_HEIGHT)
        return e

    def look(self) -> np.ndarray:
        y, p = math.radians(self.yaw), math.radians(self.pitch)
        return np.array([-math.sin(y) * math.cos(p), -math.sin(p), math.cos(y) * math.cos(p)])

    def facing_face(self) -> int:
        """The horizontal face index (0 -x, 1 +x, 4 -z, 5 +z) the player looks towards."""
        d = self.look()
        if abs(d[0]) > abs(d[2]):
            return 1 if d[0] > 0 else 0
        return 5 if d[2] > 0 else 4

    @property
    def screen(self) -> str | None:
        """The open screen's name (inventory crafting_table furnace enchanting_table stonecutter chest) or None."""
        return self.gui.kind if self.gui is not None else None

    @property
    def blocking(self) -> bool:
        return self.using == "shield" and self.use_ticks >= 5
