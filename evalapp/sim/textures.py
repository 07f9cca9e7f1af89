"""Procedural 16x16 textures and item icons (no downloaded assets).

Everything is drawn from a fixed seed so frames are identical across runs. ``ATLAS`` is a
(N, 16, 16, 4) uint8 RGBA array the ray caster samples; ``TEX`` maps a texture name to its index.
Item icons live in the same atlas (``icon:<item>``) so dropped items render as small textured cubes.
"""
from __future__ import annotations

import numpy as np

from .blocks import BLOCK_LIST, face_texture_names
from .items import DYE_COLORS, ITEM_LIST, Item

S = 16
_rng = np.random.default_rng(1234)


def _noise(base: tuple, amp: float, size: int = S, alpha: int = 255) -> np.ndarray:
    base = np.array(base, np.float32)
    n = _rng.uniform(-amp, amp, (size, size, 1)).astype(np.float32)
    rgb = np.clip(base[None, None, :] * (1 + n), 0, 255)
    out = np.empty((size, size, 4), np.uint8)
    out[..., :3] = rgb
    out[..., 3] = alpha
    return out


def _blank() -> np.ndarray:
    return np.zeros((S, S, 4), np.uint8)


def _px(t: np.ndarray, y: int, x: int, rgb: tuple, a: int = 255) -> None:
    if 0 <= y < S and 0 <= x < S:
        t[y, x, :3] = rgb
        t[y, x, 3] = a


def _rect(t: np.ndarray, y0: int, x0: int, y1: int, x1: int, rgb: tuple, a: int = 255) -> None:
    t[max(0, y0):y1, max(0, x0):x1, :3] = rgb
    t[max(0, y0):y1, max(0, x0):x1, 3] = a


def _line(t: np.ndarray, y0: int, x0: int, y1: int, x1: int, rgb: tuple, width: int = 1) -> None:
    n = max(abs(y1 - y0), abs(x1 - x0)) + 1
    for i in range(n):
        f = i / max(1, n - 1)
        y, x = round(y0 + (y1 - y0) * f), round(x0 + (x1 - x0) * f)
        for dy in range(width):
            for dx in range(width):
                _px(t, y + dy, x + dx, rgb)


def _block_textures() -> dict[str, np.ndarray]:
    T: dict[str, np.ndarray] = {}
    T["stone"] = _noise((125, 125, 125), 0.12)
    T["dirt"] = _noise((134, 96, 67), 0.18)
    T["grass_top"] = _noise((95, 159, 53), 0.16)
    gs = _noise((134, 96, 67), 0.18)
    top = _noise((95, 159, 53), 0.16)
    edge = 3 + _rng.integers(0, 3, S)
    for x in range(S):
        gs[: edge[x], x] = top[: edge[x], x]
    T["grass_side"] = gs
    c = _noise((120, 120, 120), 0.1)
    for _ in range(14):   # cobble stones: darker outlines
        y, x = _rng.integers(0, S, 2)
        c[y, max(0, x - 2):x + 2, :3] = (80, 80, 80)
        c[max(0, y - 2):y + 2, x, :3] = (85, 85, 85)
    T["cobblestone"] = c
    m = c.copy()
    mask = _rng.random((S, S)) < 0.35
    m[mask, :3] = (70, 110, 50)
    T["mossy_cobblestone"] = m
    p = _noise((162, 130, 78), 0.07)
    for y in (3, 7, 11, 15):
        p[y, :, :3] = (110, 85, 50)
    for y0, x in ((0, 5), (4, 12), (8, 3), (12, 9)):
        p[y0:y0 + 3, x, :3] = (120, 90, 55)
    T["oak_planks"] = p
    T["bedrock"] = _noise((60, 60, 60), 0.5)
    T["sand"] = _noise((219, 207, 163), 0.06)
    T["gravel"] = _noise((136, 126, 126), 0.3)
    log = _noise((104, 83, 50), 0.1)
    for x in range(0, S, 3):
        log[:, x, :3] = (80, 62, 38)
    T["oak_log"] = log
    lt = _noise((170, 135, 85), 0.06)
    yy, xx = np.mgrid[0:S, 0:S]
    r = np.sqrt((yy - 7.5) ** 2 + (xx - 7.5) ** 2)
    lt[(r.astype(int) % 3 == 0), :3] = (140, 105, 60)
    lt[r > 7, :3] = (104, 83, 50)
    T["oak_log_top"] = lt
    b = _noise((220, 220, 210), 0.05)
    for _ in range(10):
        y, x = _rng.integers(0, S, 2)
        b[y, max(0, x - 2):x + 1, :3] = (40, 40, 40)
    T["birch_log"] = b
    bt = lt.copy()
    bt[r > 7, :3] = (220, 220, 210)
    T["birch_log_top"] = bt
    leaves = _noise((60, 130, 40), 0.3)
    leaves[_rng.random((S, S)) < 0.22, 3] = 0
    T["oak_leaves"] = leaves
    bl = _noise((100, 150, 60), 0.3)
    bl[_rng.random((S, S)) < 0.22, 3] = 0
    T["birch_leaves"] = bl
    g = _blank()
    g[0, :, :] = g[-1, :, :] = g[:, 0, :] = g[:, -1, :] = (220, 240, 245, 255)
    _line(g, 3, 3, 6, 6, (240, 250, 255))
    T["glass"] = g
    T["water"] = _noise((45, 85, 220), 0.08)
    lava = _noise((230, 100, 20), 0.15)
    lava[_rng.random((S, S)) < 0.2, :3] = (255, 200, 60)
    T["lava"] = lava
    T["obsidian"] = _noise((22, 16, 34), 0.5)
    ob = T["obsidian"]
    ob[_rng.random((S, S)) < 0.08, :3] = (70, 40, 110)
    # plants (cut-out sprites on the cross planes)
    tg = _blank()
    for x in range(1, 15, 2):
        h = int(_rng.integers(6, 15))
        shade = (70 + int(_rng.integers(0, 40)), 150 + int(_rng.integers(0, 40)), 40)
        _line(tg, 15, x, 15 - h, x + int(_rng.integers(-2, 3)), shade)
    T["grass"] = tg
    for name, col in (("dandelion", (250, 230, 40)), ("poppy", (210, 30, 30)), ("cornflower", (70, 100, 230))):
        f = _blank()
        _line(f, 15, 8, 7, 8, (60, 140, 40))
        _px(f, 11, 7, (60, 140, 40))
        _px(f, 10, 6, (60, 140, 40))
        _rect(f, 4, 6, 8, 11, col)
        _px(f, 5, 8, (250, 250, 150) if name != "dandelion" else (240, 160, 20))
        T[name] = f
    sg = _blank()
    for x in range(2, 14, 3):
        _line(sg, 15, x, 0, x + int(_rng.integers(-2, 3)), (40, 130 + int(_rng.integers(0, 50)), 50), width=2)
    T["seagrass"] = sg
    fl = _noise((90, 60, 35), 0.15)
    for y in range(0, S, 4):
        fl[y:y + 1, :, :3] = (60, 40, 25)
    T["farmland"] = fl
    wh = _blank()
    for x in range(1, 15, 3):
        _line(wh, 15, x, 5, x, (120, 170, 40))
        _px(wh, 5, x, (200, 190, 60))
        _px(wh, 4, x, (200, 190, 60))
    T["wheat"] = wh
    pk = _noise((227, 140, 26), 0.08)
    for x in (1, 5, 10, 14):
        pk[:, x, :3] = (190, 110, 20)
    T["pumpkin_side"] = pk
    pt = _noise((227, 140, 26), 0.08)
    _rect(pt, 6, 6, 10, 10, (110, 80, 30))
    T["pumpkin_top"] = pt
    cp = pk.copy()
    for (y, x) in ((4, 3), (4, 4), (5, 3), (5, 4), (4, 11), (4, 12), (5, 11), (5, 12)):   # eyes
        cp[y, x, :3] = (40, 25, 5)
    _rect(cp, 6, 7, 8, 9, (40, 25, 5))   # nose
    _rect(cp, 10, 3, 12, 13, (40, 25, 5))   # mouth
    cp[12, 4:7, :3] = (40, 25, 5)
    cp[12, 9:12, :3] = (40, 25, 5)
    T["carved_pumpkin"] = cp
    T["snow_block"] = _noise((245, 250, 252), 0.03)
    bft = _noise((180, 30, 30), 0.05)
    T["bed_foot_top"] = bft
    bht = _noise((180, 30, 30), 0.05)
    _rect(bht, 2, 2, 8, 14, (245, 245, 245))
    T["bed_head_top"] = bht
    bs = _noise((180, 30, 30), 0.05)
    _rect(bs, 9, 0, 16, 16, (162, 130, 78))
    T["bed_side"] = bs
    dl = _noise((160, 125, 75), 0.05)
    dl[:, 0, :3] = dl[:, 15, :3] = dl[15, :, :3] = (100, 75, 45)
    _rect(dl, 3, 3, 13, 13, (130, 100, 60))
    _px(dl, 1, 12, (60, 60, 60))
    _px(dl, 1, 13, (60, 60, 60))
    T["door_lower"] = dl
    du = dl.copy()
    _rect(du, 3, 3, 9, 7, (170, 200, 220))
    _rect(du, 3, 9, 9, 13, (170, 200, 220))
    T["door_upper"] = du
    ch = _noise((160, 110, 40), 0.08)
    ch[0, :, :3] = ch[15, :, :3] = ch[:, 0, :3] = ch[:, 15, :3] = (80, 55, 20)
    T["chest_side"] = ch
    T["chest_top"] = ch.copy()
    cf = ch.copy()
    cf[5, :, :3] = (80, 55, 20)
    _rect(cf, 4, 7, 8, 9, (200, 200, 200))
    T["chest_front"] = cf
    fire = _blank()
    for x in range(0, S):
        h = int(8 + 6 * np.sin(x * 1.3) ** 2 + _rng.integers(0, 3))
        for y in range(S - h, S):
            f = (y - (S - h)) / max(1, h)
            fire[y, x] = (255, int(240 - 160 * f), int(60 - 50 * f), 255)
    T["fire"] = fire
    for name, col in (("coal_ore", (30, 30, 30)), ("iron_ore", (215, 175, 145))):
        o = T["stone"].copy()
        for _ in range(5):
            y, x = _rng.integers(1, 14, 2)
            _rect(o, y, x, y + 2, x + 2, col)
        T[name] = o
    ct = _noise((162, 130, 78), 0.07)
    ct[0, :, :3] = ct[15, :, :3] = ct[:, 0, :3] = ct[:, 15, :3] = (100, 75, 45)
    ct[7, :, :3] = ct[:, 7, :3] = (100, 75, 45)
    T["crafting_table_top"] = ct
    cs = p.copy()
    _rect(cs, 2, 3, 7, 6, (90, 90, 90))
    _rect(cs, 2, 9, 7, 12, (140, 100, 50))
    T["crafting_table_side"] = cs
    T["white_wool"] = _noise((235, 235, 235), 0.06)
    T["blue_wool"] = _noise((55, 60, 170), 0.08)
    sap = _blank()
    _line(sap, 15, 8, 6, 8, (100, 75, 40))
    _rect(sap, 2, 4, 9, 12, (60, 140, 40))
    T["oak_sapling"] = sap
    _work_block_textures(T)
    return T


def _work_block_textures(T: dict) -> None:
    """Furnace, enchanting table and stonecutter faces."""
    fs = T["cobblestone"].copy()
    T["furnace_side"] = fs
    T["furnace_top"] = T["stone"].copy()
    ff = fs.copy()
    _rect(ff, 8, 4, 13, 12, (25, 22, 20))          # the fire opening
    _rect(ff, 3, 4, 5, 12, (70, 70, 70))
    T["furnace_front"] = ff
    et = _noise((150, 30, 40), 0.10)
    _rect(et, 0, 0, 3, 16, (40, 220, 200))          # the diamond rim
    _rect(et, 5, 3, 11, 13, (60, 20, 25))
    _rect(et, 6, 4, 10, 8, (230, 225, 210))         # the open book
    _rect(et, 6, 8, 10, 12, (210, 205, 190))
    T["enchanting_table_top"] = et
    es = T["obsidian"].copy()
    _rect(es, 0, 0, 4, 16, (150, 30, 40))
    _px(es, 1, 3, (40, 220, 200))
    _px(es, 1, 11, (40, 220, 200))
    T["enchanting_table_side"] = es
    st = T["stone"].copy()
    _rect(st, 7, 0, 9, 16, (200, 200, 205))         # the saw blade
    T["stonecutter_top"] = st
    ss = _noise((120, 90, 55), 0.08)
    _rect(ss, 0, 0, 7, 16, (125, 125, 125))
    _rect(ss, 2, 6, 6, 10, (200, 200, 205))
    T["stonecutter_side"] = ss
    T["stonecutter_bottom"] = _noise((120, 90, 55), 0.08)


def _entity_textures() -> dict[str, np.ndarray]:
    T = {}
    T["e:wool"] = _noise((235, 235, 235), 0.07)        # tinted per sheep colour
    T["e:sheep_skin"] = _noise((215, 190, 170), 0.05)
    sf = _noise((215, 190, 170), 0.05)
    _rect(sf, 5, 2, 7, 5, (20, 20, 20))
    _rect(sf, 5, 11, 7, 14, (20, 20, 20))
    _rect(sf, 10, 6, 12, 10, (230, 160, 160))
    T["e:sheep_face"] = sf
    cow = _noise((70, 50, 35), 0.08)
    for _ in range(4):
        y, x = _rng.integers(0, 12, 2)
        _rect(cow, y, x, y + 5, x + 6, (235, 235, 235))
    T["e:cow"] = cow
    cf = _noise((70, 50, 35), 0.08)
    _rect(cf, 4, 2, 6, 5, (10, 10, 10))
    _rect(cf, 4, 11, 6, 14, (10, 10, 10))
    _rect(cf, 9, 4, 14, 12, (220, 200, 190))
    _px(cf, 11, 6, (40, 30, 30))
    _px(cf, 11, 9, (40, 30, 30))
    T["e:cow_face"] = cf
    T["e:zombie_skin"] = _noise((80, 140, 70), 0.08)
    zf = _noise((80, 140, 70), 0.08)
    _rect(zf, 6, 3, 8, 6, (20, 20, 20))
    _rect(zf, 6, 10, 8, 13, (20, 20, 20))
    _rect(zf, 11, 5, 12, 11, (40, 60, 40))
    T["e:zombie_face"] = zf
    T["e:zombie_shirt"] = _noise((40, 160, 170), 0.08)
    T["e:zombie_pants"] = _noise((60, 60, 150), 0.08)
    T["e:spider"] = _noise((50, 42, 38), 0.2)
    spf = _noise((40, 34, 30), 0.2)
    for (y, x) in ((5, 3), (5, 12), (7, 5), (7, 10), (4, 6), (4, 9)):
        _rect(spf, y, x, y + 2, x + 2, (220, 20, 20))
    T["e:spider_face"] = spf
    T["e:spider_leg"] = _noise((30, 25, 22), 0.2)
    T["e:snow"] = _noise((245, 250, 252), 0.03)
    T["e:stick"] = _noise((110, 80, 45), 0.1)
    T["e:boat"] = _noise((150, 115, 65), 0.08)
    T["e:arrow"] = _noise((150, 150, 150), 0.1)
    T["e:trident"] = _noise((70, 160, 140), 0.1)
    T["e:lead"] = _noise((160, 120, 80), 0.1)
    return T


def _tool_icon(kind: str, col: tuple) -> np.ndarray:
    t = _blank()
    stick = (120, 85, 45)
    dark = tuple(int(c * 0.6) for c in col)
    if kind == "sword":
        _line(t, 15, 0, 11, 4, stick, 2)
        _line(t, 12, 1, 9, 5, dark, 1)   # guard
        _line(t, 10, 5, 1, 14, col, 2)
        _line(t, 10, 6, 2, 14, dark, 1)
    else:
        _line(t, 15, 1, 3, 13, stick, 2)
        if kind == "pickaxe":
            _line(t, 1, 3, 3, 12, col, 2)
            _line(t, 3, 12, 12, 14, col, 2)
        elif kind == "axe":
            _rect(t, 1, 8, 7, 14, col)
            _rect(t, 2, 9, 6, 10, dark)
        elif kind == "shovel":
            _rect(t, 1, 11, 5, 15, col)
            _line(t, 2, 12, 4, 14, dark)
        elif kind == "hoe":
            _line(t, 2, 8, 2, 14, col, 2)
            _line(t, 3, 8, 5, 8, col, 2)
    return t


def _item_icon(item: Item) -> np.ndarray | None:
    name, col = item.name, item.color
    if item.tool in ("pickaxe", "axe", "shovel", "hoe", "sword"):
        return _tool_icon(item.tool, col)
    t = _blank()
    if item.armor_slot:
        if item.armor_slot == "head":
            _rect(t, 3, 2, 9, 14, col)
            _rect(t, 6, 5, 9, 11, (0, 0, 0), 0)
        elif item.armor_slot == "chest":
            _rect(t, 2, 2, 14, 14, col)
            _rect(t, 2, 6, 5, 10, (0, 0, 0), 0)
        elif item.armor_slot == "legs":
            _rect(t, 2, 3, 14, 13, col)
            _rect(t, 6, 7, 14, 9, (0, 0, 0), 0)
        else:
            _rect(t, 8, 2, 14, 6, col)
            _rect(t, 8, 10, 14, 14, col)
        return t
    if name.endswith("_dye"):
        _rect(t, 5, 4, 13, 12, col)
        _rect(t, 3, 6, 5, 10, col)
        _px(t, 6, 6, (255, 255, 255))
        return t
    if name.endswith("_wool"):
        return None
    if name == "shears":
        _line(t, 2, 2, 9, 9, (220, 220, 220), 2)
        _line(t, 2, 9, 9, 2, (200, 200, 200), 2)
        _rect(t, 10, 9, 14, 13, (200, 40, 40))
        _rect(t, 10, 2, 14, 6, (200, 40, 40))
    elif name == "bow":
        for i in range(13):
            a = i / 12 * np.pi
            _px(t, int(2 + 11 * i / 12), int(3 + 6 * np.sin(a)), (140, 90, 40))
            _px(t, int(2 + 11 * i / 12), int(4 + 6 * np.sin(a)), (110, 70, 30))
        _line(t, 2, 3, 13, 3, (230, 230, 230))
    elif name == "arrow":
        _line(t, 14, 1, 3, 12, (130, 95, 50))
        _rect(t, 1, 11, 4, 14, (180, 180, 180))
        _rect(t, 12, 1, 15, 4, (240, 240, 240))
    elif name == "flint_and_steel":
        _line(t, 4, 3, 4, 10, (200, 200, 200), 2)
        _line(t, 4, 10, 10, 10, (200, 200, 200), 2)
        _rect(t, 9, 3, 14, 8, (60, 60, 60))
    elif name == "lead":
        for i in range(24):
            a = i / 24 * 2 * np.pi
            _px(t, int(8 + 5 * np.sin(a)), int(8 + 5 * np.cos(a)), (170, 130, 80))
        _line(t, 13, 8, 15, 14, (170, 130, 80))
    elif name == "trident":
        _line(t, 15, 0, 5, 10, (70, 160, 140), 2)
        _line(t, 5, 10, 1, 14, (90, 200, 180))
        _line(t, 7, 8, 1, 9, (90, 200, 180))
        _line(t, 3, 12, 6, 15, (90, 200, 180))
    elif name == "shield":
        _rect(t, 1, 3, 12, 13, (150, 110, 60))
        _rect(t, 12, 5, 15, 11, (150, 110, 60))
        t[1, 3:13, :3] = t[1:12, 3, :3] = t[1:12, 12, :3] = (170, 170, 170)
        _line(t, 1, 8, 14, 8, (170, 170, 170))
    elif name in ("wheat_seeds", "pumpkin_seeds"):
        for (y, x) in ((5, 5), (8, 9), (10, 4), (4, 10), (11, 11), (7, 6)):
            _rect(t, y, x, y + 2, x + 2, col)
    elif name == "wheat":
        for x in (4, 7, 10):
            _line(t, 15, 8, 2, x, (200, 180, 70))
    elif name == "white_bed":
        _rect(t, 6, 1, 12, 15, (180, 30, 30))
        _rect(t, 5, 1, 9, 5, (245, 245, 245))
        _rect(t, 12, 1, 15, 3, (162, 130, 78))
        _rect(t, 12, 13, 15, 15, (162, 130, 78))
    elif name in ("bucket", "water_bucket", "lava_bucket"):
        _rect(t, 4, 3, 14, 13, (190, 190, 190))
        _rect(t, 5, 2, 6, 14, (150, 150, 150))
        if name != "bucket":
            _rect(t, 5, 4, 8, 12, col)
    elif name == "oak_boat":
        _rect(t, 7, 1, 12, 15, (150, 110, 60))
        _rect(t, 7, 3, 10, 13, (110, 80, 40))
        _line(t, 3, 12, 11, 6, (120, 85, 45))
    elif name in ("snowball",):
        _rect(t, 4, 4, 12, 12, col)
        _rect(t, 3, 6, 13, 10, col)
        _rect(t, 6, 3, 10, 13, col)
    elif name == "stick":
        _line(t, 14, 2, 2, 14, (120, 85, 45), 2)
    elif name in ("apple", "mutton", "beef", "cooked_mutton", "cooked_beef", "rotten_flesh", "spider_eye"):
        _rect(t, 5, 3, 14, 13, col)
        _rect(t, 4, 5, 15, 11, col)
        if name == "apple":
            _line(t, 1, 8, 4, 8, (90, 60, 30))
        else:
            _rect(t, 6, 5, 9, 8, (240, 220, 220))
    elif name in ("coal", "diamond", "iron_ingot", "lapis_lazuli", "string"):
        if name == "iron_ingot":
            _rect(t, 6, 2, 11, 14, col)
            _rect(t, 6, 2, 7, 14, (250, 250, 250))
        elif name == "string":
            _line(t, 2, 2, 14, 13, col)
        else:
            _rect(t, 4, 4, 12, 12, col)
            _rect(t, 3, 6, 13, 10, col)
            _px(t, 5, 6, (255, 255, 255))
    elif name == "ladder":
        _line(t, 1, 4, 15, 4, (150, 110, 60), 2)
        _line(t, 1, 11, 15, 11, (150, 110, 60), 2)
        for y in (3, 7, 11):
            _rect(t, y, 4, y + 2, 12, (170, 125, 70))
    elif name.startswith(("stone", "cobblestone", "chiseled")):
        _stone_shape_icon(t, name, col)
    elif name == "oak_door":
        _rect(t, 1, 4, 15, 12, (160, 125, 75))
        _rect(t, 3, 6, 7, 10, (170, 200, 220))
    else:
        _rect(t, 3, 3, 13, 13, col)
        _rect(t, 3, 3, 4, 13, tuple(min(255, c + 40) for c in col))
    return t


def _stone_shape_icon(t: np.ndarray, name: str, col: tuple) -> None:
    """Slabs (the lower half), stairs (a step), walls (a post and a low wall), bricks (a brick pattern)."""
    dark = tuple(max(0, c - 45) for c in col)
    if name.endswith("_slab"):
        _rect(t, 8, 1, 15, 15, col)
    elif name.endswith("_stairs"):
        _rect(t, 8, 1, 15, 15, col)
        _rect(t, 1, 8, 8, 15, col)
    elif name.endswith("_wall"):
        _rect(t, 1, 5, 15, 11, col)
        _rect(t, 5, 1, 15, 15, col)
    else:
        _rect(t, 1, 1, 15, 15, col)
    if "brick" in name:
        for y in (4, 8, 12):
            t[y, 1:15, :3] = dark
        for y0, xs in ((1, (8,)), (4, (4, 12)), (8, (8,)), (12, (4, 12))):
            for x in xs:
                t[y0:y0 + 3, x, :3] = dark
        if name.startswith("chiseled"):
            _rect(t, 5, 5, 11, 11, dark)
            _rect(t, 6, 6, 10, 10, col)
    t[t[..., 3] > 0, :3] = np.maximum(t[t[..., 3] > 0, :3], 0)


def _cube_icon(top: np.ndarray, side: np.ndarray) -> np.ndarray:
    """A tiny isometric cube for block items in the hotbar (the way Minecraft shows them)."""
    t = _blank()
    for y in range(S):
        for x in range(S):
            # top rhombus
            u, v = (x - 8) / 8.0, (y - 4) / 4.0
            if abs(u) + abs(v) <= 1.0 and y < 8:
                tu = int(np.clip((u + v + 1) / 2 * 15, 0, 15))
                tv = int(np.clip((v - u + 1) / 2 * 15, 0, 15))
                if top[tv, tu, 3]:
                    t[y, x, :3] = top[tv, tu, :3]
                    t[y, x, 3] = 255
            # two side faces
            elif 4 <= y - abs(x - 8) * 0.5 + 0 and y <= 15 - abs(x - 8) * 0.5 + 4 and y >= 4:
                if 4 <= y and y - (abs(x - 8) * -0.5 + 8) >= 0 and y <= 12 + (8 - abs(x - 8)) * 0.5:
                    tv = int(np.clip((y - (8 - abs(x - 8) * 0.5)) / 8 * 15, 0, 15))
                    tu = min(15, abs(x - 8) * 2)
                    f = 0.8 if x < 8 else 0.6
                    if side[tv, tu, 3]:
                        t[y, x, :3] = (side[tv, tu, :3] * f).astype(np.uint8)
                        t[y, x, 3] = 255
    return t


WORK_BLOCKS = ("crafting_table", "furnace", "enchanting_table", "stonecutter", "chest")   # icons drawn as little cubes


def _build() -> tuple[np.ndarray, dict[str, int]]:
    tex = _block_textures()
    tex.update(_entity_textures())
    names = list(tex)
    # every block face texture must exist
    for b in BLOCK_LIST:
        for n in face_texture_names(b):
            if n not in tex and b.name != "air":
                tex[n] = _noise((255, 0, 255), 0.0)   # loud magenta: a missing texture is visible
                names.append(n)
    # item icons
    for it in ITEM_LIST:
        icon = None
        if it.places is not None and (it.places in tex or it.places in WORK_BLOCKS) and it.name not in ("wheat_seeds", "white_bed", "water_bucket",
                                                                             "lava_bucket", "oak_door", "birch_sapling"):
            bl = [b for b in BLOCK_LIST if b.name == it.places][0]
            faces = face_texture_names(bl)
            if bl.shape == 2:
                icon = tex[faces[0]].copy()
            else:
                icon = _cube_icon(tex[faces[3]], tex[faces[6]])
        if icon is None:
            icon = _item_icon(it)
        if icon is None and it.name.endswith("_wool"):
            col = DYE_COLORS.get(it.name[:-5], (235, 235, 235))
            w = _noise(col, 0.06)
            icon = _cube_icon(w, w)
        tex["icon:" + it.name] = icon
    names = list(tex)
    atlas = np.stack([tex[n] for n in names]).astype(np.uint8)
    return atlas, {n: i for i, n in enumerate(names)}


ATLAS, TEX = _build()


def face_table() -> np.ndarray:
    """(n_blocks, 7) texture index per face (-x, +x, -y, +y, -z, +z, front)."""
    out = np.zeros((len(BLOCK_LIST), 7), np.int32)
    for i, b in enumerate(BLOCK_LIST):
        if b.name == "air":
            continue
        out[i] = [TEX[n] for n in face_texture_names(b)]
    return out


FACE_TEX = face_table()


def icon(item: str) -> np.ndarray:
    """The 16x16 RGBA icon of an item name."""
    return ATLAS[TEX["icon:" + item]]
