"""Explore the treasure: a village house stands in front of the spawn with a closed door and a chest inside
holding diamonds (worldgen's village)."""
from __future__ import annotations

from typing import TYPE_CHECKING

from .base import Precondition, Scorer, Task, register

if TYPE_CHECKING:
    from ..env import SimEnv

TREASURE = "diamond"


class TreasureScorer(Scorer):
    """0 ignore the house; 1 open the door; 2 enter the house; 3 open the chest; 4 the treasure in the inventory.
    Success = level 4."""

    def update(self, env: SimEnv, events: list[str]) -> None:
        if "open_door" in events:
            self.reach(1)
        x0, y0, z0, x1, y1, z1 = env.world.landmarks["house_box"]
        px, py, pz = env.player.pos
        if x0 < px < x1 + 1 and z0 + 1 <= pz < z1 and y0 - 0.5 <= py < y1:   # past the door, inside the walls
            self.reach(2)
        if "open_container:chest" in events:
            self.reach(3)
        if env.player.inventory.total(TREASURE) > 0:
            self.reach(4)
            self.success = True


@register
class ExploreTheTreasure(Task):
    id = "explore_the_treasure"
    precondition = Precondition(biome="village")
    scorer = TreasureScorer
