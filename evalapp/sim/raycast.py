"""What the crosshair points at: the first block (numba DDA) and the first entity within reach."""
from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
from numba import njit

from .blocks import BLOCKS, N_BLOCKS, SHAPE
from .physics import BOX_LUT
from .slab import slab

if TYPE_CHECKING:
    from .entities import Entity
    from .world import World

_TARGETABLE = np.zeros(256, np.bool_)
_TARGETABLE[:N_BLOCKS] = (SHAPE != 0) & (SHAPE != 4)
_LIQUID = np.zeros(256, np.bool_)
_LIQUID[BLOCKS["water"]] = True
_LIQUID[BLOCKS["lava"]] = True
TARGETABLE = _TARGETABLE
TARGETABLE_WITH_LIQUID = _TARGETABLE | _LIQUID


@njit(cache=True)
def _ray_block(blocks: np.ndarray, lut: np.ndarray, boxlut: np.ndarray, o: np.ndarray, d: np.ndarray, maxdist: float):
    ix, iy, iz = int(math.floor(o[0])), int(math.floor(o[1])), int(math.floor(o[2]))
    st = np.empty(3, np.int64)
    td = np.empty(3)
    tm = np.empty(3)
    cell = np.array([ix, iy, iz])
    for a in range(3):
        st[a] = 1 if d[a] > 0 else -1
        td[a] = abs(1.0 / d[a]) if d[a] != 0 else 1e30
        tm[a] = ((cell[a] + 1 - o[a]) if d[a] > 0 else (o[a] - cell[a])) * td[a]
    t = 0.0
    face = -1
    mx = blocks.shape[0] - 1
    mz = blocks.shape[2] - 1
    while t <= maxdist:
        if 0 <= cell[1] < blocks.shape[1]:
            b = blocks[cell[0] & mx, cell[1], cell[2] & mz]
            if lut[b]:
                # boxes: test the real box inside the cell
                cx, cy, cz = cell[0], cell[1], cell[2]
                tn, tf, fa = slab(o[0], o[1], o[2], d[0], d[1], d[2],
                                  boxlut[b, 0] + cx, boxlut[b, 1] + cy, boxlut[b, 2] + cz,
                                  boxlut[b, 3] + cx, boxlut[b, 4] + cy, boxlut[b, 5] + cz)
                if tn <= tf and tf >= 0 and tn <= maxdist:
                    return cx, cy, cz, fa if fa >= 0 else face, max(tn, 0.0)
        a = 0
        if tm[1] < tm[a]:
            a = 1
        if tm[2] < tm[a]:
            a = 2
        cell[a] += st[a]
        t = tm[a]
        tm[a] += td[a]
        face = 2 * a if st[a] > 0 else 2 * a + 1
    return 0, -1, 0, -1, 1e30


def ray_block(world: World, origin: np.ndarray, direction: np.ndarray, maxdist: float = 4.5,
              liquids: bool = False) -> tuple[int, int, int, int, float] | None:
    """(x, y, z, face, distance) of the first targetable block, or None. ``face`` is the face hit
    (0 -x, 1 +x, 2 -y, 3 +y, 4 -z, 5 +z); the cell in front of it is where a block gets placed."""
    lut = TARGETABLE_WITH_LIQUID if liquids else TARGETABLE
    x, y, z, f, t = _ray_block(world.blocks, lut, BOX_LUT, np.asarray(origin, np.float64),
                               np.asarray(direction, np.float64), float(maxdist))
    if y < 0:
        return None
    return int(x), int(y), int(z), int(f), float(t)


def ray_entity(entities: list, origin: np.ndarray, direction: np.ndarray, maxdist: float = 3.0,
               pad: float = 0.1) -> tuple[Entity | None, float]:
    """The nearest entity whose (padded) box the ray meets within ``maxdist``, and the distance."""
    best, bt = None, maxdist
    o, d = np.asarray(origin), np.asarray(direction)
    for e in entities:
        if not e.alive or not getattr(e, "targetable", True):
            continue
        hw = e.body.half_w + pad
        lo = e.pos + np.array([-hw, -pad, -hw])
        hi = e.pos + np.array([hw, e.body.height + pad, hw])
        tn, tf, _face = slab(o[0], o[1], o[2], d[0], d[1], d[2], lo[0], lo[1], lo[2], hi[0], hi[1], hi[2])
        t0, t1 = max(0.0, tn), min(bt, tf)
        if t0 <= t1 and t0 < bt:
            best, bt = e, t0
    return best, bt
