"""The first-person camera (Minecraft's yaw/pitch convention, projection of world points to pixels) and the
per-frame lighting and fog vector the scene kernel reads (its layout: the ``P_*`` indices in render.py)."""
from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from .world import World


class Camera:
    """A first-person camera: eye position, yaw/pitch in Minecraft degrees (yaw 0 looks +z, pitch + looks down)."""

    def __init__(self, fov_y_deg: float = 70.0, aspect: float = 16 / 9):
        self.fov_y = fov_y_deg
        self.aspect = aspect

    def basis(self, yaw: float, pitch: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        y, p = math.radians(yaw), math.radians(pitch)
        sy, cy, sp, cp = math.sin(y), math.cos(y), math.sin(p), math.cos(p)
        fwd = np.array([-sy * cp, -sp, cy * cp])
        right = np.array([-cy, 0.0, -sy])
        up = np.array([-sy * sp, cp, cy * sp])        # right x fwd, written out
        return fwd, right, up

    def vector(self, eye: np.ndarray, yaw: float, pitch: float) -> np.ndarray:
        """The kernel's ``cam`` (float64[13]): eye, forward, right * tan(fov_x / 2), up * tan(fov_y / 2), 0.
        ``basis`` written out in floats: this runs every frame, and numpy's per-call cost on 3-vectors was most
        of it."""
        y, p = math.radians(yaw), math.radians(pitch)
        sy, cy, sp, cp = math.sin(y), math.cos(y), math.sin(p), math.cos(p)
        ty = math.tan(math.radians(self.fov_y) / 2)
        tx = ty * self.aspect
        return np.array([float(eye[0]), float(eye[1]), float(eye[2]), -sy * cp, -sp, cy * cp,
                         -cy * tx, 0.0, -sy * tx, -sy * sp * ty, cp * ty, cy * sp * ty, 0.0], np.float64)

    def project(self, eye: np.ndarray, yaw: float, pitch: float, pts: np.ndarray, W: int,
                H: int) -> tuple[np.ndarray, np.ndarray]:
        """Project world points (N, 3) to pixel coords; returns (N, 2) and a mask of points in front."""
        fwd, right, up = self.basis(yaw, pitch)
        ty = math.tan(math.radians(self.fov_y) / 2)
        tx = ty * self.aspect
        v = pts - np.asarray(eye)[None, :]
        z = v @ fwd
        front = z > 0.05
        zs = np.where(front, z, 0.05)
        sx = (v @ right) / (zs * tx)
        sy = (v @ up) / (zs * ty)
        px = (sx + 1) * 0.5 * W
        py = (1 - sy) * 0.5 * H
        return np.stack([px, py], 1), front


def sky_params(world: World, eyes_in_water: bool, night_vision: bool, fog_end: float = 48.0) -> np.ndarray:
    """The lighting/fog vector for the kernel from the world's clock and weather (plain float arithmetic: it runs
    once a frame, and numpy's per-call overhead on 3-vectors cost more than the maths)."""
    sun = world.sun_brightness()
    nv = 1.0 if night_vision else 0.0
    fog0, fog1 = fog_end * 0.55, fog_end
    k = (sun - 0.2) / 0.8
    top = [n + (d - n) * k for d, n in zip(_DAY_TOP, _NIGHT_TOP)]
    hor = [n + (d - n) * k for d, n in zip(_DAY_HOR, _NIGHT_HOR)]
    if world.raining:
        gt, gh = sum(top) / 3, sum(hor) / 3
        top = [c * 0.4 + gt * 0.6 for c in top]
        hor = [c * 0.4 + gh * 0.6 for c in hor]
    if night_vision:
        top = [max(c, d * 0.55) for c, d in zip(top, _DAY_TOP)]
        hor = [max(c, d * 0.55) for c, d in zip(hor, _DAY_HOR)]
    if eyes_in_water:
        fog0, fog1 = 2.0, 20.0
        lw = max(sun, nv)
        hor = [30.0 * lw, 60.0 * lw, 170.0 * lw]
        top = hor
    a = world.sun_angle()
    return np.array([sun, 0.42, nv, fog0, fog1, 1.0 if eyes_in_water else 0.0, 1.0 if world.raining else 0.0,
                     world.time, *top, *hor, math.cos(a), math.sin(a), 0.0], np.float32)


_DAY_TOP, _DAY_HOR = (110.0, 155.0, 255.0), (180.0, 210.0, 255.0)
_NIGHT_TOP, _NIGHT_HOR = (5.0, 6.0, 18.0), (18.0, 22.0, 45.0)
