"""Experts for collect_dirt and collect_wood (the engine's two worked examples)."""
from __future__ import annotations

import math

import numpy as np

from ..actions import noop
from ..entities import ItemEntity
from .base import Expert, aimed_at, look_at, register_expert, walk_to


def nearest_item(env, names_suffix=("",), radius=8.0):
    best, bd = None, radius
    for e in env.entities:
        if isinstance(e, ItemEntity) and any(e.stack.item.endswith(s) for s in names_suffix):
            d = float(np.linalg.norm(e.pos - env.player.pos))
            if d < bd:
                best, bd = e, d
    return best


def find_blocks(env, names, radius=12, dy=(-2, 4)):
    """Cells (x, y, z) within ``radius`` whose block name is in ``names``, nearest first."""
    w, p = env.world, env.player
    x0, y0, z0 = (int(math.floor(v)) for v in p.pos)
    from ..blocks import BLOCKS
    ids = np.array([BLOCKS[n] for n in names])
    xs = np.arange(x0 - radius, x0 + radius + 1)
    zs = np.arange(z0 - radius, z0 + radius + 1)
    ys = np.arange(max(0, y0 + dy[0]), min(w.sy, y0 + dy[1] + 1))
    sub = w.blocks[np.ix_(xs & (w.sx - 1), ys, zs & (w.sz - 1))]
    ii, jj, kk = np.nonzero(np.isin(sub, ids))
    if len(ii) == 0:
        return []
    cells = np.stack([xs[ii], ys[jj], zs[kk]], 1)
    d = np.hypot(cells[:, 0] + 0.5 - p.pos[0], cells[:, 2] + 0.5 - p.pos[2]) + 0.3 * np.abs(cells[:, 1] - y0)
    order = np.argsort(d, kind="stable")
    return [tuple(int(v) for v in cells[i]) for i in order]


def mine_cell(env, cell, reach=4.0):
    """Walk near ``cell``, aim at it, hold attack. Returns an action."""
    p = env.player
    centre = np.array(cell, np.float64) + 0.5
    d = math.hypot(centre[0] - p.pos[0], centre[2] - p.pos[2])
    if d > 2.2 or np.linalg.norm(centre - p.eye) > reach:
        a = walk_to(env, centre, stop=1.8)
        if a is not None:
            return a
    a = noop()
    a["camera"] = look_at(env, centre)
    kind, thing, _ = env.target()
    if kind == "block" and tuple(thing[:3]) == tuple(cell):
        a["attack"] = 1
    elif aimed_at(env, centre, 3.0) and kind == "block":
        a["attack"] = 1            # something is in the way: dig through it
    return a


@register_expert("collect_wood")
class CollectWoodExpert(Expert):
    """Walk to the nearest tree, chop the trunk bottom-up, pick up the logs."""

    def act(self, obs, env):
        item = nearest_item(env, ("_log",), 6.0)
        if item is not None and item.pickup_delay <= 0:
            a = walk_to(env, item.pos, stop=0.15)
            if a is not None:
                return a
        tgt = self.mem.get("target")
        if tgt is None or not env.world.name(*tgt).endswith("_log"):
            cells = find_blocks(env, ("oak_log", "birch_log"), radius=16, dy=(0, 4))
            if not cells:
                a = noop()
                a["forward"] = 1
                a["camera"] = np.array([0.0, 3.0])
                return a
            tgt = self.mem["target"] = cells[0]
        return mine_cell(env, tgt)


@register_expert("collect_dirt")
class CollectDirtExpert(Expert):
    """Look down, break the grass and dirt of the surface around, pick the dirt up."""

    def act(self, obs, env):
        item = nearest_item(env, ("dirt",), 5.0)
        if item is not None and item.pickup_delay <= 0:
            a = walk_to(env, item.pos, stop=0.15)
            if a is not None:
                a["camera"][0] = np.clip(50 - env.player.pitch, -10, 10)
                return a
        tgt = self.mem.get("target")
        if tgt is None or env.world.name(*tgt) not in ("grass_block", "dirt"):
            p = env.player
            feet = int(math.floor(p.pos[1] + 1e-6))
            cells = [c for c in find_blocks(env, ("grass_block", "dirt"), radius=4, dy=(-1, -1))
                     if c[1] == feet - 1 and math.hypot(c[0] + 0.5 - p.pos[0], c[2] + 0.5 - p.pos[2]) > 0.9]
            if not cells:
                a = noop()
                a["forward"] = 1
                return a
            tgt = self.mem["target"] = cells[0]
        a = noop()
        centre = np.array(tgt, np.float64) + np.array([0.5, 1.0, 0.5])
        a["camera"] = look_at(env, centre)
        kind, thing, _ = env.target()
        if kind == "block" and tuple(thing[:3]) == tuple(tgt):
            a["attack"] = 1
        elif kind == "block" and env.world.name(*thing[:3]) in ("grass", "dandelion", "poppy", "cornflower"):
            a["attack"] = 1        # clear the plant on top first
        return a
