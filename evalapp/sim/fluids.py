"""The world's own ticking: liquids flowing and meeting (lava and water make obsidian or cobblestone) and
fire spreading and burning out. The state lives on the env: ``env.liquid_queue`` ((x, y, z) -> the tick it
next flows, in insertion order, so a tick is deterministic) and ``env.fire`` ((x, y, z) -> age in ticks)."""
from __future__ import annotations

import math
from typing import TYPE_CHECKING

from .blocks import AIR, BLOCKS, FACE_NORMALS, FLAMMABLE, LAVA, REPLACEABLE, WATER

if TYPE_CHECKING:
    from .env import SimEnv

B = BLOCKS

MAX_SPREAD = {WATER: 7, LAVA: 3}
FLOW_DELAY = {WATER: 5, LAVA: 30}


def place_liquid(env: SimEnv, x: int, y: int, z: int, liquid: str) -> None:
    bid = B[liquid]
    env.world.set(x, y, z, bid, meta=0)
    if meet(env, x, y, z):
        return
    env.liquid_queue[(x, y, z)] = env.world.time + FLOW_DELAY[bid]
    schedule_neighbours(env, x, y, z)


def meet(env: SimEnv, x: int, y: int, z: int) -> bool:
    """Lava touching water: a lava source becomes obsidian, flowing lava cobblestone (Minecraft's rule)."""
    w = env.world
    b = w.get(x, y, z)
    if b not in (WATER, LAVA):
        return False
    other = LAVA if b == WATER else WATER
    for n in FACE_NORMALS:
        nx, ny, nz = x + n[0], y + n[1], z + n[2]
        if w.get(nx, ny, nz) == other:
            lx, ly, lz = (x, y, z) if b == LAVA else (nx, ny, nz)
            src = w.get_meta(lx, ly, lz) == 0
            new = "obsidian" if src else "cobblestone"
            w.set(lx, ly, lz, new)
            env.liquid_queue.pop((lx, ly, lz), None)
            env.emit(f"form_block:{new}")
            return True
    return False


def schedule_neighbours(env: SimEnv, x: int, y: int, z: int) -> None:
    w = env.world
    for n in ((0, 0, 0),) + FACE_NORMALS:
        c = (x + n[0], y + n[1], z + n[2])
        b = w.get(*c)
        if b in (WATER, LAVA) and c not in env.liquid_queue:
            env.liquid_queue[c] = w.time + FLOW_DELAY[b]


def _flow(env: SimEnv, x: int, y: int, z: int) -> None:
    w = env.world
    b = w.get(x, y, z)
    if b not in (WATER, LAVA):
        return
    if meet(env, x, y, z):
        return
    level = w.get_meta(x, y, z) & 7
    falling = w.get_meta(x, y, z) & 8
    below = w.get(x, y - 1, z)
    if y > 0 and (below == AIR or (REPLACEABLE[below] and below not in (WATER, LAVA)) or
                  (below in (WATER, LAVA) and below != b)):
        if below in (WATER, LAVA):
            meet(env, x, y - 1, z) or meet(env, x, y, z)
            return
        w.set(x, y - 1, z, b, meta=8 | level)
        if not meet(env, x, y - 1, z):
            env.liquid_queue[(x, y - 1, z)] = w.time + FLOW_DELAY[b]
        return
    nl = (0 if falling else level) + 1
    if nl > MAX_SPREAD[b]:
        return
    for n in ((1, 0, 0), (-1, 0, 0), (0, 0, 1), (0, 0, -1)):
        c = (x + n[0], y, z + n[2])
        nb = w.get(*c)
        if nb == AIR or (REPLACEABLE[nb] and nb not in (WATER, LAVA)):
            w.set(*c, b, meta=nl)
            if not meet(env, *c):
                env.liquid_queue[c] = w.time + FLOW_DELAY[b]
        elif nb in (WATER, LAVA) and nb != b:
            meet(env, *c)


def world_tick(env: SimEnv) -> None:
    w = env.world
    # liquids due now (ordered by insertion: deterministic)
    if env.liquid_queue:
        due = [c for c, t in env.liquid_queue.items() if t <= w.time]
        for c in due:
            env.liquid_queue.pop(c, None)
            _flow(env, *c)
    if env.fire:
        _fire_tick(env)
    w.changes.clear()


_FIRE_NEIGH = [(dx, dy, dz) for dx in (-1, 0, 1) for dy in (-1, 0, 1, 2) for dz in (-1, 0, 1) if (dx, dy, dz) != (0, 0, 0)]


def _fire_tick(env: SimEnv) -> None:
    w, rng = env.world, env.rng
    FIRE = B["fire"]
    for c in list(env.fire):
        age = env.fire[c] + 1
        env.fire[c] = age
        x, y, z = c
        if w.get(x, y, z) != FIRE:
            env.fire.pop(c, None)
            continue
        fuel = [n for n in FACE_NORMALS if FLAMMABLE[w.get(x + n[0], y + n[1], z + n[2])]]
        exposed = y >= w.heightmap[w.wrap(x, z)]
        if (w.raining and exposed and rng.random() < 0.05) or (not fuel and age > 30 and rng.random() < 0.1) \
                or age > 300:
            w.set(x, y, z, AIR)
            env.fire.pop(c, None)
            continue
        if age % 5 != 0:
            continue
        # burn neighbouring flammable blocks (most become fire themselves)
        for n in fuel:
            if rng.random() < 0.2:
                bx, by, bz = x + n[0], y + n[1], z + n[2]
                name = w.name(bx, by, bz)
                if rng.random() < 0.8:
                    w.set(bx, by, bz, FIRE)
                    env.fire[(bx, by, bz)] = 0
                else:
                    w.set(bx, by, bz, AIR)
                env.emit(f"burn_block:{name}")
        # spread to nearby air that touches fuel
        if len(env.fire) < 300:
            for dx, dy, dz in _FIRE_NEIGH:
                nx, ny, nz = x + dx, y + dy, z + dz
                if w.get(nx, ny, nz) in (AIR, B["grass"]) and (nx, ny, nz) not in env.fire:
                    if rng.random() < 0.08 and any(FLAMMABLE[w.get(nx + n[0], ny + n[1], nz + n[2])] for n in FACE_NORMALS):
                        w.set(nx, ny, nz, FIRE)
                        env.fire[(nx, ny, nz)] = 0
                        env.emit("fire_spread")
    # standing in fire hurts
    p = env.player
    px, py, pz = (int(math.floor(v)) for v in p.pos)
    if w.get(px, py, pz) == FIRE or w.get(px, py + 1, pz) == FIRE:
        env.player_hurt(1.0, "fire")
