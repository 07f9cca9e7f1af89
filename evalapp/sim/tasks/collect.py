"""Collect tasks implemented by the engine author as examples of the task interface:
collect_dirt and collect_wood. (Other collect tasks live in their own modules.)"""
from __future__ import annotations

import math

from .base import Precondition, Scorer, Task, register


class CollectDirtScorer(Scorer):
    """0 run away; 1 looked down (pitch >= 45); 2 dug down (broke a block below the feet);
    3 broke surface dirt and collected it (picked up dirt). Success = level 3."""

    def update(self, env, events):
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


class CollectWoodScorer(Scorer):
    """0 run away; 1 approached a tree (within 3 blocks of a log); 2 chopped and collected a log."""

    def update(self, env, events):
        if self.level < 1:
            w, p = env.world, env.player
            x0, y0, z0 = (int(math.floor(v)) for v in p.pos)
            found = False
            for dx in range(-3, 4):
                for dz in range(-3, 4):
                    for dy in range(0, 3):
                        if w.name(x0 + dx, y0 + dy, z0 + dz).endswith("_log"):
                            found = True
                            break
            if found:
                self.reach(1)
        if any(e.startswith("pickup:") and e.endswith("_log") for e in events):
            self.reach(2)
            self.success = True


@register
class CollectWood(Task):
    id = "collect_wood"
    precondition = Precondition(biome="forest", mainhand=("iron_axe", 1))
    scorer = CollectWoodScorer
