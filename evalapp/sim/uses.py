"""What items do on a right click: the behaviours that ``Item.use`` and ``Item.use_on_mob`` name.

``USES[key](env, hand, stack, kind, thing)`` runs an item's ``use`` with what the crosshair is on
(``kind``/``thing`` as ``SimEnv.target()`` gives them); ``MOB_USES[key](env, hand, stack, mob)`` runs
its ``use_on_mob``. Each returns True when the click did something (the hand swings, the other hand
is not tried). Register a behaviour with ``@use("key")``, ``@use_on_block("key")`` (called only when
a block is targeted, with its x, y, z and face), ``@use_on_liquid("key")`` (the same for the first block
or liquid along the view) or ``@use_on_mob("key")``.
"""
from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from .blocks import (
    AIR,
    BLOCK_LIST,
    BLOCKS,
    FACE_BOTTOM,
    FACE_NORMALS,
    FACE_TOP,
    LAVA,
    OPPOSITE_FACE,
    REPLACEABLE,
    SOLID,
    WATER,
    block_id,
)
from .entities import Boat, Mob, Sheep, SnowGolem
from .fluids import place_liquid, schedule_neighbours
from .items import ITEM_LIST, ItemStack
from .raycast import ray_block

if TYPE_CHECKING:
    from collections.abc import Callable

    from .entities import Entity
    from .env import SimEnv
    from .physics import Body
    from .player import Player

B = BLOCKS
FOOD_POINTS = 4                 # hunger points one bite of any food gives back
MAX_FOOD = 20
BUCKET_REACH = 5.0              # buckets and boats look further, and through liquids
SOIL = ("grass_block", "dirt", "farmland")
NEEDS_SOIL = ("wheat", "grass", "dandelion", "poppy", "cornflower", "oak_sapling", "seagrass")

USES: dict = {}
MOB_USES: dict = {}


def use(key: str) -> Callable:
    def deco(fn: Callable):
        USES[key] = fn
        return fn
    return deco


def use_on_block(key: str) -> Callable:
    """Register a behaviour that only works aimed at a block: ``fn(env, hand, stack, x, y, z, face)``."""
    def deco(fn: Callable):
        def on_block(env: SimEnv, hand: str, stack: ItemStack, kind: str | None, thing: object):
            return kind == "block" and fn(env, hand, stack, *thing)
        on_block.__name__ = on_block.__qualname__ = fn.__name__
        USES[key] = on_block
        return fn
    return deco


def use_on_liquid(key: str) -> Callable:
    """Register a behaviour aimed along the view at liquids too (buckets, boats: reach BUCKET_REACH), called
    with the first block or liquid cell hit: ``fn(env, hand, stack, x, y, z, face)``."""
    def deco(fn: Callable):
        def on_liquid(env: SimEnv, hand: str, stack: ItemStack, kind: str | None, thing: object):
            p = env.player
            hit = ray_block(env.world, p.eye, p.look(), BUCKET_REACH, liquids=True)
            return hit is not None and fn(env, hand, stack, *hit[:4])
        on_liquid.__name__ = on_liquid.__qualname__ = fn.__name__
        USES[key] = on_liquid
        return fn
    return deco


def use_on_mob(key: str) -> Callable:
    def deco(fn: Callable):
        MOB_USES[key] = fn
        return fn
    return deco


def done(env: SimEnv, *events: str) -> bool:
    """Emit the events of a use that happened; True (the click did something)."""
    for e in events:
        env.emit(e)
    return True


def adjacent(x: int, y: int, z: int, face: int) -> tuple[int, int, int]:
    n = FACE_NORMALS[face]
    return x + n[0], y + n[1], z + n[2]


def toward_player_face(p: Player) -> int:
    """The horizontal face of a block that faces back at the player."""
    return OPPOSITE_FACE[p.facing_face()]


# ---------------------------------------------------------------------------------- held and eaten
def _start_using(env: SimEnv, hand: str, what: str) -> bool:
    p = env.player
    p.using, p.use_hand, p.use_ticks = what, hand, 0
    return True


@use("draw_bow")
def draw_bow(env: SimEnv, hand: str, stack: ItemStack, kind: str | None, thing: object) -> bool:
    if env.player.inventory.total("arrow") <= 0:
        return False
    env.emit("use_item:bow")
    return _start_using(env, hand, "bow")


@use("raise_trident")
def raise_trident(env: SimEnv, hand: str, stack: ItemStack, kind: str | None, thing: object) -> bool:
    p = env.player
    if stack.tags.get("riptide") and not (env.world.raining or p.body.in_water):
        return False                    # a riptide trident only works in water or rain
    return _start_using(env, hand, "trident")


@use("raise_shield")
def raise_shield(env: SimEnv, hand: str, stack: ItemStack, kind: str | None, thing: object) -> bool:
    env.emit("use_item:shield")
    return _start_using(env, hand, "shield")


@use("eat")
def eat(env: SimEnv, hand: str, stack: ItemStack, kind: str | None, thing: object) -> bool:
    p = env.player
    if p.food >= MAX_FOOD:
        return False
    p.inventory.consume(hand)
    p.food = min(MAX_FOOD, p.food + FOOD_POINTS)
    return done(env, f"use_item:{stack.item}")


# ---------------------------------------------------------------------------------- buckets and boats
@use_on_liquid("fill_bucket")
def fill_bucket(env: SimEnv, hand: str, stack: ItemStack, x: int, y: int, z: int, face: int) -> bool:
    w = env.world
    liquid = w.name(x, y, z)
    if liquid not in ("water", "lava") or w.get_meta(x, y, z) != 0:
        return False                    # only a source block fills a bucket
    w.set(x, y, z, AIR)
    schedule_neighbours(env, x, y, z)
    env.player.inventory.set_hand(hand, ItemStack(f"{liquid}_bucket"))
    return done(env, f"fill_bucket:{liquid}", "use_item:bucket")


@use_on_liquid("launch_boat")
def launch_boat(env: SimEnv, hand: str, stack: ItemStack, x: int, y: int, z: int, face: int) -> bool:
    p = env.player
    if env.world.name(x, y, z) == "water":
        env.spawn(Boat(np.array([x + 0.5, y + 0.55, z + 0.5]), p.yaw))
        where = "boat"
    elif face == FACE_TOP:
        env.spawn(Boat(np.array([x + 0.5, y + 1.0, z + 0.5]), p.yaw))
        where = "boat_on_land"
    else:
        return False
    p.inventory.consume(hand)
    return done(env, "use_item:oak_boat", f"place_entity:{where}")


@use_on_block("pour")
def pour(env: SimEnv, hand: str, stack: ItemStack, x: int, y: int, z: int, face: int) -> bool:
    w = env.world
    liquid = stack.item[:-len("_bucket")]
    cx, cy, cz = (x, y, z) if REPLACEABLE[w.get(x, y, z)] else adjacent(x, y, z, face)
    if not (REPLACEABLE[w.get(cx, cy, cz)] or w.get(cx, cy, cz) in (WATER, LAVA)):
        return False
    place_liquid(env, cx, cy, cz, liquid)
    env.player.inventory.set_hand(hand, ItemStack("bucket"))
    return done(env, f"use_item:{stack.item}", f"empty_bucket:{liquid}", f"place_block:{liquid}")


# ---------------------------------------------------------------------------------- tools on blocks
@use_on_block("till")
def till(env: SimEnv, hand: str, stack: ItemStack, x: int, y: int, z: int, face: int) -> bool:
    w = env.world
    target = w.name(x, y, z)
    above = w.get(x, y + 1, z)
    if target not in ("grass_block", "dirt") or face == FACE_BOTTOM or above not in (AIR, B["grass"]):
        return False
    if above != AIR:
        w.set(x, y + 1, z, AIR)
    w.set(x, y, z, "farmland")
    return done(env, f"use_item:{stack.item}", f"till_block:{target}")


@use_on_block("sow")
def sow(env: SimEnv, hand: str, stack: ItemStack, x: int, y: int, z: int, face: int) -> bool:
    w = env.world
    if w.name(x, y, z) != "farmland" or face != FACE_TOP or w.get(x, y + 1, z) != AIR:
        return False
    w.set(x, y + 1, z, "wheat")
    env.player.inventory.consume(hand)
    return done(env, "use_item:wheat_seeds", "place_block:wheat")


@use_on_block("carve")
def carve(env: SimEnv, hand: str, stack: ItemStack, x: int, y: int, z: int, face: int) -> bool:
    w = env.world
    if w.name(x, y, z) != "pumpkin":
        return False
    f = face if face not in (FACE_BOTTOM, FACE_TOP) else toward_player_face(env.player)
    w.set(x, y, z, "carved_pumpkin", meta=f)
    n = FACE_NORMALS[f]
    env.spawn_item(ItemStack("pumpkin_seeds", 4), np.array([x + 0.5 + n[0] * 0.7, y + 0.5, z + 0.5 + n[2] * 0.7]))
    return done(env, "use_item:shears", "carve_block:pumpkin")


@use_on_block("ignite")
def ignite(env: SimEnv, hand: str, stack: ItemStack, x: int, y: int, z: int, face: int) -> bool:
    w = env.world
    ax, ay, az = adjacent(x, y, z, face)
    if w.get(ax, ay, az) not in (AIR, B["grass"]):
        return False
    w.set(ax, ay, az, "fire")
    env.fire[(ax, ay, az)] = 0
    return done(env, "use_item:flint_and_steel", "place_block:fire", f"ignite:{w.name(x, y, z)}")


# ---------------------------------------------------------------------------------- placing blocks
def _overlaps_cell(bd: Body, cx: float, cy: float, cz: float) -> bool:
    return (bd.pos[0] + bd.half_w > cx and bd.pos[0] - bd.half_w < cx + 1 and
            bd.pos[1] + bd.height > cy and bd.pos[1] < cy + 1 and
            bd.pos[2] + bd.half_w > cz and bd.pos[2] - bd.half_w < cz + 1)


@use_on_block("place")
def place(env: SimEnv, hand: str, stack: ItemStack, x: int, y: int, z: int, face: int) -> bool:
    return place_block(env, x, y, z, face, hand, stack.kind.places)


def place_block(env: SimEnv, x: int, y: int, z: int, face: int, hand: str, block: str) -> bool:
    w, p = env.world, env.player
    if REPLACEABLE[w.get(x, y, z)] and w.get(x, y, z) != AIR and w.name(x, y, z) != "water":
        cx, cy, cz = x, y, z
    else:
        cx, cy, cz = adjacent(x, y, z, face)
    if not (0 <= cy < w.sy) or not REPLACEABLE[w.get(cx, cy, cz)]:
        return False
    bid = block_id(block)
    if block in NEEDS_SOIL and w.name(cx, cy - 1, cz) not in SOIL:
        return False
    if SOLID[bid]:
        # not inside the player or a mob
        bodies = [p.body] + [e.body for e in env.entities if isinstance(e, (Mob, Boat))]
        if any(_overlaps_cell(bd, float(cx), float(cy), float(cz)) for bd in bodies):
            return False
    if block == "oak_door_lower":
        if not REPLACEABLE[w.get(cx, cy + 1, cz)]:
            return False
        w.set(cx, cy + 1, cz, "oak_door_upper")
    meta = toward_player_face(p) if BLOCK_LIST[bid].facing else 0
    w.set(cx, cy, cz, bid, meta)
    env.fire.pop((cx, cy, cz), None)
    p.inventory.consume(hand)
    placed = "oak_door" if block == "oak_door_lower" else block
    env.emit(f"use_item:{placed}")
    env.emit(f"place_block:{placed}")
    schedule_neighbours(env, cx, cy, cz)
    if block == "carved_pumpkin":
        check_snow_golem(env, cx, cy, cz)
    return True


def check_snow_golem(env: SimEnv, x: int, y: int, z: int) -> bool:
    """Minecraft's build rule: a carved pumpkin on top of two stacked snow blocks becomes a snow golem."""
    w = env.world
    if w.name(x, y - 1, z) == "snow_block" and w.name(x, y - 2, z) == "snow_block":
        for yy in (y, y - 1, y - 2):
            w.set(x, yy, z, AIR)
        g = SnowGolem(np.array([x + 0.5, float(y - 2), z + 0.5]), env.player.yaw + 180)
        env.spawn(g)
        return done(env, "summon:snow_golem", "build:snow_golem")
    return False


@use_on_block("place_bed")
def place_bed(env: SimEnv, hand: str, stack: ItemStack, x: int, y: int, z: int, face: int) -> bool:
    w, p = env.world, env.player
    if face != FACE_TOP:
        return False
    fx, fy, fz = x, y + 1, z
    f = p.facing_face()
    n = FACE_NORMALS[f]
    hx, hz = fx + n[0], fz + n[2]
    if not (REPLACEABLE[w.get(fx, fy, fz)] and REPLACEABLE[w.get(hx, fy, hz)]):
        return False
    if not SOLID[w.get(hx, fy - 1, hz)]:
        return False
    lo = np.array([min(fx, hx), fy, min(fz, hz)], np.float64)
    bd = p.body
    if (bd.pos[0] + bd.half_w > lo[0] and bd.pos[0] - bd.half_w < lo[0] + 1 + abs(n[0]) and
            bd.pos[1] < lo[1] + 0.5625 and bd.pos[1] + bd.height > lo[1] and
            bd.pos[2] + bd.half_w > lo[2] and bd.pos[2] - bd.half_w < lo[2] + 1 + abs(n[2])):
        return False
    w.set(fx, fy, fz, "white_bed_foot", meta=f)
    w.set(hx, fy, hz, "white_bed_head", meta=f)
    p.inventory.consume(hand)
    return done(env, "use_item:white_bed", "place_block:white_bed")


# ---------------------------------------------------------------------------------- on mobs
@use_on_mob("shear")
def shear(env: SimEnv, hand: str, stack: ItemStack, e: Entity) -> bool:
    if not isinstance(e, Sheep) or e.sheared:
        return False
    e.sheared = True
    for _ in range(int(env.rng.integers(1, 4))):
        env.spawn_item(ItemStack(f"{e.color}_wool"), e.pos + np.array([0, 1.0, 0]))
    return done(env, "use_item:shears", "shear_entity:sheep")


@use_on_mob("dye")
def dye(env: SimEnv, hand: str, stack: ItemStack, e: Entity) -> bool:
    color = stack.item[:-len("_dye")]
    if not isinstance(e, Sheep) or e.color == color:
        return False
    e.color = color
    e.dyed = True
    env.player.inventory.consume(hand)
    return done(env, f"use_item:{stack.item}", "dye_entity:sheep")


@use_on_mob("leash")
def leash(env: SimEnv, hand: str, stack: ItemStack, e: Entity) -> bool:
    if not isinstance(e, Mob) or e.leashed_to is not None or e.hostile:
        return False
    e.leashed_to = "player"
    env.player.inventory.consume(hand)
    return done(env, "use_item:lead", f"lead_entity:{e.kind}")


_unknown = sorted({i.use for i in ITEM_LIST if i.use is not None} - set(USES)) + \
    sorted({i.use_on_mob for i in ITEM_LIST if i.use_on_mob is not None} - set(MOB_USES))
assert not _unknown, f"items name use behaviours that do not exist: {_unknown}"
