"""Kernels that draw over a finished frame: rain streaks and alpha-blended sprites (the HUD, the held item)."""
from __future__ import annotations

import math

import numpy as np
from numba import njit, prange


@njit(cache=True, parallel=True)
def rain_kernel(out: np.ndarray, tick: int, strength: float) -> None:
    """Thin falling streaks (deterministic in ``tick``)."""
    H, W = out.shape[0], out.shape[1]
    for px in prange(W):
        h = (px * 2654435761) & 0xFFFF
        if h % 7 != 0:
            continue
        speed = 3 + h % 5
        length = max(2, H // 30)
        y0 = (h * 13 + tick * speed * max(1, H // 60)) % (H + length)
        for y in range(max(0, y0 - length), min(H, y0)):
            for c in range(3):
                out[y, px, c] = math.floor(out[y, px, c] * (1 - strength) + 200 * strength)
            y0 += 0


@njit(cache=True)
def composite_kernel(dst: np.ndarray, src: np.ndarray, x0: int, y0: int) -> None:
    """Alpha-blend an RGBA sprite ``src`` onto ``dst`` at (x0, y0)."""
    H, W = dst.shape[0], dst.shape[1]
    h, w = src.shape[0], src.shape[1]
    for y in range(h):
        yy = y0 + y
        if yy < 0 or yy >= H:
            continue
        for x in range(w):
            xx = x0 + x
            if xx < 0 or xx >= W:
                continue
            a = src[y, x, 3]
            if a == 0:
                continue
            if a == 255:
                dst[yy, xx, 0] = src[y, x, 0]
                dst[yy, xx, 1] = src[y, x, 1]
                dst[yy, xx, 2] = src[y, x, 2]
            else:
                for c in range(3):
                    dst[yy, xx, c] = (src[y, x, c] * a + dst[yy, xx, c] * (255 - a)) // 255
