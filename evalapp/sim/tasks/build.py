"""Build tasks: build_pillar, dig_three_down_and_fill_one_up, build_gate.

The engine's ``place_block:<name>`` event says what was placed, not where. The scorers find the
cell the way the game's own crosshair does: a block is placed in front of the face the player
aims at, so right after the step the crosshair ray (which ran through that cell) ends on the new
block. Everything else comes from privileged state (position, pitch, the voxel grid).
"""
from __future__ import annotations

import math
from typing import TYPE_CHECKING

from ..blocks import SOLID
from ..raycast import ray_block
from .base import Precondition, Scorer, Task, register

if TYPE_CHECKING:
    from ..env import SimEnv
    from ..world import World

LOOK_DOWN_PITCH = 60.0       # degrees below the horizon ...
LOOK_DOWN_STEPS = 5          # ... held this many steps in a row: "looked down"
BLOCK_REACH = 4.5


def placed_cells(env: SimEnv, events: list[str], block: str) -> list[tuple[int, int, int]]:
    """Cells where the player placed ``block`` this step (at most one: one right-click a step)."""
    if f"place_block:{block}" not in events:
        return []
    p = env.player
    hit = ray_block(env.world, p.eye, p.look(), BLOCK_REACH + 0.5)
    if hit is None or env.world.name(*hit[:3]) != block:
        return []
    return [tuple(hit[:3])]


def feet_cell(env: SimEnv) -> tuple[int, int, int]:
    p = env.player
    return int(math.floor(p.pos[0])), int(math.floor(p.pos[1] + 1e-6)), int(math.floor(p.pos[2]))


def _look_down(scorer: Scorer, env: SimEnv) -> bool:
    n = scorer.state.get("down_steps", 0) + 1 if env.player.pitch >= LOOK_DOWN_PITCH else 0
    scorer.state["down_steps"] = n
    return n >= LOOK_DOWN_STEPS


def _run_below(placed: set, x: int, y: int, z: int) -> int:
    """How many self-placed cells stand contiguously from (x, y, z) downwards."""
    n = 0
    while (x, y - n, z) in placed:
        n += 1
    return n


# ------------------------------------------------------------------------------------- build_pillar
FEW_PILLAR_HEIGHT = 3        # a column of this many self-placed dirt blocks: "piled into pillars"
HIGH_PILLAR_HEIGHT = 10      # standing on top of one this tall: "a really high pillar"


class BuildPillarScorer(Scorer):
    """0 ran away; 1 looked down (pitch >= 60 for 5 steps); 2 placed dirt while in the air (jump and
    place); 3 piled self-placed dirt ``FEW_PILLAR_HEIGHT`` high in one column; 4 stands on top of a
    self-placed column ``HIGH_PILLAR_HEIGHT`` high. Success = level 4."""

    def update(self, env: SimEnv, events: list[str]) -> None:
        p = env.player
        placed = self.state.setdefault("placed", set())
        if _look_down(self, env):
            self.reach(1)
        for c in placed_cells(env, events, "dirt"):
            placed.add(c)
            if not p.body.on_ground:
                self.reach(2)
            if _run_below(placed, *c) >= FEW_PILLAR_HEIGHT:
                self.reach(3)
        if p.body.on_ground and placed:
            x, y, z = feet_cell(env)
            h = _run_below(placed, x, y - 1, z)
            self.state["standing_on"] = h
            if h >= HIGH_PILLAR_HEIGHT:
                self.reach(4)
                self.success = True


@register
class BuildPillar(Task):
    id = "build_pillar"
    precondition = Precondition(biome="plains", mainhand=("dirt", 64))
    scorer = BuildPillarScorer


# ------------------------------------------------------------------- dig_three_down_and_fill_one_up
DIGGABLE = ("grass_block", "dirt")
RAISE_PITCH = -30.0          # looking at least this far above the horizon: "raised the head"


class DigThreeFillOneScorer(Scorer):
    """0 ran away; 1 looked down; 2 dug three dirt (or grass) blocks straight down, one below the
    other, each from standing on it; 3 then raised the head (pitch <= -30) in the hole; 4 then placed
    dirt in the hole's column above the head, sealing it. Success (the paper's rule): level 4 - first
    three dirt blocks broken vertically below, then one dirt block seals the area above."""

    def update(self, env: SimEnv, events: list[str]) -> None:
        p = env.player
        if _look_down(self, env):
            self.reach(1)
        fx, fy, fz = feet_cell(env)
        for e in events:
            if e.startswith("mine_block:") and e[len("mine_block:"):] in DIGGABLE and p.last_broken is not None:
                x, y, z = p.last_broken
                # below the feet, in the column the player stands in (the player may have dropped
                # into the cell already, so the feet are at or above the broken cell)
                if (x, z) == (fx, fz) and y <= fy:
                    col = self.state.setdefault("cols", {}).setdefault((x, z), set())
                    col.add(y)
                    top = max(col)
                    if all(top - k in col for k in range(3)):
                        self.state["hole"] = (x, top, z)
                        self.reach(2)
        hole = self.state.get("hole")
        if hole is None:
            return
        hx, top, hz = hole
        in_hole = (fx, fz) == (hx, hz) and fy <= top - 1
        if in_hole and p.pitch <= RAISE_PITCH:
            self.state["raised"] = True
            self.reach(3)
        for (x, y, z) in placed_cells(env, events, "dirt"):
            if (x, z) == (hx, hz) and fy + 2 <= y <= top and self.state.get("raised"):
                self.reach(4)
                self.success = True


@register
class DigThreeDownAndFillOneUp(Task):
    id = "dig_three_down_and_fill_one_up"
    precondition = Precondition(biome="plains")
    scorer = DigThreeFillOneScorer


# --------------------------------------------------------------------------------------- build_gate
PILLAR_MIN = 2               # self-placed planks stacked on natural ground: a pillar
GATE_GAP = (1, 5)            # the opening between the two pillars, in blocks
OPENING_MIN = 2              # the lintel this far above the pillars' base (a player walks through)


def _pillars(placed: set, world: World) -> list[tuple[int, int, int, int]]:
    """(x, z, base_y, top_y) of every column of self-placed blocks, at least PILLAR_MIN high, that
    stands on natural (not self-placed) solid ground."""
    out = []
    cols: dict = {}
    for (x, y, z) in placed:
        cols.setdefault((x, z), []).append(y)
    for (x, z), ys in cols.items():
        ys = set(ys)
        for b in sorted(ys):
            if b - 1 in ys or not SOLID[world.get(x, b - 1, z)]:
                continue
            t = b
            while t + 1 in ys:
                t += 1
            if t - b + 1 >= PILLAR_MIN:
                out.append((x, z, b, t))
    return out


def find_gate(placed: set, world: World) -> tuple[tuple[int, int, int, int], tuple[int, int, int, int], int] | None:
    """The first (pillar_a, pillar_b, lintel_y) that forms an archway, or None."""
    ps = _pillars(placed, world)
    for i, a in enumerate(ps):
        for b in ps[i + 1:]:
            if a[0] == b[0]:
                axis, lo, hi = 2, min(a[1], b[1]), max(a[1], b[1])
            elif a[1] == b[1]:
                axis, lo, hi = 0, min(a[0], b[0]), max(a[0], b[0])
            else:
                continue
            if not GATE_GAP[0] <= hi - lo - 1 <= GATE_GAP[1]:
                continue
            for yl in range(max(a[2], b[2]) + OPENING_MIN, min(a[3], b[3]) + 1):
                cells = [(k, a[1]) if axis == 0 else (a[0], k) for k in range(lo + 1, hi)]
                if all((cx, yl, cz) in placed for cx, cz in cells) and \
                        not any(SOLID[world.get(cx, yl - 1, cz)] for cx, cz in cells):
                    return a, b, yl
    return None


class BuildGateScorer(Scorer):
    """0 placed no plank; 1 built one pillar (``PILLAR_MIN`` self-placed planks stacked on the ground);
    2 two pillars at least two blocks apart; 3 an archway: two pillars in line with a 1-5 block opening,
    joined by a lintel of self-placed planks at least ``OPENING_MIN`` above their base with the
    opening under it free. Success = level 3."""

    def update(self, env: SimEnv, events: list[str]) -> None:
        placed = self.state.setdefault("placed", set())
        new = placed_cells(env, events, "oak_planks")
        if not new:
            return
        placed.update(new)
        placed.intersection_update({c for c in placed if env.world.name(*c) == "oak_planks"})
        ps = _pillars(placed, env.world)
        if ps:
            self.reach(1)
        if any(max(abs(a[0] - b[0]), abs(a[1] - b[1])) >= 2 for i, a in enumerate(ps) for b in ps[i + 1:]):
            self.reach(2)
        if find_gate(placed, env.world) is not None:
            self.reach(3)
            self.success = True


@register
class BuildGate(Task):
    id = "build_gate"
    precondition = Precondition(biome="plains", mainhand=("oak_planks", 64))
    scorer = BuildGateScorer
