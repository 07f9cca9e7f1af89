"""Where everything sits on each screen, in pixels of the 640x360 frame.

Positions are Minecraft's container layouts in GUI pixels (a 176 x 166 window, 18-pixel slot pitch, the player's
inventory at y 84 and its hotbar row at y 142), drawn at GUI scale 2 as MineRL's 640x360 window does. Opening the
recipe book moves the window right to make room for the book on its left, as Minecraft does on a wide window.
A widget is a slot (``section``, ``index``) or a button (``section`` = its name, ``index`` = which one).
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

G = 2                                # GUI scale
FRAME_W, FRAME_H = 640, 360
WIN_W, WIN_H = 176 * G, 166 * G
SLOT = 18 * G                        # slot pitch (and hit box)
BOOK_W = 138 * G
BOOK_COLS, BOOK_ROWS, BOOK_CELL = 5, 4, 25 * G
BOOK_SCREENS = ("inventory", "crafting_table")
GRID_SIDE = {"inventory": 2, "crafting_table": 3}
CUT_COLS, CUT_ROWS = 4, 3
TITLES = {"inventory": "Crafting", "crafting_table": "Crafting", "furnace": "Furnace", "enchanting_table": "Enchant",
          "stonecutter": "Stonecutter", "chest": "Chest"}


@dataclass(frozen=True)
class Widget:
    kind: str                        # "slot" | "button"
    section: str                     # slots: inventory grid output input fuel tool lapis chest; buttons: book recipe offer cut
    index: int
    x: int                           # top-left in frame pixels
    y: int
    w: int
    h: int

    def contains(self, px: float, py: float) -> bool:
        return self.x <= px < self.x + self.w and self.y <= py < self.y + self.h

    @property
    def centre(self) -> tuple[float, float]:
        return self.x + self.w / 2, self.y + self.h / 2


def window_origin(book_open: bool) -> tuple[int, int]:
    y = (FRAME_H - WIN_H) // 2
    if book_open:
        return FRAME_W - WIN_W - 4, y
    return (FRAME_W - WIN_W) // 2, y


def book_origin() -> tuple[int, int]:
    x0, y0 = window_origin(True)
    return x0 - BOOK_W - 4, y0


@lru_cache(maxsize=32)
def widgets(kind: str, book_open: bool = False) -> tuple[Widget, ...]:
    """Every clickable thing of a screen, in drawing order."""
    ox, oy = window_origin(book_open and kind in BOOK_SCREENS)
    out: list[Widget] = []

    def slot(section: str, index: int, gx: int, gy: int) -> None:
        out.append(Widget("slot", section, index, ox + (gx - 1) * G, oy + (gy - 1) * G, SLOT, SLOT))

    def button(section: str, index: int, gx: int, gy: int, gw: int, gh: int) -> None:
        out.append(Widget("button", section, index, ox + gx * G, oy + gy * G, gw * G, gh * G))

    inv_y = 84
    if kind == "chest":
        for i in range(27):
            slot("chest", i, 8 + (i % 9) * 18, 18 + (i // 9) * 18)
        inv_y = 85
    elif kind == "inventory":
        for i in range(4):
            slot("grid", i, 98 + (i % 2) * 18, 18 + (i // 2) * 18)
        slot("output", 0, 154, 28)
        button("book", 0, 104, 61, 20, 18)
    elif kind == "crafting_table":
        for i in range(9):
            slot("grid", i, 30 + (i % 3) * 18, 17 + (i // 3) * 18)
        slot("output", 0, 124, 35)
        button("book", 0, 5, 34, 20, 18)
    elif kind == "furnace":
        slot("input", 0, 56, 17)
        slot("fuel", 0, 56, 53)
        slot("output", 0, 116, 35)
    elif kind == "enchanting_table":
        slot("tool", 0, 15, 47)
        slot("lapis", 0, 35, 47)
        for i in range(3):
            button("offer", i, 60, 14 + 19 * i, 108, 19)
    elif kind == "stonecutter":
        slot("input", 0, 20, 33)
        slot("output", 0, 143, 33)
        for i in range(CUT_COLS * CUT_ROWS):
            button("cut", i, 52 + (i % CUT_COLS) * 16, 15 + (i // CUT_COLS) * 18, 16, 18)
    else:
        raise ValueError(f"no screen called {kind!r}")
    for i in range(27):                          # main inventory rows: player slots 9..35
        slot("inventory", 9 + i, 8 + (i % 9) * 18, inv_y + (i // 9) * 18)
    for i in range(9):                           # hotbar: player slots 0..8
        slot("inventory", i, 8 + i * 18, inv_y + 58)
    if book_open and kind in BOOK_SCREENS:
        bx, by = book_origin()
        for i in range(BOOK_COLS * BOOK_ROWS):
            out.append(Widget("button", "recipe", i, bx + 8 + (i % BOOK_COLS) * BOOK_CELL,
                              by + 40 + (i // BOOK_COLS) * BOOK_CELL, BOOK_CELL, BOOK_CELL))
    return tuple(out)


def window_rect(kind: str, book_open: bool) -> tuple[int, int, int, int]:
    """(x0, y0, x1, y1) of the window and, when open, the book beside it."""
    ox, oy = window_origin(book_open and kind in BOOK_SCREENS)
    x0 = book_origin()[0] if book_open and kind in BOOK_SCREENS else ox
    return x0, oy, ox + WIN_W, oy + WIN_H


def hit(kind: str, book_open: bool, px: float, py: float) -> Widget | None:
    for w in widgets(kind, book_open):
        if w.contains(px, py):
            return w
    return None


def find(kind: str, book_open: bool, section: str, index: int = 0) -> Widget:
    for w in widgets(kind, book_open):
        if w.section == section and w.index == index:
            return w
    raise KeyError(f"screen {kind!r} has no {section}[{index}]")
