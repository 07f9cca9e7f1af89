"""Pictures of the screens, drawn like Minecraft's: a dimmed world behind a grey window with sunken slots, item
icons with their counts, the recipe book, the furnace's flame and arrow, the enchanting offers, the stonecutter's
list, and the mouse cursor with the carried stack under it.

The window is drawn at 640x360 (GUI scale 2) once per distinct content and cached (other frame sizes get it
resized with INTER_LINEAR, as the agent's view of a 640x360 frame is); each frame then composites it and draws
only the hovered-slot highlight, the cursor and the carried stack, so an open screen costs about what the HUD does.
"""
from __future__ import annotations

from typing import TYPE_CHECKING

import cv2
import numpy as np

from ..hud import composite_rgba
from ..overlays import composite_kernel
from ..textures import icon
from . import layout
from .layout import G, SLOT
from .machines import Furnace
from .recipes import COOK_TICKS

if TYPE_CHECKING:
    from ..items import Inventory, ItemStack
    from ..player import Player
    from .state import Screen

BG, LIGHT, DARK, SLOT_BG = (198, 198, 198), (255, 255, 255), (85, 85, 85), (139, 139, 139)
LABEL = (64, 64, 64)
DIM_ALPHA = 150                      # the dark veil over the world behind a screen
FONT = cv2.FONT_HERSHEY_SIMPLEX
ROMAN = {1: "I", 2: "II", 3: "III"}
FLAME_STEPS, ARROW_STEPS = 14, 24     # Minecraft's sprite heights / widths: progress drawn in these steps


def _panel(L: np.ndarray, x0: int, y0: int, x1: int, y1: int) -> None:
    """A raised grey panel with Minecraft's bevel (light top-left, dark bottom-right, black rim)."""
    cv2.rectangle(L, (x0, y0), (x1 - 1, y1 - 1), (0, 0, 0, 255), -1)
    cv2.rectangle(L, (x0 + 2, y0 + 2), (x1 - 3, y1 - 3), (*LIGHT, 255), -1)
    cv2.rectangle(L, (x0 + 6, y0 + 6), (x1 - 3, y1 - 3), (*DARK, 255), -1)
    cv2.rectangle(L, (x0 + 6, y0 + 6), (x1 - 7, y1 - 7), (*BG, 255), -1)


def _sunken(L: np.ndarray, x: int, y: int, w: int, h: int, fill: tuple = SLOT_BG) -> None:
    cv2.rectangle(L, (x, y), (x + w - 1, y + h - 1), (*LIGHT, 255), -1)
    cv2.rectangle(L, (x, y), (x + w - 3, y + h - 3), (55, 55, 55, 255), -1)
    cv2.rectangle(L, (x + 2, y + 2), (x + w - 3, y + h - 3), (*fill, 255), -1)


def text(L: np.ndarray, s: str, x: int, y: int, scale: float = 0.45, col: tuple = LABEL, shadow: bool = False) -> None:
    if shadow:
        cv2.putText(L, s, (x + 2, y + 2), FONT, scale, (62, 62, 62, 255), 1, cv2.LINE_AA)
    cv2.putText(L, s, (x, y), FONT, scale, (*col, 255), 1, cv2.LINE_AA)


def put_stack(L: np.ndarray, item: str, count: int, x: int, y: int, size: int = 16 * G) -> None:
    """An item icon with its count (white with a shadow, bottom right) at the top-left (x, y)."""
    ic = cv2.resize(icon(item), (size, size), interpolation=cv2.INTER_NEAREST)
    composite_rgba(L, ic, x, y)
    if count > 1:
        s = str(count)
        text(L, s, x + size - 10 * len(s), y + size, 0.5, LIGHT, shadow=True)


def _slot(L: np.ndarray, w: layout.Widget, stack: ItemStack | None, big: bool = False) -> None:
    if big:       # the output slot: Minecraft's 26-pixel frame around an 18-pixel slot
        _sunken(L, w.x - 8, w.y - 8, w.w + 16, w.h + 16)
    else:
        _sunken(L, w.x, w.y, w.w, w.h)
    if stack is not None:
        put_stack(L, stack.item, stack.count, w.x + G, w.y + G)


def _arrow(L: np.ndarray, x: int, y: int, progress: float, col: tuple = (128, 128, 128)) -> None:
    """The right-pointing progress arrow (22 x 16 GUI px), filled white up to ``progress``."""
    pts = np.array([[x, y + 10], [x + 28, y + 10], [x + 28, y + 2], [x + 44, y + 16], [x + 28, y + 30],
                    [x + 28, y + 22], [x, y + 22]], np.int32)
    cv2.fillPoly(L, [pts], (*col, 255))
    if progress > 0:
        mask = np.zeros(L.shape[:2], np.uint8)
        cv2.fillPoly(mask, [pts], 1)
        mask[:, x + int(44 * progress) + 1:] = 0
        L[mask.astype(bool)] = (255, 255, 255, 255)


def _flame(L: np.ndarray, x: int, y: int, lit: float) -> None:
    """The furnace's flame (14 x 14 GUI px): grey outline, filled orange from the bottom by ``lit``."""
    pts = np.array([[x + 14, y], [x + 24, y + 12], [x + 26, y + 24], [x + 14, y + 28], [x + 2, y + 24],
                    [x + 4, y + 12]], np.int32)
    cv2.fillPoly(L, [pts], (120, 120, 120, 255))
    if lit > 0:
        mask = np.zeros(L.shape[:2], np.uint8)
        cv2.fillPoly(mask, [pts], 1)
        mask[: y + int(28 * (1 - lit))] = 0
        L[mask.astype(bool)] = (255, 150, 20, 255)


def _book_icon(L: np.ndarray, x: int, y: int) -> None:
    """The green recipe-book button."""
    _sunken(L, x, y, 20 * G, 18 * G, (120, 160, 110))
    cv2.rectangle(L, (x + 10, y + 6), (x + 28, y + 29), (40, 110, 40, 255), -1)
    cv2.rectangle(L, (x + 13, y + 6), (x + 28, y + 27), (235, 230, 210, 255), -1)
    cv2.rectangle(L, (x + 10, y + 6), (x + 13, y + 29), (20, 70, 20, 255), -1)


def state_key(g: Screen, inv: Inventory) -> tuple:
    """Everything the cached window picture depends on."""
    def s(x: ItemStack | None) -> tuple | None:
        return None if x is None else (x.item, x.count, bool(x.tags))
    slots = tuple((w.section, w.index, s(g.get(inv, w.section, w.index))) for w in g.widgets() if w.kind == "slot")
    furnace = None
    if isinstance(g.machine, Furnace):
        m = g.machine
        furnace = (int(FLAME_STEPS * m.burn / max(1, m.burn_total) + 0.999) if m.lit else 0,
                   int(ARROW_STEPS * m.cook / COOK_TICKS))
    book = None
    if g.book_open and g.side:
        book = tuple(all(inv.count(it) >= n for it, n in r.ingredients().items()) for r in g.book())
    lapis = g.work.slots[1].count if g.kind == "enchanting_table" and g.work.slots[1] is not None else 0
    return (g.kind, g.book_open, slots, furnace, book, g.offers(), lapis, g.selected, g.cuts())


def window_layer(g: Screen, inv: Inventory, key: tuple) -> np.ndarray:
    """The (360, 640, 4) RGBA picture of a screen (without cursor and carried stack)."""
    L = np.zeros((layout.FRAME_H, layout.FRAME_W, 4), np.uint8)
    L[..., 3] = DIM_ALPHA
    book_open = g.book_open and g.kind in layout.BOOK_SCREENS
    ox, oy = layout.window_origin(book_open)
    _panel(L, ox, oy, ox + layout.WIN_W, oy + layout.WIN_H + (4 if g.kind == "chest" else 0))
    text(L, layout.TITLES[g.kind], ox + 16 if g.kind != "inventory" else ox + 194, oy + 22)
    inv_y = 85 if g.kind == "chest" else 84
    text(L, "Inventory", ox + 16, oy + (inv_y - 6) * G)
    if g.kind == "inventory":
        for i, part in enumerate(("head", "chest", "legs", "feet")):
            w = layout.Widget("slot", "armor", i, ox + 7 * G, oy + (7 + 18 * i) * G, SLOT, SLOT)
            _slot(L, w, inv.armor[part])
        cv2.rectangle(L, (ox + 26 * G, oy + 8 * G), (ox + 75 * G, oy + 78 * G), (0, 0, 0, 255), -1)
        _player_figure(L, ox + 50 * G, oy + 12 * G)
        _slot(L, layout.Widget("slot", "offhand", 0, ox + 76 * G, oy + 61 * G, SLOT, SLOT), inv.offhand)
        _arrow(L, ox + 134 * G, oy + 28 * G + 2, 0.0)
    elif g.kind == "crafting_table":
        _arrow(L, ox + 90 * G, oy + 35 * G, 0.0)
    elif g.kind == "furnace":
        lit, cook = key[3]
        _flame(L, ox + 56 * G, oy + 36 * G, lit / FLAME_STEPS)
        _arrow(L, ox + 79 * G, oy + 34 * G, cook / ARROW_STEPS)
    elif g.kind == "enchanting_table":
        _enchant_panel(L, g, ox, oy, key[6])
    elif g.kind == "stonecutter":
        _sunken(L, ox + 51 * G, oy + 14 * G, 66 * G, 56 * G, (110, 110, 110))
    for w in g.widgets():
        if w.kind == "slot":
            _slot(L, w, g.get(inv, w.section, w.index), big=w.section == "output" and g.kind != "stonecutter")
        elif w.section == "book":
            _book_icon(L, w.x, w.y)
        elif w.section == "cut":
            cuts = g.cuts()
            if w.index < len(cuts):
                fill = (140, 200, 140) if w.index == g.selected else (170, 170, 170)
                _sunken(L, w.x, w.y, w.w, w.h, fill)
                put_stack(L, cuts[w.index][0], cuts[w.index][1], w.x, w.y + 2)
    if book_open:
        _book_panel(L, g, key[4])
    return L


def _player_figure(L: np.ndarray, cx: int, y: int) -> None:
    """A blocky player standing in the inventory's preview box."""
    skin, shirt, legs = (200, 150, 110, 255), (40, 170, 190, 255), (60, 60, 160, 255)
    cv2.rectangle(L, (cx - 16, y), (cx + 16, y + 30), skin, -1)
    cv2.rectangle(L, (cx - 10, y + 12), (cx - 5, y + 16), (60, 40, 120, 255), -1)
    cv2.rectangle(L, (cx + 5, y + 12), (cx + 10, y + 16), (60, 40, 120, 255), -1)
    cv2.rectangle(L, (cx - 16, y + 32), (cx + 16, y + 78), shirt, -1)
    cv2.rectangle(L, (cx - 28, y + 32), (cx - 18, y + 76), skin, -1)
    cv2.rectangle(L, (cx + 18, y + 32), (cx + 28, y + 76), skin, -1)
    cv2.rectangle(L, (cx - 16, y + 80), (cx + 16, y + 124), legs, -1)


def _enchant_panel(L: np.ndarray, g: Screen, ox: int, oy: int, lapis: int) -> None:
    # the open book above the two slots
    cv2.rectangle(L, (ox + 12 * G, oy + 12 * G), (ox + 50 * G, oy + 40 * G), (110, 40, 30, 255), -1)
    cv2.rectangle(L, (ox + 15 * G, oy + 14 * G), (ox + 30 * G, oy + 38 * G), (235, 230, 210, 255), -1)
    cv2.rectangle(L, (ox + 32 * G, oy + 14 * G), (ox + 47 * G, oy + 38 * G), (225, 220, 200, 255), -1)
    offers = g.offers()
    for w in g.widgets():
        if w.section != "offer":
            continue
        if w.index >= len(offers):
            _sunken(L, w.x, w.y, w.w, w.h, (140, 120, 110))
            continue
        name, level, cost = offers[w.index]
        ok = lapis >= cost
        _sunken(L, w.x, w.y, w.w, w.h, (200, 170, 220) if ok else (150, 130, 130))
        cv2.circle(L, (w.x + 18, w.y + w.h // 2), 12, (60, 200, 60, 255) if ok else (90, 110, 90, 255), -1)
        text(L, str(cost), w.x + 13, w.y + w.h // 2 + 6, 0.5, LIGHT)
        label = f"{name.replace('_', ' ').title()} {ROMAN.get(level, level)}"
        text(L, label, w.x + 36, w.y + w.h // 2 + 6, 0.42, (60, 30, 70) if ok else (90, 80, 80))


def _book_panel(L: np.ndarray, g: Screen, craftable: tuple) -> None:
    bx, by = layout.book_origin()
    _panel(L, bx, by, bx + layout.BOOK_W, by + layout.WIN_H)
    text(L, "Recipe Book", bx + 16, by + 26, 0.55)
    book = g.book()
    for w in g.widgets():
        if w.section != "recipe" or w.index >= len(book):
            continue
        r = book[w.index]
        fill = (160, 200, 160) if craftable[w.index] else (200, 120, 110)
        _sunken(L, w.x + 2, w.y + 2, w.w - 4, w.h - 4, fill)
        put_stack(L, r.output, r.count, w.x + 9, w.y + 9)


_ARROW_SHAPE = ["X          ", "XX         ", "XWX        ", "XWWX       ", "XWWWX      ", "XWWWWX     ",
                "XWWWWWX    ", "XWWWWWWX   ", "XWWWWWWWX  ", "XWWWWWWWWX ", "XWWWWWXXXXX", "XWWXWWX    ",
                "XWX XWWX   ", "XX  XWWX   ", "X    XWWX  ", "     XWWX  ", "      XX   "]


def _cursor_sprite() -> np.ndarray:
    t = np.zeros((len(_ARROW_SHAPE), len(_ARROW_SHAPE[0]), 4), np.uint8)
    for y, row in enumerate(_ARROW_SHAPE):
        for x, ch in enumerate(row):
            if ch == "X":
                t[y, x] = (0, 0, 0, 255)
            elif ch == "W":
                t[y, x] = (255, 255, 255, 255)
    return t


CURSOR = _cursor_sprite()


class ScreenPainter:
    """Caches window pictures per (content, frame size) and the cursor and carried-stack sprites per size."""

    def __init__(self):
        self._layers: dict = {}
        self._sprites: dict = {}

    def _layer(self, g: Screen, inv: Inventory, W: int, H: int) -> np.ndarray:
        key = state_key(g, inv)
        v = self._layers.get((key, W, H))
        if v is None:
            base = self._layers.get((key, layout.FRAME_W, layout.FRAME_H))
            if base is None:
                base = window_layer(g, inv, key)
            v = base if (W, H) == (layout.FRAME_W, layout.FRAME_H) else \
                cv2.resize(base, (W, H), interpolation=cv2.INTER_LINEAR)
            if len(self._layers) > 64:
                self._layers.clear()
            self._layers[(key, W, H)] = v
        return v

    def _sprite(self, what: tuple, W: int, H: int) -> np.ndarray:
        v = self._sprites.get((what, W, H))
        if v is None:
            if what[0] == "cursor":
                spr = cv2.resize(CURSOR, None, fx=G, fy=G, interpolation=cv2.INTER_NEAREST)
            else:
                spr = np.zeros((16 * G + 8, 16 * G + 8, 4), np.uint8)
                put_stack(spr, what[1], what[2], 0, 0)
            if (W, H) != (layout.FRAME_W, layout.FRAME_H):
                spr = cv2.resize(spr, (max(1, round(spr.shape[1] * W / layout.FRAME_W)),
                                       max(1, round(spr.shape[0] * H / layout.FRAME_H))), interpolation=cv2.INTER_AREA)
            v = np.ascontiguousarray(spr)
            if len(self._sprites) > 256:
                self._sprites.clear()
            self._sprites[(what, W, H)] = v
        return v

    def draw(self, frame: np.ndarray, player: Player) -> None:
        g = player.gui
        H, W = frame.shape[:2]
        sx, sy = W / layout.FRAME_W, H / layout.FRAME_H
        composite_kernel(frame, self._layer(g, player.inventory, W, H), 0, 0)
        w = g.hovered()
        if w is not None:            # Minecraft whitens the slot under the mouse
            x0, y0 = int((w.x + G) * sx), int((w.y + G) * sy)
            x1, y1 = int((w.x + w.w - G) * sx), int((w.y + w.h - G) * sy)
            patch = frame[y0:y1, x0:x1]
            patch[:] = (patch.astype(np.uint16) * 3 // 5 + 102).astype(np.uint8)
        cx, cy = g.cursor
        if g.carried is not None:
            c = g.carried
            spr = self._sprite(("stack", c.item, c.count), W, H)
            composite_kernel(frame, spr, int((cx - 8 * G) * sx), int((cy - 8 * G) * sy))
        composite_kernel(frame, self._sprite(("cursor",), W, H), int(cx * sx), int(cy * sy))
