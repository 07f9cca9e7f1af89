"""Collect tasks: collect_dirt and collect_wood (the engine author's worked examples of the task
interface), collect_grass, collect_seagrass and collect_wool."""
from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from ..world import SEA_LEVEL
from .base import MobSpawn, Precondition, Scorer, Task, log_columns, register

if TYPE_CHECKING:
    from ..env import SimEnv


class CollectDirtScorer(Scorer):
    """0 run away; 1 looked down (pitch >= 45); 2 dug down (broke a block below the feet);
    3 broke surface dirt and collected it (picked up dirt). Success = level 3."""

    def update(self, env: SimEnv, events: list[str]) -> None:
        p = env.player
        if p.pitch >= 45:
            self.reach(1)
        feet = math.floor(p.pos[1] + 1e-6)
        for e in events:
            if e.startswith("mine_block:") and p.last_broken is not None and p.last_broken[1] < feet:
                self.reach(2)
            if e == "pickup:dirt":
                self.reach(3)
                self.success = True


@register
class CollectDirt(Task):
    id = "collect_dirt"
    precondition = Precondition(biome="plains")
    scorer = CollectDirtScorer


APPROACH_NEAR = 3.0       # within this many blocks (horizontally) of a trunk ...
APPROACH_GAIN = 1.5       # ... that is this much nearer than at the spawn: "approached a tree"
TRUNK_SEARCH = 48         # trunks this far from the spawn are the ones an episode can approach


class CollectWoodScorer(Scorer):
    """0 run away; 1 approached a tree: came within ``APPROACH_NEAR`` blocks of a trunk, at least
    ``APPROACH_GAIN`` blocks nearer to it than at the spawn (a tree the spawn stands next to is not
    approached by standing still); 2 chopped and collected a log. Success = level 2."""

    def update(self, env: SimEnv, events: list[str]) -> None:
        if self.level < 1:
            if "trunks" not in self.state:
                trunks = log_columns(env.world, env.start_pos, TRUNK_SEARCH)
                self.state["trunks"] = trunks
                self.state["trunk_start"] = np.hypot(trunks[:, 0] - env.start_pos[0], trunks[:, 1] - env.start_pos[2])
            trunks, d0 = self.state["trunks"], self.state["trunk_start"]
            p = env.player.pos
            d = np.hypot(trunks[:, 0] - p[0], trunks[:, 1] - p[2])
            if np.any((d <= APPROACH_NEAR) & (d <= d0 - APPROACH_GAIN)):
                self.reach(1)
        if any(e.startswith("pickup:") and e.endswith("_log") for e in events):
            self.reach(2)
            self.success = True


@register
class CollectWood(Task):
    id = "collect_wood"
    precondition = Precondition(biome="forest", mainhand=("iron_axe", 1))
    scorer = CollectWoodScorer


# ---------------------------------------------------------------------------------------------------
# collect_grass, collect_seagrass, collect_wool
GRASS_FIELD = 12          # "a large field": this many grass plants / grass blocks broken


class CollectGrassScorer(Scorer):
    """0 run away; 1 broke a grass (the weed, or a grass block); 2 broke ``GRASS_FIELD`` of them.
    Success = level 2."""

    def update(self, env: SimEnv, events: list[str]) -> None:
        n = self.state.get("broken", 0) + sum(1 for e in events if e in ("mine_block:grass", "mine_block:grass_block"))
        self.state["broken"] = n
        if n >= 1:
            self.reach(1)
        if n >= GRASS_FIELD:
            self.reach(2)
            self.success = True


@register
class CollectGrass(Task):
    id = "collect_grass"
    precondition = Precondition(biome="plains")
    scorer = CollectGrassScorer


DIVE_DEPTH = 1.5          # eyes this far below the water surface count as diving


class CollectSeagrassScorer(Scorer):
    """0 walked on the land; 1 swam (body in water); 2 dived (eyes under water, at least
    ``DIVE_DEPTH`` below the surface); 3 broke a seagrass block. Success = level 3."""

    def update(self, env: SimEnv, events: list[str]) -> None:
        p = env.player
        if p.body.in_water:
            self.reach(1)
        if p.body.eyes_in_water and p.eye[1] <= SEA_LEVEL + 1 - DIVE_DEPTH:
            self.reach(2)
        if "mine_block:seagrass" in events:
            self.reach(3)
            self.success = True


@register
class CollectSeagrass(Task):
    id = "collect_seagrass"
    precondition = Precondition(biome="sea")
    scorer = CollectSeagrassScorer


class CollectWoolScorer(Scorer):
    """0 ignored the sheep; 1 dyed a sheep; 2 sheared a sheep; 3 sheared a sheep that had been dyed
    before (the paper's rule: dye, then shear). Success = level 3."""

    def update(self, env: SimEnv, events: list[str]) -> None:
        from ..entities import Sheep

        if "dye_entity:sheep" in events:
            self.reach(1)
        seen = self.state.setdefault("sheared", set())
        for e in env.entities:
            if isinstance(e, Sheep) and e.sheared and e.id not in seen:
                seen.add(e.id)
                self.reach(2)
                if e.dyed:                 # dyed before this step's shearing: dye and shear never share a step
                    self.reach(3)
                    self.success = True


@register
class CollectWool(Task):
    id = "collect_wool"
    precondition = Precondition(biome="plains", mainhand=("shears", 1), offhand=("blue_dye", 64),
                                mobs=[MobSpawn("sheep", 5, "near")])
    scorer = CollectWoolScorer
