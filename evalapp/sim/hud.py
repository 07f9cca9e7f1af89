"""The heads-up display: crosshair, hotbar with icons and counts, offhand slot, hearts, armour,
hunger, air bubbles, and the held item in the lower right. Drawn once per distinct HUD state at
640x360 (Minecraft's GUI scale 2) and cached; for other frame sizes the cached layer is resized
with INTER_LINEAR, which is what an agent would see after VPT's resize of the full frame."""
from __future__ import annotations

import math
from typing import TYPE_CHECKING

import cv2
import numpy as np

from .overlays import composite_kernel
from .textures import icon

if TYPE_CHECKING:
    from .player import Player

BASE_W, BASE_H = 640, 360
G = 2            # GUI scale


def _heart(full: bool, half: bool = False) -> np.ndarray:
    shape = ["  ## ##  ", " ####### ", "#########", "#########", " ####### ", "  #####  ", "   ###   ", "    #    "]
    t = np.zeros((8, 9, 4), np.uint8)
    for y, row in enumerate(shape):
        for x, ch in enumerate(row):
            if ch == "#":
                edge = y == 0 or x in (0, 8) or row[max(0, x - 1)] == " " or x + 1 >= len(row) or row[x + 1] == " "
                col = (20, 20, 20) if edge else ((220, 30, 30) if (full or (half and x < 4)) else (60, 30, 30))
                if full and y == 1 and x in (2, 3):
                    col = (255, 190, 190)
                t[y, x] = (*col, 255)
    return t


def _bubble() -> np.ndarray:
    t = np.zeros((8, 8, 4), np.uint8)
    cv2.circle(t, (4, 4), 3, (120, 180, 255, 255), -1)
    cv2.circle(t, (4, 4), 3, (30, 60, 160, 255), 1)
    t[2, 3] = (255, 255, 255, 255)
    return t


def _shirt() -> np.ndarray:
    t = np.zeros((8, 8, 4), np.uint8)
    t[1:8, 1:7] = (200, 200, 210, 255)
    t[1:3, 0] = t[1:3, 7] = (200, 200, 210, 255)
    t[1, 3:5] = (0, 0, 0, 0)
    return t


def _drumstick() -> np.ndarray:
    t = np.zeros((8, 8, 4), np.uint8)
    cv2.circle(t, (3, 3), 3, (170, 100, 50, 255), -1)
    cv2.line(t, (5, 5), (7, 7), (235, 225, 210, 255), 1)
    return t


_HEART_FULL, _HEART_HALF, _HEART_EMPTY = _heart(True), _heart(False, True), _heart(False)
_BUBBLE, _ARMOR, _FOOD = _bubble(), _shirt(), _drumstick()


def _up(sprite: np.ndarray, k: int = G) -> np.ndarray:
    return cv2.resize(sprite, None, fx=k, fy=k, interpolation=cv2.INTER_NEAREST)


def _text(layer: np.ndarray, s: str, x: int, y: int, scale: float = 0.4) -> None:
    cv2.putText(layer, s, (x + 1, y + 1), cv2.FONT_HERSHEY_SIMPLEX, scale, (60, 60, 60, 255), 1, cv2.LINE_AA)
    cv2.putText(layer, s, (x, y), cv2.FONT_HERSHEY_SIMPLEX, scale, (255, 255, 255, 255), 1, cv2.LINE_AA)


def _slot_box(layer: np.ndarray, x: int, y: int, selected: bool = False) -> None:
    if selected:
        cv2.rectangle(layer, (x - 2, y - 2), (x + 42, y + 42), (250, 250, 250, 255), 3)
        return
    cv2.rectangle(layer, (x, y), (x + 40, y + 40), (30, 30, 30, 170), -1)
    cv2.rectangle(layer, (x, y), (x + 40, y + 40), (120, 120, 120, 230), 2)


def _put_icon(layer: np.ndarray, item: str, count: int, x: int, y: int) -> None:
    ic = _up(icon(item))
    composite_rgba(layer, ic, x + 4, y + 4)
    if count > 1:
        s = str(count)
        _text(layer, s, x + 38 - 9 * len(s), y + 37, 0.45)


def composite_rgba(dst: np.ndarray, src: np.ndarray, x0: int, y0: int) -> None:
    """Alpha-composite RGBA onto RGBA (keeps the destination's alpha at its max)."""
    h, w = src.shape[:2]
    ys, xs = slice(max(0, y0), min(dst.shape[0], y0 + h)), slice(max(0, x0), min(dst.shape[1], x0 + w))
    s = src[ys.start - y0:ys.stop - y0, xs.start - x0:xs.stop - x0].astype(np.float32)
    d = dst[ys, xs].astype(np.float32)
    a = s[..., 3:4] / 255.0
    d[..., :3] = s[..., :3] * a + d[..., :3] * (1 - a)
    d[..., 3:4] = np.maximum(d[..., 3:4], s[..., 3:4])
    dst[ys, xs] = d.astype(np.uint8)


def draw_hud_layer(state: tuple) -> np.ndarray:
    """RGBA layer (360, 640, 4) for a HUD state tuple (see :func:`hud_state`)."""
    hotbar, selected, offhand, health, armor, air, show_air, _screen = state
    L = np.zeros((BASE_H, BASE_W, 4), np.uint8)
    cx, cy = BASE_W // 2, BASE_H // 2
    # crosshair
    L[cy - 9:cy + 10, cx - 1:cx + 1] = (235, 235, 235, 220)
    L[cy - 1:cy + 1, cx - 9:cx + 10] = (235, 235, 235, 220)
    # hotbar: 9 slots of 40 px with 0 gap, centred at the bottom
    x0 = cx - 9 * 40 // 2 - 1
    y0 = BASE_H - 44
    cv2.rectangle(L, (x0 - 2, y0 - 2), (x0 + 9 * 40 + 2, y0 + 42), (10, 10, 10, 200), 2)
    for i in range(9):
        _slot_box(L, x0 + i * 40, y0)
    for i, it in enumerate(hotbar):
        if it is not None:
            _put_icon(L, it[0], it[1], x0 + i * 40, y0)
    _slot_box(L, x0 + selected * 40, y0, selected=True)
    if offhand is not None:
        ox = x0 - 56
        _slot_box(L, ox, y0)
        _put_icon(L, offhand[0], offhand[1], ox, y0)
    # hearts (10, 2 hp each) above the left half; armour above them; food on the right; air above food
    hy = y0 - 22
    for i in range(10):
        hp = health - 2 * i
        sp = _HEART_FULL if hp >= 2 else (_HEART_HALF if hp == 1 else _HEART_EMPTY)
        composite_rgba(L, _up(sp), x0 + i * 16, hy)
    if armor > 0:
        for i in range(min(10, (armor + 1) // 2)):
            composite_rgba(L, _up(_ARMOR), x0 + i * 16, hy - 20)
    for i in range(10):
        composite_rgba(L, _up(_FOOD), x0 + 9 * 40 - 16 - i * 16, hy)
    if show_air:
        for i in range(air):
            composite_rgba(L, _up(_BUBBLE), x0 + 9 * 40 - 16 - i * 16, hy - 20)
    # xp bar
    cv2.rectangle(L, (x0, y0 - 6), (x0 + 9 * 40, y0 - 3), (20, 40, 20, 200), -1)
    return L


def hud_state(player: Player) -> tuple:
    inv = player.inventory
    hotbar = tuple((s.item, s.count) if s is not None else None for s in inv.slots[:9])
    off = (inv.offhand.item, inv.offhand.count) if inv.offhand is not None else None
    air_bubbles = max(0, math.ceil(player.air / 30))
    return (hotbar, inv.selected, off, max(0, math.ceil(player.health)), inv.armor_points(), air_bubbles,
            player.body.eyes_in_water or player.air < 300, player.screen)


# ---- held item ------------------------------------------------------------------------------------
_SKIN = (200, 150, 110, 255)


def held_item_sprite(item: str | None, pose: str) -> tuple[np.ndarray, int, int]:
    """RGBA sprite of the main-hand item (or the bare arm) and its top-left corner at 640x360."""
    if item is None:
        spr = np.zeros((150, 90, 4), np.uint8)
        pts = np.array([[25, 0], [80, 0], [90, 150], [0, 150]], np.int32)
        cv2.fillConvexPoly(spr, pts, _SKIN)
        cv2.polylines(spr, [pts], True, (150, 105, 75, 255), 2)
        x, y = 500, 240
    else:
        ic = icon(item)
        spr = cv2.resize(ic, (128, 128), interpolation=cv2.INTER_NEAREST)
        M = cv2.getRotationMatrix2D((64, 64), -12, 1.0)
        spr = cv2.warpAffine(spr, M, (128, 128), flags=cv2.INTER_NEAREST, borderValue=(0, 0, 0, 0))
        x, y = 440, 215
    if pose.startswith("swing"):
        k = int(pose[5:])
        a = math.sin(k / 6 * math.pi)
        x -= int(60 * a)
        y -= int(40 * a)
    elif pose == "draw":       # bow drawn / trident raised: pulled towards the centre
        x -= 110
        y -= 25
    elif pose == "block":      # shield raised in front
        x -= 200
        y -= 40
    return spr, x, y


class HudCache:
    """Caches the HUD layer and held-item sprite per size so a step composites instead of drawing."""

    def __init__(self):
        self._layers: dict = {}
        self._held: dict = {}

    def _layer_crop(self, state: tuple, W: int, H: int) -> tuple[np.ndarray, int, int, np.ndarray]:
        """(crop, x0, y0, layer): the layer and its smallest box holding every pixel with alpha > 0, so that a
        step composites the hotbar and hearts instead of a full-frame RGBA layer."""
        key = (state, W, H)
        v = self._layers.get(key)
        if v is None:
            base = draw_hud_layer(state)
            L = base if (W, H) == (BASE_W, BASE_H) else cv2.resize(base, (W, H), interpolation=cv2.INTER_LINEAR)
            ys, xs = np.nonzero(L[..., 3])
            if len(ys):
                y0, y1, x0, x1 = int(ys.min()), int(ys.max()) + 1, int(xs.min()), int(xs.max()) + 1
            else:
                y0 = y1 = x0 = x1 = 0
            v = (np.ascontiguousarray(L[y0:y1, x0:x1]), x0, y0, L)
            if len(self._layers) > 256:
                self._layers.clear()
            self._layers[key] = v
        return v

    def held(self, item: str | None, pose: str, W: int, H: int) -> tuple[np.ndarray, int, int]:
        key = (item, pose, W, H)
        v = self._held.get(key)
        if v is None:
            spr, x, y = held_item_sprite(item, pose)
            sx, sy = W / BASE_W, H / BASE_H
            if (W, H) != (BASE_W, BASE_H):
                nw, nh = max(1, round(spr.shape[1] * sx)), max(1, round(spr.shape[0] * sy))
                spr = cv2.resize(spr, (nw, nh), interpolation=cv2.INTER_LINEAR)
            v = (np.ascontiguousarray(spr), int(round(x * sx)), int(round(y * sy)))
            if len(self._held) > 512:
                self._held.clear()
            self._held[key] = v
        return v

    def draw(self, frame: np.ndarray, player: Player, pose: str) -> None:
        H, W = frame.shape[:2]
        if player.screen is None and not player.sleeping:
            main = player.inventory.mainhand
            spr, x, y = self.held(main.item if main is not None else None, pose, W, H)
            composite_kernel(frame, spr, x, y)
        crop, x0, y0, _ = self._layer_crop(hud_state(player), W, H)
        composite_kernel(frame, crop, x0, y0)
