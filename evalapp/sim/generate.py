"""One world from a biome's name and a seed: the builders of :mod:`.worldgen` (the tasks' own biomes) and
:mod:`.worldgen_groups` (the group starts' biomes) behind one call, so neither builder module imports the other's."""
from __future__ import annotations

import numpy as np

from ..suggest import did_you_mean
from . import worldgen, worldgen_groups
from .world import SIZE_XZ, SIZE_Y, World

BIOMES = ("plains", "forest", "sea", "stone_shore", "cave", "village", "flat", "forest_edge", "coast", "highlands")


def generate(biome: str, seed: int, size_xz: int = SIZE_XZ, size_y: int = SIZE_Y) -> World:
    """Build the world for ``biome`` from ``seed``. The player spawns near the centre, facing the landmark."""
    if biome not in BIOMES:
        raise ValueError(f"unknown biome {biome!r}{did_you_mean(biome, BIOMES)} (choose one of {', '.join(BIOMES)})")
    rng = np.random.default_rng([int(seed), BIOMES.index(biome)])
    w = World(size_xz, size_y)
    w.biome = biome
    c = size_xz // 2
    {**worldgen.BUILDERS, **worldgen_groups.BUILDERS}[biome](w, rng, c)
    w.recompute_heightmap()
    w.recompute_max_y()
    w.changes.clear()
    return w
