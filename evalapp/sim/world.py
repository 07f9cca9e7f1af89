"""The voxel world: a fixed-size NumPy grid that wraps around in x and z.

Wrapping (x and z taken modulo the size) gives a world without edges: a player who sprints for
the whole 600-step episode (about 170 blocks) never meets a wall, and the kernels stay simple
(power-of-two sizes, index & mask). Positions of the player and entities are kept *unwrapped*
so distances travelled are real distances.
"""
from __future__ import annotations

import math

import numpy as np

from .blocks import AIR, BLOCK_LIST, BLOCKS, OPAQUE, SHAPE, SHAPE_CROSS, SHAPE_CUBE, block_id
from .items import Container

SIZE_XZ = 256
SIZE_Y = 64
SEA_LEVEL = 31
TICKS_PER_DAY = 24000
NIGHT_START, NIGHT_END = 12542, 23460   # Minecraft: beds can be used between these ticks


class World:
    """Blocks, per-block meta (facing, crop age, liquid level), sky-light height map, clock and weather."""

    def __init__(self, size_xz: int = SIZE_XZ, size_y: int = SIZE_Y):
        assert size_xz & (size_xz - 1) == 0, "size_xz must be a power of two (wrap by masking)"
        self.sx = self.sz = size_xz
        self.sy = size_y
        self.blocks = np.zeros((size_xz, size_y, size_xz), np.uint8)   # [x, y, z]
        self.meta = np.zeros((size_xz, size_y, size_xz), np.uint8)
        self.heightmap = np.zeros((size_xz, size_xz), np.int16)        # first y above the top opaque block
        self.time = 1000                 # ticks of the day clock; 0 = sunrise, 6000 noon, 18000 midnight
        self.raining = False
        self.biome = "plains"
        self.spawn = (0.5, 40.0, 0.5)
        self.spawn_yaw = 0.0
        self.block_entities: dict[tuple[int, int, int], Container] = {}
        self.changes: list[tuple[int, int, int, int, int]] = []   # (x, y, z, old, new) this step
        self.landmarks: dict[str, tuple] = {}                        # e.g. "mountain_top", "house_door"
        self.max_y = size_y                                          # highest non-air y (rays above it see sky)
        self.ctop = np.full((size_xz >> 2, size_xz >> 2), size_y, np.int16)  # per 4x4 columns: 1 + top non-air y
        self.ctop_solid = self.ctop.copy()                                   # the same ignoring plants (far rays)

    # -- access (coordinates may be unwrapped floats or ints) ---------------------------------------
    def wrap(self, x: int, z: int) -> tuple[int, int]:
        return int(x) & (self.sx - 1), int(z) & (self.sz - 1)

    def get(self, x: int, y: int, z: int) -> int:
        if y < 0:
            return BLOCKS["bedrock"]
        if y >= self.sy:
            return AIR
        wx, wz = self.wrap(x, z)
        return int(self.blocks[wx, y, wz])

    def name(self, x: int, y: int, z: int) -> str:
        return BLOCK_LIST[self.get(x, y, z)].name

    def get_meta(self, x: int, y: int, z: int) -> int:
        if not 0 <= y < self.sy:
            return 0
        wx, wz = self.wrap(x, z)
        return int(self.meta[wx, y, wz])

    def set(self, x: int, y: int, z: int, block: int | str, meta: int = 0) -> None:
        """Set one block, record the change and keep the sky-light height map right."""
        if isinstance(block, str):
            block = block_id(block)
        if not 0 <= y < self.sy:
            return
        wx, wz = self.wrap(x, z)
        old = int(self.blocks[wx, y, wz])
        self.blocks[wx, y, wz] = block
        self.meta[wx, y, wz] = meta
        if block != AIR:
            if y > self.max_y:
                self.max_y = y
            if y + 1 > self.ctop[wx >> 2, wz >> 2]:
                self.ctop[wx >> 2, wz >> 2] = y + 1
            if SHAPE[block] != SHAPE_CROSS and y + 1 > self.ctop_solid[wx >> 2, wz >> 2]:
                self.ctop_solid[wx >> 2, wz >> 2] = y + 1
        if old != block:
            self.changes.append((int(x), int(y), int(z), old, int(block)))
        h = int(self.heightmap[wx, wz])
        if OPAQUE[block] and y >= h:
            self.heightmap[wx, wz] = y + 1
        elif not OPAQUE[block] and y == h - 1:
            col = OPAQUE[self.blocks[wx, :, wz]]
            nz = np.nonzero(col)[0]
            self.heightmap[wx, wz] = nz[-1] + 1 if len(nz) else 0

    def surface_y(self, x: int, z: int) -> int:
        """The y of the first non-solid cell above the highest solid block of the column."""
        wx, wz = self.wrap(x, z)
        from .blocks import SOLID
        col = SOLID[self.blocks[wx, :, wz]]
        nz = np.nonzero(col)[0]
        return int(nz[-1] + 1) if len(nz) else 0

    def recompute_max_y(self) -> None:
        """Refresh the empty-space bounds the renderer skips with (after bulk edits of ``blocks``)."""
        occ = np.nonzero(self.blocks.any(axis=(0, 2)))[0]
        self.max_y = int(occ[-1]) if len(occ) else 0
        n = self.sx >> 2
        for attr, filled in (("ctop", self.blocks != AIR), ("ctop_solid", SHAPE[self.blocks] > SHAPE_CROSS)):
            filled |= SHAPE[self.blocks] == SHAPE_CUBE
            top = np.where(filled.any(axis=1), self.sy - np.argmax(filled[:, ::-1, :], axis=1), 0)
            setattr(self, attr, top.reshape(n, 4, n, 4).max(axis=(1, 3)).astype(np.int16))

    def recompute_heightmap(self) -> None:
        opaque = OPAQUE[self.blocks]                       # (X, Y, Z)
        any_ = opaque.any(axis=1)
        top = self.sy - np.argmax(opaque[:, ::-1, :], axis=1)
        self.heightmap = np.where(any_, top, 0).astype(np.int16)

    # -- clock & weather -----------------------------------------------------------------------------
    @property
    def time_of_day(self) -> int:
        return self.time % TICKS_PER_DAY

    def is_night(self) -> bool:
        return NIGHT_START <= self.time_of_day <= NIGHT_END

    def sun_brightness(self) -> float:
        """1 at noon, 0.2 at midnight, smooth dawn and dusk; rain dims the day."""
        t = self.time_of_day / TICKS_PER_DAY          # 0 = sunrise(6:00)
        ang = 2 * math.pi * (t - 0.25)                # noon at t = .25
        b = 0.6 + 0.4 * math.cos(ang) * 1.6
        b = min(1.0, max(0.2, b))
        if self.raining:
            b *= 0.75
        return b

    def sun_angle(self) -> float:
        """Angle of the sun above the eastern horizon in radians (0 at sunrise, pi at sunset)."""
        return 2 * math.pi * (self.time_of_day / TICKS_PER_DAY)
