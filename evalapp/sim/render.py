"""First-person voxel ray caster (numba, parallel over rows, cached compilation).

One ray per pixel walks the grid with a DDA (Amanatides & Woo). Cubes, cut-out cubes (leaves),
cross sprites (grass, flowers, seagrass, fire), small boxes (farmland, bed, door, chest) and
translucent water are handled in the walk; entities are yaw-rotated textured boxes tested per pixel
inside their projected screen rectangle. Shading: Minecraft's fixed face brightness, sky light from
the height map (caves are dim), day/night brightness, night vision, distance fog and underwater fog.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from .blocks import BLOCKS, FACE_FRONT, FACE_TOP, LAVA, N_BLOCKS, SHAPE, WATER
from .slab import slab
from .textures import ATLAS, FACE_TEX

SHAPE_LUT = np.zeros(256, np.uint8)
SHAPE_LUT[:N_BLOCKS] = SHAPE
FACE_LUT = np.zeros((256, 7), np.int32)
FACE_LUT[:N_BLOCKS] = FACE_TEX
WATERLOGGED = np.zeros(256, np.bool_)
WATERLOGGED[WATER] = True
WATERLOGGED[BLOCKS["seagrass"]] = True
FACING_LUT = np.zeros(256, np.bool_)
for _n in ("pumpkin", "carved_pumpkin", "chest"):
    FACING_LUT[BLOCKS[_n]] = True
ATLAS_F = ATLAS.astype(np.float32)
FACE_SHADE = np.array([0.62, 0.62, 0.5, 1.0, 0.8, 0.8], np.float32)

# params vector layout (float32), filled by camera.sky_params()
P_SUN, P_CAVE, P_NV, P_FOG0, P_FOG1, P_UNDER, P_RAIN, P_TIME = 0, 1, 2, 3, 4, 5, 6, 7
P_SKY_TOP, P_SKY_HOR = 8, 11          # 3 floats each
P_SUNX, P_SUNY, P_SUNZ = 14, 15, 16
N_PARAMS = 17
# entity box record layout (float32)
E_CX, E_CY, E_CZ, E_HX, E_HY, E_HZ, E_YAW, E_TSIDE, E_TTOP, E_TFRONT, E_TR, E_TG, E_TB, E_FLASH, E_TBOT = range(15)
E_SIZE = 16
# target vector layout (int64): the looked-at block's cell, its crack stage 0..10, the outline flag
T_X, T_Y, T_Z, T_STAGE, T_OUTLINE = range(5)


@njit(cache=True, inline="always")
def _tex(atlas: np.ndarray, t: int, u: float, v: float):
    iu = math.floor(u * 16.0)
    iv = math.floor(v * 16.0)
    iu = 0 if iu < 0 else (15 if iu > 15 else iu)
    iv = 0 if iv < 0 else (15 if iv > 15 else iv)
    return atlas[t, iv, iu, 0], atlas[t, iv, iu, 1], atlas[t, iv, iu, 2], atlas[t, iv, iu, 3]


@njit(cache=True, inline="always")
def _to_byte(x: float):
    # written out: numba 0.68 compiles the builtins min(), max() and int() as out-of-line calls, which in this
    # loop cost a call plus a spill of every live register per use (measured with perf: ~1/3 of the kernel)
    return 0.0 if x < 0.0 else (255.0 if x > 255.0 else x)


@njit(cache=True, inline="always")
def _light(blocks: np.ndarray, heightmap: np.ndarray, x: int, y: int, z: int, sun: float, cave: float, nv: float):
    mx = blocks.shape[0] - 1
    mz = blocks.shape[2] - 1
    if y >= heightmap[x & mx, z & mz]:
        lt = sun
    else:
        lt = cave if cave < sun else sun
    return lt if lt > nv else nv


@njit(cache=True, parallel=True, fastmath=True, error_model="numpy")
def render_kernel(out: np.ndarray, blocks: np.ndarray, meta: np.ndarray, heightmap: np.ndarray, ctop: np.ndarray,
                  ctop_solid: np.ndarray, atlas: np.ndarray, face_lut: np.ndarray, shape_lut: np.ndarray,
                  box_lut: np.ndarray, waterlogged: np.ndarray, facing_lut: np.ndarray, cam: np.ndarray,
                  params: np.ndarray, ents: np.ndarray, rects: np.ndarray, n_ents: int, target: np.ndarray,
                  max_y: int, row_work: np.ndarray, row_order: np.ndarray) -> None:
    """Render into ``out`` (H, W, 3) uint8.

    cam: float64[13] = eye x, y, z, forward(3), right(3), up(3), unused; scaled so that pixel (i, j) looks
    along forward + sx * right + sy * up with sx, sy in [-1, 1] times tan(half fov) already folded in.
    target: int64[5] = x, y, z of the looked-at block, crack stage 0..10, outline flag (the ``T_*`` indices).
    row_order: int64[H], a permutation of the rows. numba hands each thread one contiguous block of the
    prange, and sky rows cost a fraction of ground rows, so rows are interleaved (see ``row_order``).

    One long function on purpose: the same walk split into inlined helpers (row rays, entity hit, texels, water,
    skip, step, compose) gave bit-identical frames but measured 3-6% more CPU per step on the 128x128 fast path.
    Its sections are marked ``# ----``; the slab test it shares with targeting lives in slab.py.
    """
    H, W = out.shape[0], out.shape[1]
    SY = blocks.shape[1]
    mx = blocks.shape[0] - 1
    mz = blocks.shape[2] - 1
    ox, oy, oz = cam[0], cam[1], cam[2]
    sun = params[P_SUN]
    cave = params[P_CAVE]
    nv = params[P_NV]
    fog0 = params[P_FOG0]
    fog1 = params[P_FOG1]
    under = params[P_UNDER] > 0.5
    for r in prange(H):
        py = row_order[r]
        sy_ = 1.0 - 2.0 * (py + 0.5) / H
        work = 0
        # the row's ray directions and their inverses first, in a branch-free loop that LLVM vectorises (the
        # square root and four divisions per pixel were a latency chain in the branchy loop below)
        rd = np.empty((6, W))
        c3, c4, c5 = cam[3] + sy_ * cam[9], cam[4] + sy_ * cam[10], cam[5] + sy_ * cam[11]
        c6, c7, c8 = cam[6], cam[7], cam[8]
        for px in range(W):
            sx_ = 2.0 * (px + 0.5) / W - 1.0
            ax = c3 + sx_ * c6
            ay = c4 + sx_ * c7
            az = c5 + sx_ * c8
            inv = 1.0 / math.sqrt(ax * ax + ay * ay + az * az)
            ax *= inv
            ay *= inv
            az *= inv
            rd[0, px] = ax
            rd[1, px] = ay
            rd[2, px] = az
            rd[3, px] = 1.0 / ax if ax != 0 else 1e30
            rd[4, px] = 1.0 / ay if ay != 0 else 1e30
            rd[5, px] = 1.0 / az if az != 0 else 1e30
        # the entity boxes whose screen rectangle spans this row (a mob is several boxes; most rows see none)
        row_ents = np.empty(n_ents, np.int64)
        n_row = 0
        for k in range(n_ents):
            if rects[k, 1] <= py <= rects[k, 3]:
                row_ents[n_row] = k
                n_row += 1
        for px in range(W):
            dx = rd[0, px]
            dy = rd[1, px]
            dz = rd[2, px]
            # ---- entities: nearest box hit -------------------------------------------------------
            ebest = 1e30
            er = 0.0
            eg = 0.0
            eb = 0.0
            for q in range(n_row):
                k = row_ents[q]
                if px < rects[k, 0] or px > rects[k, 2]:
                    continue
                e = ents[k]
                cy_ = math.cos(e[E_YAW])
                sy2 = math.sin(e[E_YAW])
                vx = ox - e[E_CX]
                vy = oy - e[E_CY]
                vz = oz - e[E_CZ]
                lox = cy_ * vx + sy2 * vz
                loz = -sy2 * vx + cy_ * vz
                loy = vy
                ldx = cy_ * dx + sy2 * dz
                ldz = -sy2 * dx + cy_ * dz
                ldy = dy
                tn, tf, fe = slab(lox, loy, loz, ldx, ldy, ldz,
                                  -e[E_HX], -e[E_HY], -e[E_HZ], e[E_HX], e[E_HY], e[E_HZ])
                if tn > tf or tf < 0 or tn < 0.05 or tn >= ebest or fe < 0:
                    continue
                axis = fe >> 1
                sgn = 1.0 if fe & 1 else -1.0
                hx_ = lox + ldx * tn
                hy_ = loy + ldy * tn
                hz_ = loz + ldz * tn
                if axis == 1:
                    t_id = math.floor(e[E_TTOP]) if sgn > 0 else math.floor(e[E_TBOT])
                    u = (hx_ / e[E_HX] + 1) * 0.5
                    v = (hz_ / e[E_HZ] + 1) * 0.5
                    shade = 1.0 if sgn > 0 else 0.6
                else:
                    if axis == 2 and sgn > 0:
                        t_id = math.floor(e[E_TFRONT])
                    else:
                        t_id = math.floor(e[E_TSIDE])
                    if axis == 0:
                        u = (hz_ / e[E_HZ] + 1) * 0.5
                        shade = 0.8
                    else:
                        u = (hx_ / e[E_HX] + 1) * 0.5
                        shade = 0.9
                    v = (1 - hy_ / e[E_HY]) * 0.5
                r_, g_, b_, a_ = _tex(atlas, t_id, u, v)
                lt = _light(blocks, heightmap, math.floor(e[E_CX]), math.floor(e[E_CY] + e[E_HY]),
                            math.floor(e[E_CZ]), sun, cave, nv)
                f = shade * lt
                ebest = tn
                er = r_ * e[E_TR] * f
                eg = g_ * e[E_TG] * f
                eb = b_ * e[E_TB] * f
                if e[E_FLASH] > 0.5:
                    er = er * 0.5 + 160 * lt
                    eg *= 0.5
                    eb *= 0.5
            # ---- voxel DDA -------------------------------------------------------------------------
            ix = math.floor(ox)
            iy = math.floor(oy)
            iz = math.floor(oz)
            stx = 1 if dx > 0 else -1
            sty = 1 if dy > 0 else -1
            stz = 1 if dz > 0 else -1
            idx = rd[3, px]
            idy = rd[4, px]
            idz = rd[5, px]
            tdx = abs(idx)
            tdy = abs(idy)
            tdz = abs(idz)
            tmx = ((ix + 1 - ox) if dx > 0 else (ox - ix)) * tdx
            tmy = ((iy + 1 - oy) if dy > 0 else (oy - iy)) * tdy
            tmz = ((iz + 1 - oz) if dz > 0 else (oz - iz)) * tdz
            t = 0.0
            face = -1
            hit = False
            cr = 0.0
            cg = 0.0
            cb = 0.0
            thit = 1e30
            water_len = 0.0
            surf_t = -1.0
            tmax = fog1 if fog1 < ebest else ebest
            for _ in range(600):
                work += 1
                if t > tmax:
                    break
                if iy >= max_y and dy >= 0:
                    break
                if iy < 0 and dy <= 0:
                    break
                # empty-space skipping: above the tallest block of this 4x4 column group, jump to where the
                # ray leaves the group or comes down to that height
                if iy >= 0:
                    if t < PLANT_DIST:
                        top = ctop[(ix & mx) >> 2, (iz & mz) >> 2]
                    else:
                        top = ctop_solid[(ix & mx) >> 2, (iz & mz) >> 2]
                    if iy >= top:
                        bx0 = (ix >> 2) << 2
                        bz0 = (iz >> 2) << 2
                        tx = 1e30
                        if dx > 0:
                            tx = (bx0 + 4 - ox) * idx
                        elif dx < 0:
                            tx = (bx0 - ox) * idx
                        tz = 1e30
                        if dz > 0:
                            tz = (bz0 + 4 - oz) * idz
                        elif dz < 0:
                            tz = (bz0 - oz) * idz
                        tj = tx if tx < tz else tz
                        jf = (0 if dx > 0 else 1) if tx < tz else (4 if dz > 0 else 5)
                        if dy < 0:
                            ty = (top - oy) * idy
                            if ty < tj:
                                tj = ty
                                jf = 3
                        if tj > t + 1e-4:
                            t = tj + 1e-5
                            qx = ox + dx * t
                            qy = oy + dy * t
                            qz = oz + dz * t
                            ix = math.floor(qx)
                            iy = math.floor(qy)
                            iz = math.floor(qz)
                            tmx = (((ix + 1 - qx) if dx > 0 else (qx - ix)) * tdx + t) if dx != 0 else 1e30
                            tmy = (((iy + 1 - qy) if dy > 0 else (qy - iy)) * tdy + t) if dy != 0 else 1e30
                            tmz = (((iz + 1 - qz) if dz > 0 else (qz - iz)) * tdz + t) if dz != 0 else 1e30
                            face = jf
                            continue
                tnext = tmx
                if tmy < tnext:
                    tnext = tmy
                if tmz < tnext:
                    tnext = tmz
                if 0 <= iy < SY:
                    b = blocks[ix & mx, iy, iz & mz]
                    if b != 0:
                        sh = shape_lut[b]
                        if waterlogged[b]:
                            # flowing water is lower (level 1..7 in the meta byte): only the part of the ray
                            # below the surface of this cell is in water
                            mt = meta[ix & mx, iy, iz & mz]
                            lvl = mt & 7
                            wh = 1.0 if (lvl == 0 or (mt & 8) != 0) else (8 - lvl) / 9.0
                            t0w = t
                            t1w = tnext if tnext < tmax else tmax
                            if wh < 1.0 and dy != 0.0:
                                ts = (iy + wh - oy) * idy
                                if dy < 0 and ts > t0w:
                                    t0w = ts
                                elif dy > 0 and ts < t1w:
                                    t1w = ts
                            elif wh < 1.0 and oy + dy * t - iy > wh:
                                t1w = t0w
                            seg = t1w - t0w
                            if seg > 0:
                                water_len += seg
                                if surf_t < 0 and not under:
                                    surf_t = t0w
                            if water_len > 10.0:
                                # deep water is opaque: stop walking (colour comes from the water tint)
                                cr, cg, cb = 40.0, 70.0, 200.0
                                hit = True
                                thit = t
                                break
                        if sh == 2 and t >= PLANT_DIST:
                            sh = 0        # far plants are below a pixel: skipped (and the skip map ignores them)
                        if sh == 1 or (sh == 4 and b == LAVA):
                            hx = ox + dx * t - ix
                            hy = oy + dy * t - iy
                            hz = oz + dz * t - iz
                            f = face if face >= 0 else FACE_TOP
                            if f <= 1:
                                u = hz
                                v = 1 - hy
                            elif f <= 3:
                                u = hx
                                v = hz
                            else:
                                u = hx
                                v = 1 - hy
                            tid = face_lut[b, f]
                            if facing_lut[b] and meta[ix & mx, iy, iz & mz] == f:
                                tid = face_lut[b, FACE_FRONT]
                            r_, g_, b_, a_ = _tex(atlas, tid, u, v)
                            if a_ > 0:
                                nx = ix + (-1 if f == 0 else (1 if f == 1 else 0))
                                ny = iy + (-1 if f == 2 else (1 if f == 3 else 0))
                                nz = iz + (-1 if f == 4 else (1 if f == 5 else 0))
                                lt = 1.0 if b == LAVA else _light(blocks, heightmap, nx, ny, nz, sun, cave, nv)
                                s = FACE_SHADE_K(f) * lt
                                cr, cg, cb = r_ * s, g_ * s, b_ * s
                                if ix == target[T_X] and iy == target[T_Y] and iz == target[T_Z]:
                                    if target[T_STAGE] > 0:
                                        cu = math.floor(u * 16.0)
                                        cv = math.floor(v * 16.0)
                                        hsh = (cu * 7 + cv * 13 + cu * cv) % 11
                                        if hsh < target[T_STAGE]:
                                            cr *= 0.35
                                            cg *= 0.35
                                            cb *= 0.35
                                    if target[T_OUTLINE] > 0:
                                        eu = u if u < 1 - u else 1 - u
                                        ev = v if v < 1 - v else 1 - v
                                        if eu < 0.025 or ev < 0.025:
                                            cr = cg = cb = 10.0
                                hit = True
                                thit = t
                                break
                        elif sh == 2:
                            # two diagonal planes in the cell
                            lx0 = ox - ix
                            lz0 = oz - iz
                            best = 1e30
                            for plane in range(2):
                                if plane == 0:
                                    den = dx - dz
                                    if abs(den) < 1e-9:
                                        continue
                                    tp = (lz0 - lx0) / den
                                else:
                                    den = dx + dz
                                    if abs(den) < 1e-9:
                                        continue
                                    tp = (1 - lx0 - lz0) / den
                                if tp < t - 1e-6 or tp > tnext + 1e-6 or tp >= best or tp < 0:
                                    continue
                                hx = lx0 + dx * tp
                                hy = oy + dy * tp - iy
                                if hx < 0 or hx > 1 or hy < 0 or hy > 1:
                                    continue
                                r_, g_, b_, a_ = _tex(atlas, face_lut[b, 0], hx, 1 - hy)
                                if a_ > 0:
                                    best = tp
                                    lt = 1.0 if b == BLOCKS_FIRE else _light(blocks, heightmap, ix, iy, iz, sun, cave, nv)
                                    s = 0.9 * lt
                                    cr, cg, cb = r_ * s, g_ * s, b_ * s
                            if best < 1e29:
                                hit = True
                                thit = best
                                break
                        elif sh == 3:
                            lx0 = ox - ix
                            ly0 = oy - iy
                            lz0 = oz - iz
                            tn, tf, fa = slab(lx0, ly0, lz0, dx, dy, dz, box_lut[b, 0], box_lut[b, 1], box_lut[b, 2],
                                              box_lut[b, 3], box_lut[b, 4], box_lut[b, 5])
                            if tn <= tf and tf > 0 and fa >= 0:
                                tt = tn if tn > 0 else 0.0
                                hx = lx0 + dx * tt
                                hy = ly0 + dy * tt
                                hz = lz0 + dz * tt
                                if fa <= 1:
                                    u = hz
                                    v = 1 - hy
                                elif fa <= 3:
                                    u = hx
                                    v = hz
                                else:
                                    u = hx
                                    v = 1 - hy
                                tid = face_lut[b, fa]
                                if facing_lut[b] and meta[ix & mx, iy, iz & mz] == fa:
                                    tid = face_lut[b, FACE_FRONT]
                                r_, g_, b_, a_ = _tex(atlas, tid, u, v)
                                lt = _light(blocks, heightmap, ix, iy + 1, iz, sun, cave, nv)
                                s = FACE_SHADE_K(fa) * lt
                                cr, cg, cb = r_ * s, g_ * s, b_ * s
                                if ix == target[T_X] and iy == target[T_Y] and iz == target[T_Z] and target[T_STAGE] > 0:
                                    if ((math.floor(u * 16.0) * 7 + math.floor(v * 16.0) * 13) % 11) < target[T_STAGE]:
                                        cr *= 0.35
                                        cg *= 0.35
                                        cb *= 0.35
                                hit = True
                                thit = tt
                                break
                # step to the next cell
                if tmx < tmy:
                    if tmx < tmz:
                        ix += stx
                        t = tmx
                        tmx += tdx
                        face = 0 if stx > 0 else 1
                    else:
                        iz += stz
                        t = tmz
                        tmz += tdz
                        face = 4 if stz > 0 else 5
                else:
                    if tmy < tmz:
                        iy += sty
                        t = tmy
                        tmy += tdy
                        face = 2 if sty > 0 else 3
                    else:
                        iz += stz
                        t = tmz
                        tmz += tdz
                        face = 4 if stz > 0 else 5
            # ---- compose -------------------------------------------------------------------------
            if ebest < 1e29 and ebest <= thit:
                cr, cg, cb = er, eg, eb
                hit = True
                thit = ebest
            # sky colour for this direction
            hz_ = dy if dy > 0 else 0.0
            skr = params[P_SKY_HOR] + (params[P_SKY_TOP] - params[P_SKY_HOR]) * hz_
            skg = params[P_SKY_HOR + 1] + (params[P_SKY_TOP + 1] - params[P_SKY_HOR + 1]) * hz_
            skb = params[P_SKY_HOR + 2] + (params[P_SKY_TOP + 2] - params[P_SKY_HOR + 2]) * hz_
            if not hit:
                cr, cg, cb = skr, skg, skb
                # sun and moon: squares on the celestial circle
                sdot = dx * params[P_SUNX] + dy * params[P_SUNY] + dz * params[P_SUNZ]
                if sdot > 0.99 and abs(dz) < 0.09:
                    cr, cg, cb = 255.0, 250.0, 200.0
                elif sdot < -0.993 and abs(dz) < 0.07:
                    cr, cg, cb = 220.0, 225.0, 240.0
                thit = fog1
            else:
                fr = (thit - fog0) / (fog1 - fog0)
                fr = 0.0 if fr < 0 else (1.0 if fr > 1 else fr)
                cr = cr + (params[P_SKY_HOR] - cr) * fr
                cg = cg + (params[P_SKY_HOR + 1] - cg) * fr
                cb = cb + (params[P_SKY_HOR + 2] - cb) * fr
            if water_len > 0 or under:
                lw = sun if sun > nv else nv
                wl = water_len if not under else (thit if thit < 24 else 24.0)
                a = 1.0 - math.exp(-wl * 0.22)
                if surf_t >= 0:
                    a = 0.35 + 0.65 * a
                if a > 0.88:
                    a = 0.88
                wr, wg, wb = 40.0 * lw, 70.0 * lw, 200.0 * lw
                cr = cr + (wr - cr) * a
                cg = cg + (wg - cg) * a
                cb = cb + (wb - cb) * a
            out[py, px, 0] = _to_byte(cr)
            out[py, px, 1] = _to_byte(cg)
            out[py, px, 2] = _to_byte(cb)
        row_work[py] = work


def row_order(H: int, n_threads: int) -> np.ndarray:
    """Rows 0, n, 2n, ..., then 1, n+1, ...: with numba's static split of a prange into one block per
    thread, every thread then gets rows from the whole height (the sky above, the ground below) and an
    equal share of the work."""
    n = max(1, int(n_threads))
    return np.concatenate([np.arange(i, H, n) for i in range(n)]).astype(np.int64)


BLOCKS_FIRE = BLOCKS["fire"]
PLANT_DIST = 20.0          # beyond this many blocks cross-shaped plants are not drawn


@njit(cache=True, inline="always")
def FACE_SHADE_K(f: int) -> float:
    if f == 3:
        return 1.0
    if f == 2:
        return 0.5
    if f <= 1:
        return 0.62
    return 0.8


