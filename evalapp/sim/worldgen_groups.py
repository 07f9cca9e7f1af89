"""The worlds of the group starts (evalapp/sim/tasks/groups.py) that no single-task biome provides.

``coast`` (the collect group): a sandy sea ahead of the spawn (+z) with seagrass on its floor, a grass field
strewn with grass around the spawn and a wood beginning a few blocks to the left (+x): dirt, logs, grass, seagrass
and (with the start's sheep) wool are all within reach.

``highlands`` (the explore group): the stone shore's climbable mountain behind the spawn (-z) and the sea ahead,
with a village house (door, chest, treasure) on level ground off to the left (+x); the spawn faces along the
coast (-x), the open way to run. The mountain's flank is the rock to tunnel into.

Both are built from the single-task biomes' parts (``_shore``, ``_place_trees``, ``build_house``), in other places,
so a reference video recorded in a task's own biome never shows the start it is played from.
"""
from __future__ import annotations

import numpy as np

from .blocks import BLOCKS as B
from .world import World
from .worldgen import _jittered, _place_trees, _set_spawn, _shore, build_house

COAST_INLAND = 9           # the spawn stands this many blocks inland of the coastline
WOOD_X = 5                 # coast: trees stand in columns x > spawn x + this ...
WOOD_DEPTH = 40            # ... up to this far inland
MOUNTAIN_Z = 30           # highlands: the mountain's centre, inland of the world's centre (its foot ends before the beach)
HOUSE_DX = 24              # highlands: the house's door column, east (+x) of the spawn
HOUSE_DZ = -8              # ... and its front wall, relative to the spawn's z


def _offsets(w: World, c: int) -> tuple[np.ndarray, np.ndarray]:
    """Signed, wrapped x and z offsets of every column from (c, c)."""
    xx, zz = np.meshgrid(np.arange(w.sx), np.arange(w.sz), indexing="ij")
    return (xx - c + w.sx // 2) % w.sx - w.sx // 2, (zz - c + w.sz // 2) % w.sz - w.sz // 2


def coast(w: World, rng: np.random.Generator, c: int) -> None:
    h = _shore(w, rng, c, "sand")
    sz = int(w.landmarks["coast_z"]) - COAST_INLAND
    xs, zs = _jittered(rng, w.sx, 4, 0.8)
    dx = (xs - c + w.sx // 2) % w.sx - w.sx // 2
    inland = int(w.landmarks["coast_z"]) - zs
    keep = (dx > WOOD_X) & (dx < 60) & (inland > 7) & (inland < WOOD_DEPTH)
    xs, zs = np.append(xs[keep], c + WOOD_X + 1), np.append(zs[keep], sz - 2)   # one tree certainly near
    w.landmarks["trees"] = _place_trees(w, rng, h, xs, zs)
    _set_spawn(w, c, sz, 0.0)


def _level_site(w: World, x0: int, x1: int, z0: int, z1: int, g: int) -> None:
    """Make the columns x0..x1, z0..z1 level ground with its surface block at g - 1 (grass on dirt on stone)."""
    col = w.blocks[x0:x1 + 1, :, z0:z1 + 1]
    col[:, g:, :] = 0
    col[:, 1:g - 4, :] = B["stone"]
    col[:, g - 4:g - 1, :] = B["dirt"]
    col[:, g - 1, :] = B["grass_block"]


def highlands(w: World, rng: np.random.Generator, c: int) -> None:
    _shore(w, rng, c, "stone", mountain=True, sea_beside_mountain=True, mountain_z=MOUNTAIN_Z)
    sz = int(w.landmarks["coast_z"]) - 5
    hx, hz = c + HOUSE_DX, sz + HOUSE_DZ
    g = int(w.surface_y(hx, hz - 3))
    _level_site(w, hx - 5, hx + 5, hz - 8, hz + 7, g)
    build_house(w, hx, hz, g)
    _set_spawn(w, c, sz, 90.0)          # facing -x, along the coast


BUILDERS = {"coast": coast, "highlands": highlands}
