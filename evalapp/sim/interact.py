"""Interactions: breaking and placing blocks, using items on blocks, entities and the air, and the
world's own ticking (liquids flowing and meeting, fire spreading). Each function takes the env and
emits contractor-style events through ``env.emit``."""
from __future__ import annotations

import math

import numpy as np

from .blocks import (AIR, BLOCK_LIST, BLOCKS, FACE_NORMALS, FLAMMABLE, LAVA, REPLACEABLE, SOLID, WATER,
                     block_id)
from .entities import Boat, ItemEntity, Mob, Projectile, Sheep, SnowGolem, Trident
from .items import HAND, ItemStack, get_item
from .physics import BOX_LUT, SOLID_LUT, box_free
from .raycast import ray_block

B = BLOCKS


# ====================================================================== attack: mining & hitting
def break_speed(block_name: str, stack: ItemStack | None, on_ground: bool, in_water: bool) -> float:
    """Fraction of the block broken per tick (Minecraft: speed / hardness / 30, or / 100 without the right tool)."""
    blk = BLOCK_LIST[B[block_name]]
    if blk.hardness < 0:
        return 0.0
    if blk.hardness == 0:
        return 1.0
    item = stack.kind if stack is not None else HAND
    speed = 1.0
    effective = item.tool is not None and item.tool == blk.tool
    if item.tool == "shears" and block_name.endswith("leaves"):
        effective, speed = True, 15.0
    elif item.tool == "shears" and block_name.endswith("wool"):
        effective, speed = True, 5.0
    elif item.tool == "sword" and block_name.endswith("leaves"):
        speed = 1.5
    elif effective:
        speed = item.speed
    harvest = (not blk.needs_tool) or (effective and item.tier >= blk.min_tier)
    if not on_ground:
        speed /= 5.0
    if in_water:
        speed /= 5.0
    return speed / blk.hardness / (30.0 if harvest else 100.0)


def can_harvest(block_name: str, stack: ItemStack | None) -> bool:
    blk = BLOCK_LIST[B[block_name]]
    item = stack.kind if stack is not None else HAND
    return (not blk.needs_tool) or (item.tool == blk.tool and item.tier >= blk.min_tier)


def attack(env, held: int, pressed: int) -> None:
    p = env.player
    if not held:
        p.break_target = None
        p.break_progress = 0.0
        return
    if p.swing == 0:
        p.swing = 1
    kind, thing, _ = env.target()
    if kind == "entity":
        p.break_target = None
        item = p.inventory.mainhand.kind if p.inventory.mainhand is not None else HAND
        cd = max(1, item.cooldown)
        charge = min(1.0, p.attack_ticks / cd)
        if pressed or charge >= 1.0:
            hit_entity(env, thing, item, charge)
            p.attack_ticks = 0
        return
    if kind != "block":
        p.break_target = None
        p.break_progress = 0.0
        return
    x, y, z, _face = thing
    if p.break_delay > 0:
        p.break_delay -= 1
        return
    name = env.world.name(x, y, z)
    if p.break_target != (x, y, z):
        p.break_target = (x, y, z)
        p.break_progress = 0.0
    p.break_progress += break_speed(name, p.inventory.mainhand, p.body.on_ground or p.riding is not None,
                                    p.body.eyes_in_water)
    if p.break_progress >= 1.0:
        p.last_broken = (x, y, z)
        break_block(env, x, y, z, by_player=True)
        p.break_target = None
        p.break_progress = 0.0
        p.break_delay = 5


def break_block(env, x, y, z, by_player=True, drop=True) -> None:
    w = env.world
    bid = w.get(x, y, z)
    blk = BLOCK_LIST[bid]
    name = blk.name
    stack = env.player.inventory.mainhand
    repl = WATER if blk.waterlogged else AIR
    # two-block things
    if name.startswith("oak_door"):
        other = y + 1 if "lower" in name else y - 1
        if w.name(x, other, z).startswith("oak_door"):
            w.set(x, other, z, AIR)
    if name.startswith("white_bed"):
        for dx, dz in ((1, 0), (-1, 0), (0, 1), (0, -1)):
            if w.name(x + dx, y, z + dz).startswith("white_bed") and w.get_meta(x + dx, y, z + dz) == w.get_meta(x, y, z):
                w.set(x + dx, y, z + dz, AIR)
                break
    w.set(x, y, z, repl)
    env.fire.pop((x, y, z), None)
    if by_player:
        env.emit(f"mine_block:{name}")
    if drop and by_player and not blk.drops_nothing and can_harvest(name, stack):
        if name in ("grass", "oak_leaves", "birch_leaves") and stack is not None and stack.item == "shears":
            drops = ((name, 1, 1.0),)
        else:
            drops = blk.drops or ((name, 1, 1.0),)
        for item, n, prob in drops:
            if prob >= 1.0 or env.rng.random() < prob:
                env.spawn_item(ItemStack(item, n), np.array([x + 0.5, y + 0.3, z + 0.5]))
    schedule_neighbours(env, x, y, z)


def hit_entity(env, e, item, charge: float) -> None:
    p = env.player
    if isinstance(e, Boat):
        e.alive = False
        if p.riding is e:
            p.riding = None
        env.spawn_item(ItemStack("oak_boat"), e.pos + np.array([0, 0.5, 0]))
        env.emit("break_entity:boat")
        return
    if not isinstance(e, Mob):
        return
    dmg = item.damage * (0.2 + 0.8 * charge * charge)
    if p.body.vel[1] < -0.1 and not p.body.on_ground and charge > 0.9:
        dmg *= 1.5                                          # critical hit while falling
        env.emit("critical_hit")
    look = p.look()
    n = max(1e-6, math.hypot(look[0], look[2]))
    if e.hurt(env, dmg, "player", knock=(look[0] / n * (0.5 + 0.5 * charge), look[2] / n * (0.5 + 0.5 * charge))):
        env.emit(f"hurt_entity:{e.kind}")
        if not e.alive:
            env.emit(f"kill_entity:{e.kind}")


# ====================================================================== use (right click)
def use(env, held: int, pressed: int) -> None:
    p = env.player
    if p.using is not None:
        if held:
            p.use_ticks += 1
            return
        release_use(env)
        return
    if not held:
        p.use_repeat = 0
        return
    if not pressed:
        p.use_repeat += 1
        if p.use_repeat % 4 != 0:           # Minecraft repeats a held right-click every 4 ticks
            return
    kind, thing, _ = env.target()
    if kind == "block" and not p.sneaking and use_block_itself(env, thing):
        return
    for hand in ("mainhand", "offhand"):
        if use_hand(env, hand, kind, thing):
            p.swing = p.swing or 1
            return


def use_block_itself(env, thing) -> bool:
    """Doors, beds, chests react to a right click whatever is in the hand."""
    x, y, z, _f = thing
    w = env.world
    name = w.name(x, y, z)
    if name.startswith("oak_door"):
        lower_y = y if "lower" in name else y - 1
        opened = name.endswith("_open")
        lo, up = ("oak_door_lower", "oak_door_upper") if opened else ("oak_door_lower_open", "oak_door_upper_open")
        w.set(x, lower_y, z, lo)
        w.set(x, lower_y + 1, z, up)
        env.emit("close_door" if opened else "open_door")
        return True
    if name.startswith("white_bed"):
        sleep_in_bed(env, x, y, z)
        return True
    if name == "chest":
        env.player.screen = "chest"
        env.player.open_container = (x, y, z)
        env.emit("open_container:chest")
        return True
    return False


def sleep_in_bed(env, x, y, z) -> None:
    p, w = env.player, env.world
    if not w.is_night():
        env.emit("sleep_fail:not_night")
        return
    if any(isinstance(e, Mob) and e.hostile and np.linalg.norm(e.pos - p.pos) < 8 for e in env.entities):
        env.emit("sleep_fail:monsters_nearby")
        return
    p.sleeping = True
    p.sleep_ticks = 0
    p.body.pos[:] = (x + 0.5, y + 0.5625, z + 0.5)
    p.body.vel[:] = 0
    p.pitch = -30.0
    env.emit("sleep")


def _adjacent(x, y, z, face):
    n = FACE_NORMALS[face]
    return x + n[0], y + n[1], z + n[2]


def use_hand(env, hand: str, kind, thing) -> bool:
    p = env.player
    inv = p.inventory
    stack = inv.hand(hand)
    name = stack.item if stack is not None else None
    # ---- on an entity
    if kind == "entity":
        e = thing
        if isinstance(e, Boat) and hand == "mainhand":
            p.riding = e
            e.rider = p
            p.body.pos[:] = e.pos + np.array([0, 0.25, 0])
            env.emit("mount:boat")
            return True
        if stack is None:
            return False
        if isinstance(e, Sheep) and name == "shears" and not e.sheared:
            e.sheared = True
            for _ in range(int(env.rng.integers(1, 4))):
                env.spawn_item(ItemStack(f"{e.color}_wool"), e.pos + np.array([0, 1.0, 0]))
            env.emit("use_item:shears")
            env.emit("shear_entity:sheep")
            return True
        if isinstance(e, Sheep) and name.endswith("_dye") and e.color != name[:-4]:
            e.color = name[:-4]
            e.dyed = True
            inv.consume(hand)
            env.emit(f"use_item:{name}")
            env.emit("dye_entity:sheep")
            return True
        if isinstance(e, Mob) and name == "lead" and e.leashed_to is None and not e.hostile:
            e.leashed_to = "player"
            inv.consume(hand)
            env.emit("use_item:lead")
            env.emit(f"lead_entity:{e.kind}")
            return True
        # falls through: items used in the air (bow, shield ...) still work while aiming at a mob
    if stack is None:
        return False
    item = stack.kind
    # ---- charge / hold items
    if name == "bow":
        if inv.total("arrow") > 0:
            p.using, p.use_hand, p.use_ticks = "bow", hand, 0
            env.emit("use_item:bow")
            return True
        return False
    if name == "trident":
        if stack.tags.get("riptide") and not (env.world.raining or p.body.in_water):
            return False                    # a riptide trident only works in water or rain
        p.using, p.use_hand, p.use_ticks = "trident", hand, 0
        return True
    if name == "shield":
        p.using, p.use_hand, p.use_ticks = "shield", hand, 0
        env.emit("use_item:shield")
        return True
    if name in ("apple", "cooked_mutton", "beef", "mutton") and p.food < 20:
        inv.consume(hand)
        p.food = min(20, p.food + 4)
        env.emit(f"use_item:{name}")
        return True
    # ---- buckets and boats look for liquids
    if name in ("bucket", "oak_boat"):
        hit = ray_block(env.world, p.eye, p.look(), 5.0, liquids=True)
        if hit is None:
            return False
        x, y, z, face, _ = hit
        bn = env.world.name(x, y, z)
        if name == "bucket" and bn in ("water", "lava") and env.world.get_meta(x, y, z) == 0:
            env.world.set(x, y, z, AIR)
            schedule_neighbours(env, x, y, z)
            inv.set_hand(hand, ItemStack(f"{bn}_bucket"))
            env.emit(f"fill_bucket:{bn}")
            env.emit("use_item:bucket")
            return True
        if name == "oak_boat" and bn == "water":
            boat = Boat(np.array([x + 0.5, y + 0.55, z + 0.5]), p.yaw)
            env.spawn(boat)
            inv.consume(hand)
            env.emit("use_item:oak_boat")
            env.emit("place_entity:boat")
            return True
        if name == "oak_boat" and face == 3:
            env.spawn(Boat(np.array([x + 0.5, y + 1.0, z + 0.5]), p.yaw))
            inv.consume(hand)
            env.emit("use_item:oak_boat")
            env.emit("place_entity:boat_on_land")
            return True
        return False
    if kind != "block":
        return False
    x, y, z, face = thing
    w = env.world
    target = w.name(x, y, z)
    # ---- tools on blocks
    if item.tool == "hoe":
        if target in ("grass_block", "dirt") and face != 2 and w.get(x, y + 1, z) in (AIR, B["grass"]):
            if w.get(x, y + 1, z) != AIR:
                w.set(x, y + 1, z, AIR)
            w.set(x, y, z, "farmland")
            env.emit(f"use_item:{name}")
            env.emit(f"till_block:{target}")
            return True
        return False
    if name == "wheat_seeds":
        if target == "farmland" and face == 3 and w.get(x, y + 1, z) == AIR:
            w.set(x, y + 1, z, "wheat")
            inv.consume(hand)
            env.emit("use_item:wheat_seeds")
            env.emit("place_block:wheat")
            return True
        return False
    if name == "shears":
        if target == "pumpkin":
            f = face if face not in (2, 3) else _toward_player_face(p)
            w.set(x, y, z, "carved_pumpkin", meta=f)
            n = FACE_NORMALS[f]
            env.spawn_item(ItemStack("pumpkin_seeds", 4), np.array([x + 0.5 + n[0] * 0.7, y + 0.5, z + 0.5 + n[2] * 0.7]))
            env.emit("use_item:shears")
            env.emit("carve_block:pumpkin")
            return True
        return False
    if name == "flint_and_steel":
        ax, ay, az = _adjacent(x, y, z, face)
        if w.get(ax, ay, az) in (AIR, B["grass"]):
            w.set(ax, ay, az, "fire")
            env.fire[(ax, ay, az)] = 0
            env.emit("use_item:flint_and_steel")
            env.emit("place_block:fire")
            env.emit(f"ignite:{target}")
            return True
        return False
    if name in ("water_bucket", "lava_bucket"):
        liquid = name[:-7]
        cx, cy, cz = (x, y, z) if REPLACEABLE[w.get(x, y, z)] else _adjacent(x, y, z, face)
        if REPLACEABLE[w.get(cx, cy, cz)] or w.get(cx, cy, cz) in (WATER, LAVA):
            place_liquid(env, cx, cy, cz, liquid)
            inv.set_hand(hand, ItemStack("bucket"))
            env.emit(f"use_item:{name}")
            env.emit(f"empty_bucket:{liquid}")
            env.emit(f"place_block:{liquid}")
            return True
        return False
    if name == "white_bed":
        return place_bed(env, x, y, z, face, hand)
    if item.places is not None:
        return place_block(env, x, y, z, face, hand, item.places)
    return False


def _toward_player_face(p) -> int:
    """The horizontal face of a block that faces back at the player."""
    return {0: 1, 1: 0, 4: 5, 5: 4}[p.facing_face()]


def place_block(env, x, y, z, face, hand, block: str) -> bool:
    w, p = env.world, env.player
    if REPLACEABLE[w.get(x, y, z)] and w.get(x, y, z) not in (AIR,) and w.name(x, y, z) != "water":
        cx, cy, cz = x, y, z
    else:
        cx, cy, cz = _adjacent(x, y, z, face)
    if not (0 <= cy < w.sy) or not REPLACEABLE[w.get(cx, cy, cz)]:
        return False
    bid = block_id(block)
    if block in ("wheat", "grass", "dandelion", "poppy", "cornflower", "oak_sapling", "seagrass"):
        if w.name(cx, cy - 1, cz) not in ("grass_block", "dirt", "farmland"):
            return False
    if SOLID[bid]:
        # not inside the player or a mob
        bodies = [p.body] + [e.body for e in env.entities if isinstance(e, (Mob, Boat))]
        lo = np.array([cx, cy, cz], np.float64)
        for bd in bodies:
            if (bd.pos[0] + bd.half_w > lo[0] and bd.pos[0] - bd.half_w < lo[0] + 1 and
                    bd.pos[1] + bd.height > lo[1] and bd.pos[1] < lo[1] + 1 and
                    bd.pos[2] + bd.half_w > lo[2] and bd.pos[2] - bd.half_w < lo[2] + 1):
                return False
    if block == "oak_door_lower":
        if not REPLACEABLE[w.get(cx, cy + 1, cz)]:
            return False
        w.set(cx, cy + 1, cz, "oak_door_upper")
    meta = _toward_player_face(p) if BLOCK_LIST[bid].facing else 0
    w.set(cx, cy, cz, bid, meta)
    env.fire.pop((cx, cy, cz), None)
    p.inventory.consume(hand)
    item_name = [i for i in (p.inventory.hand(hand),) if i is not None]
    env.emit(f"use_item:{block if block != 'oak_door_lower' else 'oak_door'}")
    env.emit(f"place_block:{block if block != 'oak_door_lower' else 'oak_door'}")
    schedule_neighbours(env, cx, cy, cz)
    if block == "carved_pumpkin":
        check_snow_golem(env, cx, cy, cz)
    return True


def check_snow_golem(env, x, y, z) -> bool:
    """Minecraft's build rule: a carved pumpkin on top of two stacked snow blocks becomes a snow golem."""
    w = env.world
    if w.name(x, y - 1, z) == "snow_block" and w.name(x, y - 2, z) == "snow_block":
        for yy in (y, y - 1, y - 2):
            w.set(x, yy, z, AIR)
        g = SnowGolem(np.array([x + 0.5, float(y - 2), z + 0.5]), env.player.yaw + 180)
        env.spawn(g)
        env.emit("summon:snow_golem")
        env.emit("build:snow_golem")
        return True
    return False


def place_bed(env, x, y, z, face, hand) -> bool:
    w, p = env.world, env.player
    if face != 3:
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
    env.emit("use_item:white_bed")
    env.emit("place_block:white_bed")
    return True


def release_use(env) -> None:
    """Letting go of `use`: shoot the bow, throw or riptide with the trident, lower the shield."""
    p = env.player
    kind, ticks = p.using, p.use_ticks
    p.using, p.use_ticks = None, 0
    inv = p.inventory
    if kind == "bow":
        f = ticks / 20.0
        power = min(1.0, (f * f + 2 * f) / 3.0)
        if power < 0.1 or inv.total("arrow") == 0:
            return
        if inv.offhand is not None and inv.offhand.item == "arrow":
            inv.consume("offhand")
        else:
            inv.remove("arrow", 1)
        look = p.look()
        arrow = Projectile(p.eye + look * 0.5, look * 3.0 * power, damage_scale=2.0)
        env.spawn(arrow)
        env.emit(f"shoot_arrow:{power:.2f}")
        return
    if kind == "trident":
        if ticks < 10:
            return
        stack = inv.hand(p.use_hand)
        if stack is None:
            return
        look = p.look()
        level = int(stack.tags.get("riptide", 0))
        if level > 0:
            if env.world.raining or p.body.in_water:
                strength = 3.0 * (1 + level) / 4.0
                p.body.vel[:] += look * strength
                p.body.on_ground = False
                env.emit("use_item:trident")
                env.emit(f"riptide:{level}")
            return
        charge = min(1.0, ticks / 20.0)
        env.spawn(Trident(p.eye + look * 0.5, look * 2.5 * max(0.4, charge), damage_scale=3.2))
        inv.set_hand(p.use_hand, None)
        env.emit("use_item:trident")
        env.emit(f"throw_trident:{charge:.2f}")
        return


def drop_one(env) -> None:
    p = env.player
    s = p.inventory.mainhand
    if s is None:
        return
    one = ItemStack(s.item, 1, s.damage, dict(s.tags))
    p.inventory.consume("mainhand")
    look = p.look()
    env.spawn_item(one, p.eye - np.array([0, 0.3, 0]), vel=look * 0.3 + np.array([0, 0.1, 0]), pickup_delay=40)
    env.emit(f"drop:{one.item}")


def pick_block(env) -> None:
    kind, thing, _ = env.target()
    if kind != "block":
        return
    name = env.world.name(*thing[:3])
    inv = env.player.inventory
    for i in range(9):
        if inv.slots[i] is not None and inv.slots[i].item == name:
            inv.selected = i
            return


def dismount(env) -> None:
    p = env.player
    boat = p.riding
    p.riding = None
    if boat is not None:
        boat.rider = None
        p.body.pos[:] = boat.pos + np.array([0, 0.6, 0])
    env.emit("dismount:boat")


# ====================================================================== liquids & fire
MAX_SPREAD = {WATER: 7, LAVA: 3}
FLOW_DELAY = {WATER: 5, LAVA: 30}


def place_liquid(env, x, y, z, liquid: str) -> None:
    bid = B[liquid]
    env.world.set(x, y, z, bid, meta=0)
    if meet(env, x, y, z):
        return
    env.liquid_queue[(x, y, z)] = env.world.time + FLOW_DELAY[bid]
    schedule_neighbours(env, x, y, z)


def meet(env, x, y, z) -> bool:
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


def schedule_neighbours(env, x, y, z) -> None:
    w = env.world
    for n in ((0, 0, 0),) + FACE_NORMALS:
        c = (x + n[0], y + n[1], z + n[2])
        b = w.get(*c)
        if b in (WATER, LAVA) and c not in env.liquid_queue:
            env.liquid_queue[c] = w.time + FLOW_DELAY[b]


def _flow(env, x, y, z) -> None:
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


def world_tick(env) -> None:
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


def _fire_tick(env) -> None:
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
