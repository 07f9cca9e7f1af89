"""The first-person frame: the ray-cast scene (at a lower resolution for wide frames, then upscaled), and
what is drawn over it at the output resolution (rain, leads, hurt flash, sleep fade, the HUD).

State: the output size, the camera, the HUD cache, and the per-row work counters and row order the kernel
reuses between frames."""
from __future__ import annotations

import math
from typing import TYPE_CHECKING

import cv2
import numba
import numpy as np

from .camera import Camera, sky_params
from .entities import Mob
from .hud import HudCache
from .overlays import rain_kernel
from .physics import BOX_LUT
from .screens.draw import ScreenPainter
from .render import (
    ATLAS,
    E_CX,
    E_CZ,
    E_HX,
    E_HY,
    E_HZ,
    E_SIZE,
    E_YAW,
    FACE_LUT,
    FACING_LUT,
    P_SKY_HOR,
    SHAPE_LUT,
    T_OUTLINE,
    T_STAGE,
    T_X,
    T_Z,
    WATERLOGGED,
    render_kernel,
    row_order,
)

if TYPE_CHECKING:
    from .player import Player
    from .world import World

FULL_RES_MAX_W = 320         # frames wider than this cast the scene at half resolution by default
CAVE_FOG = (22, 22, 28)
FOG_CULL = 56                # entities farther than this (blocks, any axis) are inside the fog
BEHIND_CULL = -3.0           # and entities this far behind the camera are not seen
RAIN_STRENGTH = 0.45
NO_TARGET = -(1 << 30)


class View:
    def __init__(self, render_size: tuple[int, int] = (640, 360), fov: float = 70.0, hud: bool = True,
                 scene_scale: float | None = None):
        W, H = int(render_size[0]), int(render_size[1])
        if W < 8 or H < 8:
            raise ValueError(f"render_size must be (width, height) of at least 8x8, got {render_size!r}")
        # The 3D scene of frames wider than 320 px is ray cast at half resolution and upscaled 2x (nearest)
        # before the HUD is drawn at full resolution: 4x fewer rays keeps 640x360 above 60 steps/s on two
        # cores, and Minecraft's 16-texel blocks stay crisp. scene_scale=1.0 casts every pixel.
        if scene_scale is not None and not 0.1 <= float(scene_scale) <= 1.0:
            raise ValueError(f"scene_scale must be in [0.1, 1], got {scene_scale!r}")
        self.render_size = (W, H)
        self.camera = Camera(fov, 16 / 9)       # Minecraft's 16:9 window, whatever the output size
        self.hud_enabled = hud
        self.scene_scale = scene_scale
        self.hud = HudCache()
        self.screens = ScreenPainter()
        self.row_work = None
        self._row_order_h = None
        self._row_order_arr = None

    def frame(self, world: World, player: Player, entities: list, target: tuple, size: tuple[int,
              int] | None = None) -> np.ndarray:
        """The frame (H, W, 3) uint8 at ``size`` = (width, height) (default render_size); ``target`` is what
        ``SimEnv.target()`` returns (the looked-at block gets its outline and cracks)."""
        W, H = size if size is not None else self.render_size
        scale = self.scene_scale if self.scene_scale is not None else (0.5 if W > FULL_RES_MAX_W else 1.0)
        if scale < 1.0:
            sw, sh = max(8, int(round(W * scale))), max(8, int(round(H * scale)))
            scene = self.scene(world, player, entities, target, sw, sh)
            out = cv2.resize(scene, (W, H), interpolation=cv2.INTER_NEAREST)
        else:
            out = self.scene(world, player, entities, target, W, H)
        self.overlays(out, world, player, entities, W, H)
        return out

    def scene(self, world: World, player: Player, entities: list, target: tuple, W: int, H: int) -> np.ndarray:
        p, w = player, world
        out = np.empty((H, W, 3), np.uint8)
        eye = p.eye
        cam = self.camera.vector(eye, p.yaw, p.pitch)
        params = sky_params(w, p.body.eyes_in_water, p.night_vision)
        wx, wz = w.wrap(math.floor(eye[0]), math.floor(eye[2]))
        if eye[1] < w.heightmap[wx, wz] - 1 and not p.night_vision:
            params[P_SKY_HOR:P_SKY_HOR + 3] = CAVE_FOG
        ents, rects = self.entity_boxes(p, entities, eye, W, H)
        tgt = self._target(w, p, target)
        # wrap the eye into the grid so that the masked indices line up
        sx = math.floor(eye[0] / w.sx) * w.sx
        sz = math.floor(eye[2] / w.sz) * w.sz
        cam[0] -= sx
        cam[2] -= sz
        if len(ents):
            ents[:, E_CX] -= sx
            ents[:, E_CZ] -= sz
        render_kernel(out, w.blocks, w.meta, w.heightmap, w.ctop, w.ctop_solid, ATLAS, FACE_LUT, SHAPE_LUT, BOX_LUT,
                      WATERLOGGED, FACING_LUT, cam, params, ents if len(ents) else np.zeros((1, E_SIZE), np.float32),
                      rects, len(ents), tgt, int(min(w.sy, w.max_y + 1)), self._row_work(H), self._row_order(H))
        return out

    @staticmethod
    def _target(w: World, p: Player, target: tuple) -> np.ndarray:
        """The kernel's target vector: the looked-at block's cell, its crack stage, the outline flag."""
        kind, thing, _ = target
        tgt = np.array([NO_TARGET, -1, 0, 0, 0], np.int64)
        if kind == "block":
            x, y, z, _f = thing
            tgt[T_X:T_Z + 1] = (x & (w.sx - 1), y, z & (w.sz - 1))
            stage = int(p.break_progress * 10) if p.break_target == (x, y, z) else 0
            tgt[T_STAGE] = min(10, stage)
            tgt[T_OUTLINE] = 1
        return tgt

    def overlays(self, out: np.ndarray, world: World, player: Player, entities: list, W: int, H: int) -> None:
        """Rain, leads, hurt flash, sleep fade and the HUD, all drawn at the output resolution."""
        p, w = player, world
        eye = p.eye
        wx, wz = w.wrap(math.floor(eye[0]), math.floor(eye[2]))
        if w.raining and eye[1] >= w.heightmap[wx, wz]:
            rain_kernel(out, int(w.time), RAIN_STRENGTH)
        self.draw_leads(out, p, entities, eye, W, H)
        if p.hurt_flash > 0:
            out[:] = (out * 0.75 + np.array([255, 0, 0]) * 0.25).astype(np.uint8)
        if p.sleeping:
            k = min(1.0, p.sleep_ticks / 60.0)
            out[:] = (out * (1 - 0.9 * k)).astype(np.uint8)
        if self.hud_enabled:
            pose = "idle"
            if p.swing > 0:
                pose = f"swing{p.swing}"
            elif p.using in ("bow", "trident") and p.use_ticks > 0:
                pose = "draw"
            elif p.using == "shield":
                pose = "block"
            self.hud.draw(out, p, pose)
        if p.gui is not None:          # a screen is drawn even without the HUD: it is what the player sees
            self.screens.draw(out, p)

    def _row_work(self, H: int):
        """Per-row DDA iteration counts of the last frame (a load-independent cost measure for benchmarks)."""
        if self.row_work is None or len(self.row_work) != H:
            self.row_work = np.zeros(H, np.int64)
        return self.row_work

    def _row_order(self, H: int):
        """Interleaved rows for the kernel's threads (any permutation is correct; this one balances the load).
        The thread count is read once per frame height: numba.get_num_threads() costs ~15 us a call."""
        if self._row_order_h != H:
            self._row_order_h, self._row_order_arr = H, row_order(H, numba.get_num_threads())
        return self._row_order_arr

    def entity_boxes(self, player: Player, entities: list, eye: np.ndarray, W: int, H: int) -> tuple[np.ndarray,
                     np.ndarray]:
        """The kernel's entity box records (N, E_SIZE) and their screen rectangles (N, 4)."""
        recs = []
        fwd = player.look()
        ex, ey, ez = float(eye[0]), float(eye[1]), float(eye[2])
        for e in entities:
            vx, vy, vz = e.body.pos[0] - ex, e.body.pos[1] - ey, e.body.pos[2] - ez
            if max(abs(vx), abs(vy), abs(vz)) > FOG_CULL or vx * fwd[0] + vy * fwd[1] + vz * fwd[2] < BEHIND_CULL:
                continue
            recs.extend(e.boxes())
        if not recs:
            return np.zeros((0, E_SIZE), np.float32), np.zeros((1, 4), np.int64)
        ents = np.array(recs, np.float32)
        rects = self._screen_rects(player, ents, eye, W, H)
        return ents, rects

    def _screen_rects(self, p: Player, ents: np.ndarray, eye: np.ndarray, W: int, H: int):
        """Screen rectangles (x0, y0, x1, y1) from the 8 corners of each box; the full frame for a box that
        crosses the camera plane, an empty one for a box behind it."""
        sgn = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], np.float64)
        c, s = np.cos(ents[:, E_YAW]), np.sin(ents[:, E_YAW])
        lx = sgn[None, :, 0] * ents[:, None, E_HX]
        ly = sgn[None, :, 1] * ents[:, None, E_HY]
        lz = sgn[None, :, 2] * ents[:, None, E_HZ]
        wx = ents[:, None, 0] + c[:, None] * lx - s[:, None] * lz
        wy = ents[:, None, 1] + ly
        wz = ents[:, None, 2] + s[:, None] * lx + c[:, None] * lz
        pts = np.stack([wx, wy, wz], -1).reshape(-1, 3)
        pix, front = self.camera.project(eye, p.yaw, p.pitch, pts, W, H)
        pix = pix.reshape(len(ents), 8, 2)
        front = front.reshape(len(ents), 8)
        rects = np.empty((len(ents), 4), np.int64)
        rects[:, 0] = np.floor(pix[..., 0].min(1)) - 1
        rects[:, 1] = np.floor(pix[..., 1].min(1)) - 1
        rects[:, 2] = np.ceil(pix[..., 0].max(1)) + 1
        rects[:, 3] = np.ceil(pix[..., 1].max(1)) + 1
        partial = ~front.all(1)
        rects[partial] = (0, 0, W, H)
        behind = ~front.any(1)
        rects[behind] = (1, 1, -1, -1)
        return rects

    def draw_leads(self, out: np.ndarray, p: Player, entities: list, eye: np.ndarray, W: int, H: int) -> None:
        pts = [e.pos + np.array([0, e.body.height * 0.8, 0]) for e in entities
               if isinstance(e, Mob) and e.leashed_to == "player"]
        if not pts:
            return
        pix, front = self.camera.project(eye, p.yaw, p.pitch, np.array(pts), W, H)
        hand = (int(W * 0.78), H)
        for (x, y), f in zip(pix, front):
            if f:
                cv2.line(out, hand, (int(x), int(y)), (120, 85, 50), max(1, W // 320), cv2.LINE_AA)
