"""Experts for the collect tasks: collect_dirt and collect_wood (the engine's two worked examples),
collect_grass, collect_seagrass and collect_wool."""
from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np

from ..actions import noop
from ..entities import ItemEntity
from ..world import SEA_LEVEL
from .base import Expert, aimed_at, look_at, register_expert, walk_to

if TYPE_CHECKING:
    from ..env import SimEnv


def nearest_item(env: SimEnv, names_suffix: tuple[str, ...] = ("",), radius: float = 8.0) -> ItemEntity | None:
    best, bd = None, radius
    for e in env.entities:
        if isinstance(e, ItemEntity) and any(e.stack.item.endswith(s) for s in names_suffix):
            d = float(np.linalg.norm(e.pos - env.player.pos))
            if d < bd:
                best, bd = e, d
    return best


def find_blocks(env: SimEnv, names: tuple[str, ...], radius: int = 12,
                dy: tuple[int, int] = (-2, 4)) -> list[tuple[int, int, int]]:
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


def mine_cell(env: SimEnv, cell: tuple[int, int, int], reach: float = 4.0, aim: np.ndarray | None = None) -> dict:
    """Walk near ``cell``, aim at it (at ``aim``, default its centre), hold attack. Returns an action."""
    p = env.player
    centre = np.array(cell, np.float64) + 0.5 if aim is None else np.asarray(aim, np.float64)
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

    def act(self, obs: dict[str, Any], env: SimEnv) -> dict:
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

    def act(self, obs: dict[str, Any], env: SimEnv) -> dict:
        item = nearest_item(env, ("dirt",), 5.0)
        if item is not None and item.pickup_delay <= 0:
            # to the centre of the item's cell: a drop that fell into the hole it came from is picked up only
            # from inside the hole (the player is 0.6 wide and drops in from there), not from its rim
            goal = np.array([math.floor(item.pos[0]) + 0.5, item.pos[1], math.floor(item.pos[2]) + 0.5])
            a = walk_to(env, goal, stop=0.15)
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


# ---------------------------------------------------------------------------------------------------
# collect_grass, collect_seagrass, collect_wool
PLANTS = ("grass", "dandelion", "poppy", "cornflower")


def click(expert: Expert, a: dict, key: str = "use") -> dict:
    """Press ``key`` on this step only if it was up on the last one (a fresh click, as a player does)."""
    last = expert.mem.get(f"last_{key}", -9)
    if expert.t - last > 1:
        a[key] = 1
        expert.mem[f"last_{key}"] = expert.t
    return a


@register_expert("collect_grass")
class CollectGrassExpert(Expert):
    """Walk through the meadow, look at the nearest weed and knock it down, one after another."""

    def act(self, obs: dict[str, Any], env: SimEnv) -> dict:
        tgt = self.mem.get("target")
        if tgt is None or env.world.name(*tgt) != "grass":
            p = env.player
            cells = [c for c in find_blocks(env, ("grass",), radius=10, dy=(-1, 1))
                     if math.hypot(c[0] + 0.5 - p.pos[0], c[2] + 0.5 - p.pos[2]) > 0.8]
            if not cells:
                a = noop()
                a["forward"] = 1
                a["camera"] = np.array([np.clip(20 - p.pitch, -10, 10), 4.0])
                return a
            tgt = self.mem["target"] = cells[0]
        return mine_cell(env, tgt, reach=3.5, aim=np.array(tgt, np.float64) + (0.5, 0.35, 0.5))


@register_expert("collect_seagrass")
class CollectSeagrassExpert(Expert):
    """Walk into the sea, swim out, dive down to the nearest seagrass and break it; come up for air."""

    def act(self, obs: dict[str, Any], env: SimEnv) -> dict:
        p = env.player
        a = noop()
        if not p.body.in_water and not self.mem.get("swimming"):
            # walk straight into the sea (the spawn faces it)
            a["forward"] = 1
            a["camera"] = np.array([np.clip(15 - p.pitch, -10, 10), 0.0])
            if p.body.hit_wall:
                a["jump"] = 1
            return a
        self.mem["swimming"] = True
        if p.air < 90 or self.mem.get("surfacing"):
            self.mem["surfacing"] = p.air < 280
            a["jump"] = 1
            a["camera"] = np.array([np.clip(-20 - p.pitch, -10, 10), 0.0])
            a["forward"] = 1
            return a
        tgt = self.mem.get("target")
        if tgt is None or env.world.name(*tgt) != "seagrass":
            cells = find_blocks(env, ("seagrass",), radius=14, dy=(-14, 0))
            cells = [c for c in cells if c[2] > p.pos[2] - 1]          # out to sea, not back to the beach
            deep = [c for c in cells if c[1] <= SEA_LEVEL - 3]           # a real dive, not the shallows
            cells = deep or cells
            if not cells:
                a["forward"] = 1
                a["jump"] = 1
                return a
            tgt = self.mem["target"] = cells[0]
        centre = np.array(tgt, np.float64) + (0.5, 0.4, 0.5)
        a["camera"] = look_at(env, centre)
        horiz = math.hypot(centre[0] - p.pos[0], centre[2] - p.pos[2])
        dist = float(np.linalg.norm(centre - p.eye))
        want_yaw = math.degrees(math.atan2(-(centre[0] - p.pos[0]), centre[2] - p.pos[2]))
        yaw_ok = horiz <= 0.3 or abs(((want_yaw - p.yaw + 180) % 360) - 180) < 30
        if horiz > 1.5 and yaw_ok:
            a["forward"] = 1
        if p.eye[1] > centre[1] + 1.2:
            a["sneak"] = 1                       # dive
        elif p.eye[1] < centre[1] + 0.3:
            a["jump"] = 1
        if p.body.hit_wall and a["forward"]:
            a["jump"], a["sneak"] = 1, 0          # a step in the sea floor: swim up over it
        kind, thing, _ = env.target()
        if dist < 4.2 and kind == "block" and (tuple(thing[:3]) == tuple(tgt) or env.world.name(*thing[:3]) == "seagrass"):
            a["attack"] = 1
        return a


@register_expert("collect_wool")
class CollectWoolExpert(Expert):
    """Swap the dye into the main hand (shears go to the off hand), then for each sheep: walk up,
    right-click once to dye it blue, right-click again to shear it (the dye does nothing on a blue
    sheep, so the off-hand shears act), pick up the wool, go to the next sheep."""

    def act(self, obs: dict[str, Any], env: SimEnv) -> dict:
        from ..entities import Sheep

        p = env.player
        a = noop()
        inv = p.inventory
        if inv.mainhand is not None and inv.mainhand.item == "shears" and inv.offhand is not None \
                and inv.offhand.item.endswith("_dye"):
            if self.t > 4:
                a["swapHands"] = 1
            return a
        item = nearest_item(env, ("_wool",), 4.0)
        if item is not None and item.pickup_delay <= 0 and self.mem.get("wool_ticks", 0) < 40:
            self.mem["wool_ticks"] = self.mem.get("wool_ticks", 0) + 1
            a = walk_to(env, item.pos, stop=0.3)
            if a is not None:
                return a
            a = noop()
        sheep = [e for e in env.entities if isinstance(e, Sheep) and not e.sheared]
        if not sheep:
            return a
        tgt = self.mem.get("sheep")
        if tgt is None or tgt.sheared or not tgt.alive:
            tgt = self.mem["sheep"] = min(sheep, key=lambda e: float(np.linalg.norm(e.pos - p.pos)))
            self.mem["wool_ticks"] = 0
        body = tgt.pos + np.array([0.0, tgt.body.height * 0.6, 0.0])
        d = math.hypot(body[0] - p.pos[0], body[2] - p.pos[2])
        if d > 2.3:
            w = walk_to(env, body, stop=2.0)
            if w is not None:
                w["camera"] = look_at(env, body)
                return w
        a["camera"] = look_at(env, body)
        kind, thing, _ = env.target()
        if kind == "entity" and thing is tgt and float(np.abs(a["camera"]).max()) < 4.0:
            click(self, a, "use")
        elif kind == "block" and env.world.name(*thing[:3]) in PLANTS and aimed_at(env, body, 6.0):
            a["attack"] = 1          # a flower in the way
        elif d < 1.2:
            a["back"] = 1
        return a
