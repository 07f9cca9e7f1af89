"""Deterministic biome generation from a seed.

Each task asks for the biome the player spawns in; ``generate(biome, seed)`` (evalapp/sim/generate.py) builds a whole
wrapped world around that biome with the landmark the task needs (trees, the sea, a climbable
mountain, a deep cave, a village house with a door) placed in front of the spawn point.
``forest_edge`` is the shared start of many tasks at once (evalapp/sim/tasks/shared.py): an open
grass field with a tree line on one side (+x), a sand patch and a stone outcrop on the other. ``coast`` and
``highlands`` (evalapp/sim/worldgen_groups.py) are the group starts' own worlds (evalapp/sim/tasks/groups.py).
Noise is periodic so the wrapped world has no seams. Everything is vectorised NumPy: a world
takes well under a second.
"""
from __future__ import annotations

import numpy as np

from .blocks import BLOCKS as B
from .world import SEA_LEVEL, World

def periodic_noise(rng: np.random.Generator, size: int, cell: int) -> np.ndarray:
    """Smooth value noise in [0, 1) on a size x size torus with feature size ``cell``."""
    n = max(1, size // cell)
    grid = rng.random((n, n))
    c = np.arange(size) / cell
    i0 = np.floor(c).astype(int) % n
    i1 = (i0 + 1) % n
    f = c - np.floor(c)
    f = f * f * (3 - 2 * f)
    a = grid[i0][:, i0] * (1 - f)[None, :] + grid[i0][:, i1] * f[None, :]
    b = grid[i1][:, i0] * (1 - f)[None, :] + grid[i1][:, i1] * f[None, :]
    return a * (1 - f)[:, None] + b * f[:, None]


def _fill_columns(w: World, h: np.ndarray, top: np.ndarray, sub: np.ndarray, sub_depth: int = 3) -> None:
    """Stone up to the surface, ``sub`` blocks below the top, ``top`` on the surface, bedrock at 0."""
    y = np.arange(w.sy)[None, :, None]
    H = h[:, None, :]
    blocks = np.where(y < H - 1 - sub_depth, B["stone"], 0)
    blocks = np.where((y >= H - 1 - sub_depth) & (y < H - 1), sub[:, None, :], blocks)
    blocks = np.where(y == H - 1, top[:, None, :], blocks)
    blocks[:, 0, :] = B["bedrock"]
    w.blocks[:] = blocks.astype(np.uint8)


def _scatter_plants(w: World, rng: np.random.Generator, h: np.ndarray, mask: np.ndarray,
                    probs: dict[str, float]) -> None:
    r = rng.random(h.shape)
    acc = 0.0
    xs_all, zs_all = np.nonzero(mask)
    for name, p in probs.items():
        sel = (r >= acc) & (r < acc + p) & mask
        xs, zs = np.nonzero(sel)
        ok = h[xs, zs] < w.sy
        w.blocks[xs[ok], h[xs[ok], zs[ok]], zs[ok]] = B[name]
        acc += p


_LEAF_OFFSETS = np.array([(dx, dy, dz) for dy in (-2, -1) for dx in range(-2, 3) for dz in range(-2, 3)
                          if not (abs(dx) == 2 and abs(dz) == 2)] +
                         [(dx, 0, dz) for dx in (-1, 0, 1) for dz in (-1, 0, 1)] +
                         [(0, 1, 0), (1, 1, 0), (-1, 1, 0), (0, 1, 1), (0, 1, -1)], dtype=int)


def _place_trees(w: World, rng: np.random.Generator, h: np.ndarray, xs: np.ndarray,
                 zs: np.ndarray) -> list[tuple[int, int, int]]:
    """Oak and birch trees at columns (xs, zs) standing on the surface; vectorised."""
    if len(xs) == 0:
        return []
    heights = rng.integers(4, 7, len(xs))
    birch = rng.random(len(xs)) < 0.25
    base = h[xs, zs]
    # leaves first (trunks overwrite them)
    tops = base + heights
    lx = (xs[:, None] + _LEAF_OFFSETS[None, :, 0]) % w.sx
    ly = tops[:, None] + _LEAF_OFFSETS[None, :, 1]
    lz = (zs[:, None] + _LEAF_OFFSETS[None, :, 2]) % w.sz
    leaf = np.where(birch[:, None], B["birch_leaves"], B["oak_leaves"]).repeat(len(_LEAF_OFFSETS), 1)
    ok = (ly < w.sy) & (w.blocks[lx, np.clip(ly, 0, w.sy - 1), lz] == 0)
    w.blocks[lx[ok], ly[ok], lz[ok]] = leaf[ok]
    trunks = []
    for i in range(len(xs)):
        log = B["birch_log"] if birch[i] else B["oak_log"]
        y0, y1 = int(base[i]), int(min(tops[i], w.sy))
        w.blocks[xs[i], y0:y1, zs[i]] = log
        w.blocks[xs[i], y0 - 1, zs[i]] = B["dirt"]
        trunks.append((int(xs[i]), y0, int(zs[i])))
    return trunks


def _jittered(rng: np.random.Generator, size: int, spacing: int, p: float,
              exclude_center: tuple[int, int] | None = None, radius: float = 0) -> tuple[np.ndarray, np.ndarray]:
    g = np.arange(0, size, spacing)
    gx, gz = np.meshgrid(g, g, indexing="ij")
    gx = (gx + rng.integers(0, spacing - 1, gx.shape)) % size
    gz = (gz + rng.integers(0, spacing - 1, gz.shape)) % size
    keep = rng.random(gx.shape) < p
    if exclude_center is not None:
        cx, cz = exclude_center
        d = np.hypot(gx - cx, gz - cz)
        keep &= d > radius
    return gx[keep], gz[keep]


def _terrain(rng: np.random.Generator, size: int, base: float, amp1: float, amp2: float) -> np.ndarray:
    return (base + amp1 * periodic_noise(rng, size, 64) + amp2 * periodic_noise(rng, size, 16)).astype(int)


def _full(w: World, name: str) -> np.ndarray:
    """An x-by-z array of block ``name`` (the top or sub layer for ``_fill_columns``)."""
    return np.full((w.sx, w.sz), B[name])


def _grass_world(w: World, rng: np.random.Generator, c: int,
                 flat_radius: float = 10) -> tuple[np.ndarray, np.ndarray]:
    size = w.sx
    h = _terrain(rng, size, SEA_LEVEL + 2, 6, 2)
    xx, zz = np.meshgrid(np.arange(size), np.arange(size), indexing="ij")
    d = np.hypot(xx - c, zz - c)
    hc = h[c, c]
    blend = np.clip((d - flat_radius) / 12.0, 0, 1)            # flatten around the spawn
    h = np.round(hc * (1 - blend) + h * blend).astype(int)
    _fill_columns(w, h, _full(w, "grass_block"), _full(w, "dirt"))
    return h, d


def _set_spawn(w: World, x: int, z: int, yaw: float = 0.0) -> None:
    y = w.surface_y(x, z)
    w.spawn = (x + 0.5, float(y), z + 0.5)
    w.spawn_yaw = yaw


def _plains(w: World, rng: np.random.Generator, c: int) -> None:
    h, d = _grass_world(w, rng, c)
    _scatter_plants(w, rng, h, d > 1.5, {"grass": 0.28, "dandelion": 0.02, "poppy": 0.015, "cornflower": 0.01})
    xs, zs = _jittered(rng, w.sx, 16, 0.35, (c, c), 14)
    _place_trees(w, rng, h, xs, zs)
    _set_spawn(w, c, c)


def _forest(w: World, rng: np.random.Generator, c: int) -> None:
    h, d = _grass_world(w, rng, c, flat_radius=6)
    xs, zs = _jittered(rng, w.sx, 5, 0.75, (c, c), 2.5)
    # make sure a tree stands right in front of the player (facing +z)
    xs = np.append(xs, c)
    zs = np.append(zs, c + 4)
    _scatter_plants(w, rng, h, d > 1.5, {"grass": 0.12, "poppy": 0.01})
    trunks = _place_trees(w, rng, h, xs, zs)
    w.landmarks["trees"] = trunks
    _set_spawn(w, c, c, 0.0)


def _shore(w: World, rng: np.random.Generator, c: int, shore_block: str, mountain: bool = False,
           sea_beside_mountain: bool = False, mountain_z: int = 22) -> np.ndarray:
    """Land for z < c + ~4, a beach, then sea for z beyond; the sea floor slopes down to about 12 deep.
    With ``mountain`` the mountain's floor (sea level + 2) covers the sea as well, as stone_shore has always been
    generated; ``sea_beside_mountain`` raises the ground only under the mountain, so the sea stays. The mountain
    stands ``mountain_z`` blocks inland (-z) of the world's centre."""
    size = w.sx
    xx, zz = np.meshgrid(np.arange(size), np.arange(size), indexing="ij")
    coast = c + 4 + (4 * periodic_noise(rng, size, 32))[:, 0:1]           # wobbly coastline per x
    dz = zz - coast                                                         # > 0: sea side
    # the sea band wraps: sea for 0 < dz < 100
    land = _terrain(rng, size, SEA_LEVEL + 2, 5, 2)
    sea_depth = np.clip(dz * 0.6, 0, 11) + 2 * periodic_noise(rng, size, 8)
    ramp = np.clip((-dz - 5) / 12.0, 0, 1)                                 # beach rises smoothly into land
    land_near = SEA_LEVEL + 2 + (land - SEA_LEVEL - 2) * ramp
    h = np.where(dz > 0, SEA_LEVEL + 1 - sea_depth, land_near).astype(int)
    far = dz > 100
    h = np.where(far, land, h)
    top = np.where(dz > -5, B[shore_block], B["grass_block"])
    top = np.where((dz > 0) & (rng.random((size, size)) < 0.3), B["gravel"], top)
    top = np.where(far, B["grass_block"], top)
    sub = np.where(dz > -5, B[shore_block] if shore_block != "stone" else B["stone"], B["dirt"])
    if mountain:
        mx, mz = c, c - mountain_z
        r = np.hypot(xx - mx, zz - mz)
        m = np.clip(1 - r / 28.0, 0, None) * 24 + np.where(r < 28, 1.5 * periodic_noise(rng, size, 8), 0)
        raised = np.maximum(h, (SEA_LEVEL + 2 + m).astype(int))
        h = np.where(r < 28, raised, h) if sea_beside_mountain else raised
        rocky = r < 28
        top = np.where(rocky, np.where(m > 16, B["snow_block"], np.where(m > 8, B["stone"], B["grass_block"])), top)
        top = np.where(rocky & (rng.random((size, size)) < 0.15), B["gravel"], top)
        sub = np.where(rocky, B["stone"], sub)
        peak = np.unravel_index(np.argmax(np.where(r < 6, h, 0)), h.shape)
        w.landmarks["mountain_top"] = (int(peak[0]), int(h[peak]), int(peak[1]))
        w.landmarks["mountain_center"] = (mx, mz)
    _fill_columns(w, h, top, sub)
    # water up to sea level
    y = np.arange(w.sy)[None, :, None]
    water = (y >= h[:, None, :]) & (y <= SEA_LEVEL) & (w.blocks == 0)
    w.blocks[water] = B["water"]
    # seagrass on the sea floor
    floor = (dz > 3) & (h < SEA_LEVEL - 1) & (~far) & (rng.random((size, size)) < 0.35)
    fx, fz = np.nonzero(floor)
    w.blocks[fx, h[fx, fz], fz] = B["seagrass"]
    landmask = (dz < -6) | far
    if shore_block == "sand":
        _scatter_plants(w, rng, h, landmask & (np.hypot(xx - c, zz - c) > 2), {"grass": 0.2, "dandelion": 0.02})
    w.landmarks["coast_z"] = float(coast[c, 0])
    return h


def _sea(w: World, rng: np.random.Generator, c: int) -> None:
    _shore(w, rng, c, "sand")
    _set_spawn(w, c, int(w.landmarks["coast_z"]) - 3, 0.0)


def _stone_shore(w: World, rng: np.random.Generator, c: int) -> None:
    _shore(w, rng, c, "stone", mountain=True)
    _set_spawn(w, c, int(w.landmarks["coast_z"]) - 3, 180.0)        # facing -z: the mountain


def _cave(w: World, rng: np.random.Generator, c: int) -> None:
    size = w.sx
    h = _terrain(rng, size, 52, 5, 2)
    _fill_columns(w, h, _full(w, "grass_block"), _full(w, "dirt"))
    # ores and gravel in the stone
    r = rng.random(w.blocks.shape)
    stone = w.blocks == B["stone"]
    w.blocks[stone & (r < 0.012)] = B["coal_ore"]
    w.blocks[stone & (r > 0.994)] = B["iron_ore"]
    w.blocks[stone & (r > 0.5) & (r < 0.503)] = B["gravel"]
    # a long winding tunnel along x through the spawn, plus a chamber around the spawn
    cy = 14
    zc = c + 6 * (periodic_noise(rng, size, 32)[:, 0] - 0.5)
    yc = cy + 3 * (periodic_noise(rng, size, 32)[0, :] - 0.5)
    rad = 2.2 + 1.5 * periodic_noise(rng, size, 16)[:, 5]
    ylim = 28                                   # the cave lives below y = 28: only that slab is computed
    X, Y, Z = np.meshgrid(np.arange(size), np.arange(ylim), np.arange(size), indexing="ij", sparse=True)
    d = np.sqrt(((Z - zc[:, None, None]) / 1.4) ** 2 + ((Y - yc[:, None, None]) / 1.0) ** 2)
    tunnel = (d < rad[:, None, None]) & (np.abs(X - c) < 70)
    chamber = ((X - c) ** 2 / 49 + (Y - cy - 1) ** 2 / 9 + (Z - c) ** 2 / 49) < 1
    cave = (tunnel | chamber) & (Y > 4)
    w.blocks[:, :ylim][cave] = 0
    # flatten the chamber floor
    fl = int(cy - 2)
    w.blocks[c - 4:c + 5, fl - 1, c - 4:c + 5] = B["stone"]
    w.blocks[c - 4:c + 5, fl:fl + 4, c - 4:c + 5] = np.where(
        w.blocks[c - 4:c + 5, fl:fl + 4, c - 4:c + 5] == B["bedrock"], B["bedrock"], 0)
    w.spawn = (c + 0.5, float(fl), c + 0.5)
    w.spawn_yaw = 90.0        # facing -x along the tunnel
    w.landmarks["cave_floor_y"] = fl
    w.landmarks["surface_y"] = int(h[c, c])


def _village(w: World, rng: np.random.Generator, c: int) -> None:
    h, d = _grass_world(w, rng, c, flat_radius=14)
    _scatter_plants(w, rng, h, d > 12, {"grass": 0.25, "dandelion": 0.02, "poppy": 0.02})
    xs, zs = _jittered(rng, w.sx, 16, 0.35, (c, c), 22)
    _place_trees(w, rng, h, xs, zs)
    g = int(h[c, c])
    build_house(w, c, c + 6, g)
    # gravel path to the door
    for z in range(c + 1, c + 6):
        w.blocks[c, g - 1, z] = B["gravel"]
        w.blocks[c, g, z] = 0
    _set_spawn(w, c, c, 0.0)


def build_house(w: World, c: int, z0: int, g: int) -> None:
    """A 7 x 7 log-and-plank house on floor height ``g``, its front wall at ``z0`` (facing -z) centred on x = ``c``,
    a door in the middle of the front wall and a chest inside holding the treasure; sets the house landmarks."""
    x0, x1, z1 = c - 3, c + 3, z0 + 6
    for x in range(x0, x1 + 1):
        for z in range(z0, z1 + 1):
            w.blocks[x, g - 1, z] = B["cobblestone"]
            edge = x in (x0, x1) or z in (z0, z1)
            corner = x in (x0, x1) and z in (z0, z1)
            for y in range(g, g + 4):
                if corner:
                    w.blocks[x, y, z] = B["oak_log"]
                elif edge:
                    window = y == g + 1 and (x in (x0, x1) and z == z0 + 3 or z == z1 and x == c)
                    w.blocks[x, y, z] = B["glass"] if window else B["oak_planks"]
                else:
                    w.blocks[x, y, z] = 0
    for i in range(4):   # stepped roof
        for x in range(x0 - 1 + i, x1 + 2 - i):
            for z in range(z0 - 1 + i, z1 + 2 - i):
                w.blocks[x, g + 4 + i, z] = B["oak_planks"] if i < 3 else B["oak_log"]
    # door in the middle of the front wall
    w.blocks[c, g, z0] = B["oak_door_lower"]
    w.blocks[c, g + 1, z0] = B["oak_door_upper"]
    # chest inside with the treasure
    w.blocks[c, g, z1 - 1] = B["chest"]
    w.meta[c, g, z1 - 1] = 4        # front faces -z (towards the door)
    from .items import Container, ItemStack
    chest = Container(27)
    chest.slots[13] = ItemStack("diamond", 3)
    chest.slots[4] = ItemStack("iron_ingot", 5)
    w.block_entities[(c, g, z1 - 1)] = chest
    w.landmarks["house_door"] = (c, g, z0)
    w.landmarks["house_chest"] = (c, g, z1 - 1)
    w.landmarks["house_box"] = (x0, g, z0, x1, g + 4, z1)


def _flat(w: World, rng: np.random.Generator, c: int) -> None:
    """A flat grass world (surface at y = 32) without plants: the test bench for mechanics."""
    h = np.full((w.sx, w.sz), 33)
    _fill_columns(w, h, _full(w, "grass_block"), _full(w, "dirt"))
    _set_spawn(w, c, c, 0.0)


FOREST_EDGE_X = 5          # trees stand in columns x > spawn x + this (the tree line on the player's left)


def _forest_edge(w: World, rng: np.random.Generator, c: int) -> None:
    """The shared start: the player faces +z across an open, gently rolling grass field strewn with grass and a
    few flowers (collect_grass, collect_dirt, digging, pillars, animals, running); a tree line begins about 5
    blocks to the left (+x: yaw 0 faces +z, so +x is on the left) and stays dense beyond (collect_wood,
    set_fires); a sand patch lies ahead-right and a small stone outcrop behind-right."""
    size = w.sx
    h, d = _grass_world(w, rng, c, flat_radius=8)
    xx, zz = np.meshgrid(np.arange(size), np.arange(size), indexing="ij")
    dx = (xx - c + size // 2) % size - size // 2          # signed, wrapped offsets from the spawn
    dz = (zz - c + size // 2) % size - size // 2
    top = np.full((size, size), B["grass_block"])
    sub = np.full((size, size), B["dirt"])
    sand = np.hypot(dx + 9, dz - 7) < 3.5 + periodic_noise(rng, size, 4)
    top[sand], sub[sand] = B["sand"], B["sand"]
    rock = np.hypot(dx + 8, dz + 6) < 3.0
    h = np.where(rock, h + 1 + (np.hypot(dx + 8, dz + 6) < 1.6), h)
    top[rock], sub[rock] = B["stone"], B["stone"]
    _fill_columns(w, h, top, sub)
    field = (dx <= FOREST_EDGE_X - 1) & (d > 1.5) & ~sand & ~rock
    _scatter_plants(w, rng, h, field, {"grass": 0.25, "dandelion": 0.015, "poppy": 0.01})
    xs, zs = _jittered(rng, size, 4, 0.8)
    wood = (((xs - c + size // 2) % size - size // 2) > FOREST_EDGE_X) & \
        (((xs - c + size // 2) % size - size // 2) < 60)
    xs, zs = xs[wood], zs[wood]
    xs, zs = np.append(xs, c + FOREST_EDGE_X + 1), np.append(zs, c + 2)   # one tree certainly near
    w.landmarks["trees"] = _place_trees(w, rng, h, xs, zs)
    w.landmarks["sand"] = (c - 9, c + 7)
    w.landmarks["stone"] = (c - 8, c - 6)
    _set_spawn(w, c, c, 0.0)


# the tasks' own biomes, by name (evalapp/sim/generate.py joins them with the group starts')
BUILDERS = {"plains": _plains, "forest": _forest, "sea": _sea, "stone_shore": _stone_shore, "cave": _cave,
            "village": _village, "flat": _flat, "forest_edge": _forest_edge}
