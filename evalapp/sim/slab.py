"""The ray-box slab test, written once for the scene kernel (entity boxes, small block boxes), block
targeting and entity picking.

``slab(o, d, lo, hi)`` (each point given as three floats) intersects the ray ``o + t d`` with the
axis-aligned box [lo, hi] and returns ``(tn, tf, face)``: the ray is inside the box for tn <= t <= tf,
and it misses when tn > tf. ``face`` is the face it enters through, numbered as blocks.py's faces
(0 -x, 1 +x, 2 -y, 3 +y, 4 -z, 5 +z), or -1 when no axis bounds the entry. Callers add their own
conditions (in front of the eye, within reach, nearer than what was hit before).

The kernels inline it (``inline="always"``), so it costs what the same lines written into each kernel would. Numba's
on-disk cache keys on each kernel's own file, so after editing this file touch render.py and raycast.py
(or delete their ``__pycache__/*.nbi``) to recompile them.
"""
from __future__ import annotations

from numba import njit

PARALLEL_EPS = 1e-12         # a direction component this small counts as parallel to the slab


@njit(cache=True, inline="always")
def _axis(o: float, d: float, lo: float, hi: float, axis: int, tn: float, tf: float, face: int) -> tuple:
    """One pair of planes: narrow [tn, tf] to where the ray is between ``lo`` and ``hi`` on this axis."""
    if abs(d) < PARALLEL_EPS:
        if o < lo or o > hi:
            return 1e30, -1e30, face
        return tn, tf, face
    t1 = (lo - o) / d
    t2 = (hi - o) / d
    ff = 2 * axis
    if t1 > t2:
        t1, t2 = t2, t1
        ff = 2 * axis + 1
    if t1 > tn:
        tn = t1
        face = ff
    if t2 < tf:
        tf = t2
    return tn, tf, face


@njit(cache=True, inline="always")
def slab(ox: float, oy: float, oz: float, dx: float, dy: float, dz: float,
         x0: float, y0: float, z0: float, x1: float, y1: float, z1: float) -> tuple[float, float, int]:
    tn, tf, face = -1e30, 1e30, -1
    tn, tf, face = _axis(ox, dx, x0, x1, 0, tn, tf, face)
    tn, tf, face = _axis(oy, dy, y0, y1, 1, tn, tf, face)
    tn, tf, face = _axis(oz, dz, z0, z1, 2, tn, tf, face)
    return tn, tf, face
