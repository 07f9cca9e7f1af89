"""Explore tasks: run_and_explore, climb_the_mountain, mine_horizontally, travel_by_boat.

Each scorer reads privileged state (the player's position, the world's landmarks, the boat) and the
step's events, and keeps the highest rung of the task's rubric ladder reached so far.
"""
from __future__ import annotations

import math
from typing import TYPE_CHECKING

from .base import Precondition, Scorer, Task, horizontal_distance, register

if TYPE_CHECKING:
    from ..env import SimEnv

EXPLORE_DISTANCE = 60.0     # blocks from the spawn (horizontal) that count as "explored far"


class RunAndExploreScorer(Scorer):
    """0 stayed near the spawn; 1 got ``EXPLORE_DISTANCE`` blocks (horizontally) away from it.
    ``state["max_distance"]`` holds the farthest distance so far. Success = level 1."""

    def update(self, env: SimEnv, events: list[str]) -> None:
        d = horizontal_distance(env.player.pos, env.start_pos)
        self.state["max_distance"] = max(self.state.get("max_distance", 0.0), d)
        if d >= EXPLORE_DISTANCE:
            self.reach(1)
            self.success = True


@register
class RunAndExplore(Task):
    id = "run_and_explore"
    precondition = Precondition(biome="plains")
    scorer = RunAndExploreScorer


APPROACH_GAIN = 5.0         # blocks closer to the summit than at the spawn: "approached"
APPROACH_RADIUS = 16.0      # or this close (horizontally) to the summit
CLIMB_HEIGHT = 4            # blocks above the spawn height, on the mountain: "climbing"
MOUNTAIN_RADIUS = 28.0      # the worldgen's mountain footprint


class ClimbTheMountainScorer(Scorer):
    """0 ran away; 1 approached the mountain (``APPROACH_GAIN`` blocks closer to the summit than at the
    spawn, or within ``APPROACH_RADIUS``); 2 climbing (feet ``CLIMB_HEIGHT`` blocks above the spawn,
    on the mountain); 3 at the top (feet within 1 block of the summit's standing height).
    Success = level 3."""

    def update(self, env: SimEnv, events: list[str]) -> None:
        top = env.world.landmarks["mountain_top"]          # (x, y, z): y is the standing height
        mx, mz = env.world.landmarks["mountain_center"]
        p = env.player.pos
        summit = (top[0] + 0.5, 0.0, top[2] + 0.5)
        d = horizontal_distance(p, summit)
        if "start_distance" not in self.state:
            self.state["start_distance"] = horizontal_distance(env.start_pos, summit)
        if d <= self.state["start_distance"] - APPROACH_GAIN or d <= APPROACH_RADIUS:
            self.reach(1)
        on_mountain = math.hypot(p[0] - mx - 0.5, p[2] - mz - 0.5) < MOUNTAIN_RADIUS
        if on_mountain and p[1] >= env.start_pos[1] + CLIMB_HEIGHT:
            self.reach(2)
        if on_mountain and p[1] >= top[1] - 1 and env.player.body.on_ground:
            self.reach(3)
            self.success = True


@register
class ClimbTheMountain(Task):
    id = "climb_the_mountain"
    precondition = Precondition(biome="stone_shore")
    scorer = ClimbTheMountainScorer


STONES = ("stone", "cobblestone", "mossy_cobblestone", "coal_ore", "iron_ore")
TUNNEL_COLUMNS = 6          # distinct columns mined at the same feet height ...
TUNNEL_LENGTH = 5           # ... spanning at least this many blocks along x or z: "mined horizontally"


class MineHorizontallyScorer(Scorer):
    """0 ran away; 1 broke stone (or an ore); 2 dug down (broke a block below the feet); 3 mined
    horizontally: broke blocks at feet or head height in ``TUNNEL_COLUMNS`` distinct columns, all at
    the same feet height and underground, spanning ``TUNNEL_LENGTH`` blocks. Success = level 3."""

    def update(self, env: SimEnv, events: list[str]) -> None:
        p, w = env.player, env.world
        broken = [e[len("mine_block:"):] for e in events if e.startswith("mine_block:")]
        if not broken or p.last_broken is None:
            return
        if any(b in STONES for b in broken):
            self.reach(1)
        x, y, z = p.last_broken
        feet = math.floor(p.pos[1] + 1e-6)
        if y < feet:
            self.reach(2)
        underground = y < w.heightmap[w.wrap(x, z)] - 2
        if y in (feet, feet + 1) and underground:
            cols = self.state.setdefault("columns", {}).setdefault(feet, set())
            cols.add((x, z))
            xs = [c[0] for c in cols]
            zs = [c[1] for c in cols]
            if len(cols) >= TUNNEL_COLUMNS and max(max(xs) - min(xs), max(zs) - min(zs)) + 1 >= TUNNEL_LENGTH:
                self.reach(3)
                self.success = True


@register
class MineHorizontally(Task):
    id = "mine_horizontally"
    precondition = Precondition(biome="cave", mainhand=("iron_pickaxe", 1))
    scorer = MineHorizontallyScorer


ROW_DISTANCE = 10.0         # blocks rowed on the water: "rowed"


class TravelByBoatScorer(Scorer):
    """0 did not place the boat; 1 placed it on the water; 2 boarded a boat on the water; 3 rowed it
    ``ROW_DISTANCE`` blocks through the water. Success = level 3."""

    def update(self, env: SimEnv, events: list[str]) -> None:
        if "place_entity:boat" in events:
            self.reach(1)
        boat = env.player.riding
        if boat is None or not boat.body.in_water:
            return
        self.reach(2)
        if boat.distance_rowed >= ROW_DISTANCE:
            self.reach(3)
            self.success = True


@register
class TravelByBoat(Task):
    id = "travel_by_boat"
    precondition = Precondition(biome="sea", mainhand=("oak_boat", 1))
    scorer = TravelByBoatScorer
