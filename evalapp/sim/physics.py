"""AABB physics against the voxel grid (numba; the per-step cost must stay far below a millisecond).

Movement follows Minecraft's per-tick model: resolve y, then x, then z, each clipped against the
collision boxes of the solid cells the swept box touches. Tuning numbers are Minecraft's
(gravity 0.08/tick, drag 0.98, jump 0.42, ground friction 0.546, walk accel 0.1, sprint 0.13).
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from .blocks import BOX, SOLID, WATERLIKE, BLOCKS

GRAVITY = 0.08
AIR_DRAG = 0.98
JUMP_VELOCITY = 0.42
GROUND_FRICTION = 0.6 * 0.91
AIR_FRICTION = 0.91
WALK_ACCEL = 0.1
SPRINT_ACCEL = 0.13
SNEAK_FACTOR = 0.3
WATER_DRAG = 0.8
WATER_GRAVITY = 0.02
WATER_ACCEL = 0.02
WATER_SWIM_UP = 0.05          # terminal rise speed ~2 blocks/s holding jump
LAVA = BLOCKS["lava"]


@njit(cache=True, inline="always")
def _cell(blocks: np.ndarray, x: int, y: int, z: int):
    if y < 0:
        return 6          # bedrock below the world
    if y >= blocks.shape[1]:
        return 0
    return blocks[x & (blocks.shape[0] - 1), y, z & (blocks.shape[2] - 1)]


@njit(cache=True)
def _clip_axis(blocks: np.ndarray, solid: np.ndarray, boxlut: np.ndarray, mn: np.ndarray, mx: np.ndarray, axis: int,
               d: float):
    """Clip displacement ``d`` of box [mn, mx] along ``axis`` against solid cells."""
    if d == 0.0:
        return 0.0
    lo = np.empty(3, np.int64)
    hi = np.empty(3, np.int64)
    for i in range(3):
        lo[i] = math.floor(mn[i])
        hi[i] = math.floor(mx[i] - 1e-9)
    if d > 0:
        hi[axis] = math.floor(mx[axis] + d - 1e-9)
    else:
        lo[axis] = math.floor(mn[axis] + d)
    for x in range(lo[0], hi[0] + 1):
        for y in range(lo[1], hi[1] + 1):
            for z in range(lo[2], hi[2] + 1):
                b = _cell(blocks, x, y, z)
                if not solid[b]:
                    continue
                c = (x, y, z)
                bmin0 = c[0] + boxlut[b, 0]
                bmin1 = c[1] + boxlut[b, 1]
                bmin2 = c[2] + boxlut[b, 2]
                bmax0 = c[0] + boxlut[b, 3]
                bmax1 = c[1] + boxlut[b, 4]
                bmax2 = c[2] + boxlut[b, 5]
                bmin = (bmin0, bmin1, bmin2)
                bmax = (bmax0, bmax1, bmax2)
                overlap = True
                for k in range(3):
                    if k != axis and (bmax[k] <= mn[k] + 1e-7 or bmin[k] >= mx[k] - 1e-7):
                        overlap = False
                if not overlap:
                    continue
                if d > 0 and bmin[axis] >= mx[axis] - 1e-7:
                    d = min(d, bmin[axis] - mx[axis])
                elif d < 0 and bmax[axis] <= mn[axis] + 1e-7:
                    d = max(d, bmax[axis] - mn[axis])
    return d


@njit(cache=True)
def _has_ground(blocks: np.ndarray, solid: np.ndarray, boxlut: np.ndarray, mn: np.ndarray, mx: np.ndarray):
    return _clip_axis(blocks, solid, boxlut, mn, mx, 1, -0.6) > -0.6 + 1e-9


@njit(cache=True)
def move_box(blocks: np.ndarray, solid: np.ndarray, boxlut: np.ndarray, pos: np.ndarray, half_w: float, height: float,
             vel: np.ndarray, sneak_edge: bool | np.bool_) -> np.ndarray:
    """Move an entity box (feet-centre ``pos``) by ``vel``; returns the displacement actually made.

    ``sneak_edge`` keeps a grounded box from moving off an edge (Minecraft's sneaking).
    """
    mn = np.array([pos[0] - half_w, pos[1], pos[2] - half_w])
    mx = np.array([pos[0] + half_w, pos[1] + height, pos[2] + half_w])
    out = np.zeros(3)
    dy = _clip_axis(blocks, solid, boxlut, mn, mx, 1, vel[1])
    mn[1] += dy
    mx[1] += dy
    out[1] = dy
    for axis in (0, 2):
        d = vel[axis]
        if sneak_edge and d != 0.0:
            while d != 0.0:
                mn2 = mn.copy()
                mx2 = mx.copy()
                mn2[axis] += d
                mx2[axis] += d
                if _has_ground(blocks, solid, boxlut, mn2, mx2):
                    break
                if abs(d) <= 0.05:
                    d = 0.0
                else:
                    d -= 0.05 * (1.0 if d > 0 else -1.0)
        d = _clip_axis(blocks, solid, boxlut, mn, mx, axis, d)
        mn[axis] += d
        mx[axis] += d
        out[axis] = d
    return out


@njit(cache=True)
def box_touches(blocks: np.ndarray, lut: np.ndarray, pos: np.ndarray, half_w: float, height: float, y_lo_frac: float,
                y_hi_frac: float) -> bool:
    """True if any cell overlapped by the box slice [y_lo_frac, y_hi_frac] of its height has lut[b]."""
    x0 = math.floor(pos[0] - half_w + 1e-3)
    x1 = math.floor(pos[0] + half_w - 1e-3)
    z0 = math.floor(pos[2] - half_w + 1e-3)
    z1 = math.floor(pos[2] + half_w - 1e-3)
    y0 = math.floor(pos[1] + height * y_lo_frac + 1e-3)
    y1 = math.floor(pos[1] + height * y_hi_frac - 1e-3)
    for x in range(x0, x1 + 1):
        for y in range(y0, y1 + 1):
            for z in range(z0, z1 + 1):
                if lut[_cell(blocks, x, y, z)]:
                    return True
    return False


@njit(cache=True)
def box_free(blocks: np.ndarray, solid: np.ndarray, boxlut: np.ndarray, pos: np.ndarray, half_w: float,
             height: float) -> bool:
    """True if the box overlaps no solid collision box (used before placing a block or spawning)."""
    mn = np.array([pos[0] - half_w, pos[1], pos[2] - half_w])
    mx = np.array([pos[0] + half_w, pos[1] + height, pos[2] + half_w])
    for x in range(math.floor(mn[0]), math.floor(mx[0] - 1e-9) + 1):
        for y in range(math.floor(mn[1]), math.floor(mx[1] - 1e-9) + 1):
            for z in range(math.floor(mn[2]), math.floor(mx[2] - 1e-9) + 1):
                b = _cell(blocks, x, y, z)
                if not solid[b]:
                    continue
                if (x + boxlut[b, 3] > mn[0] + 1e-7 and x + boxlut[b, 0] < mx[0] - 1e-7 and
                        y + boxlut[b, 4] > mn[1] + 1e-7 and y + boxlut[b, 1] < mx[1] - 1e-7 and
                        z + boxlut[b, 5] > mn[2] + 1e-7 and z + boxlut[b, 2] < mx[2] - 1e-7):
                    return False
    return True


class Body:
    """Position, velocity and size of anything that moves (player, mobs, boats, items, arrows)."""

    __slots__ = ("pos", "vel", "half_w", "height", "on_ground", "in_water", "in_lava", "eyes_in_water",
                 "hit_wall", "fall_distance")

    def __init__(self, pos: np.ndarray | tuple, half_w: float, height: float):
        self.pos = np.array(pos, dtype=np.float64)
        self.vel = np.zeros(3)
        self.half_w = float(half_w)
        self.height = float(height)
        self.on_ground = False
        self.in_water = False
        self.in_lava = False
        self.eyes_in_water = False
        self.hit_wall = False
        self.fall_distance = 0.0


LAVA_LUT = np.zeros(256, np.bool_)
LAVA_LUT[LAVA] = True
WATER_LUT = np.zeros(256, np.bool_)
WATER_LUT[: len(WATERLIKE)] = WATERLIKE
SOLID_LUT = np.zeros(256, np.bool_)
SOLID_LUT[: len(SOLID)] = SOLID
BOX_LUT = np.zeros((256, 6), np.float32)
BOX_LUT[:, 3:] = 1
BOX_LUT[: len(BOX)] = BOX


def update_liquid_flags(body: Body, blocks: np.ndarray, eye_frac: float = 0.9) -> None:
    body.in_water = box_touches(blocks, WATER_LUT, body.pos, body.half_w, body.height, 0.0, 0.45)
    body.in_lava = box_touches(blocks, LAVA_LUT, body.pos, body.half_w, body.height, 0.0, 0.5)
    ey = body.pos.copy()
    ey[1] += body.height * eye_frac
    body.eyes_in_water = box_touches(blocks, WATER_LUT, ey, 0.05, 0.01, 0.0, 1.0)


def step_body(body: Body, blocks: np.ndarray, accel_xz: tuple[float, float] = (0.0, 0.0),
              jump: bool | np.bool_ = False, sneak_edge: bool = False, gravity: float = GRAVITY,
              swim_up: bool = False) -> float:
    """One tick of Minecraft-like motion for ``body``. Returns the fall distance on landing (0 if none)."""
    update_liquid_flags(body, blocks)
    v = body.vel
    liquid = body.in_water or body.in_lava
    if liquid:
        v[0] += accel_xz[0]
        v[2] += accel_xz[1]
        if swim_up:
            v[1] += WATER_SWIM_UP
    else:
        if jump and body.on_ground:
            v[1] = JUMP_VELOCITY
        f = GROUND_FRICTION if body.on_ground else AIR_FRICTION
        k = 0.16277136 / (f * f * f) if body.on_ground else 0.2
        v[0] += accel_xz[0] * k
        v[2] += accel_xz[1] * k
    want = v.copy()
    d = move_box(blocks, SOLID_LUT, BOX_LUT, body.pos, body.half_w, body.height, want, sneak_edge and body.on_ground)
    body.pos += d
    landed = 0.0
    was_ground = body.on_ground
    body.on_ground = want[1] < 0 and d[1] > want[1] + 1e-9
    body.hit_wall = abs(d[0] - want[0]) > 1e-9 or abs(d[2] - want[2]) > 1e-9
    if abs(d[0] - want[0]) > 1e-9:
        v[0] = 0.0
    if abs(d[2] - want[2]) > 1e-9:
        v[2] = 0.0
    if abs(d[1] - want[1]) > 1e-9:
        v[1] = 0.0
    if d[1] < 0 and not liquid:
        body.fall_distance -= d[1]
    if body.on_ground and not was_ground or liquid:
        landed = body.fall_distance if not liquid else 0.0
        body.fall_distance = 0.0
    if liquid:
        v[0] *= WATER_DRAG if body.in_water else 0.5
        v[2] *= WATER_DRAG if body.in_water else 0.5
        v[1] = v[1] * (WATER_DRAG if body.in_water else 0.5) - WATER_GRAVITY * (gravity / GRAVITY)
        if body.hit_wall and swim_up:
            v[1] = 0.3                      # climb out of the water onto a bank
    else:
        v[1] = (v[1] - gravity) * AIR_DRAG
        f = GROUND_FRICTION if body.on_ground else AIR_FRICTION
        v[0] *= f
        v[2] *= f
    return landed
