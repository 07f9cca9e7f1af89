"""Interactions: mining and hitting (attack), the right click (use: blocks that react to it, then the held
item's behaviour from :mod:`evalapp.sim.uses`), releasing a drawn bow or trident, dropping, picking and
dismounting. Each function takes the env and emits contractor-style events through ``env.emit``."""
from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from . import screens
from .blocks import AIR, BLOCK_LIST, BLOCKS, WATER
from .entities import Boat, Mob, Projectile, Trident
from .fluids import schedule_neighbours
from .items import HAND, HOTBAR_SLOTS, Item, ItemStack
from .uses import MOB_USES, USES

if TYPE_CHECKING:
    from .entities import Entity
    from .env import SimEnv

B = BLOCKS
BREAK_COOLDOWN = 5           # ticks after breaking a block before the next one starts
USE_REPEAT = 4               # Minecraft repeats a held right-click every 4 ticks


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


def attack(env: SimEnv, held: int, pressed: int) -> None:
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
        p.break_delay = BREAK_COOLDOWN


def break_block(env: SimEnv, x: int, y: int, z: int, by_player: bool = True, drop: bool = True) -> None:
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


def hit_entity(env: SimEnv, e: Entity, item: Item, charge: float) -> None:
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
def use(env: SimEnv, held: int, pressed: int) -> None:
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
        if p.use_repeat % USE_REPEAT != 0:
            return
    kind, thing, _ = env.target()
    if kind == "block" and not p.sneaking and use_block_itself(env, thing):
        return
    for hand in ("mainhand", "offhand"):
        if use_hand(env, hand, kind, thing):
            p.swing = p.swing or 1
            return


def use_block_itself(env: SimEnv, thing: tuple) -> bool:
    """Doors, beds and the blocks with a screen (chest, crafting table, furnace, ...) react to a right click
    whatever is in the hand."""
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
    if name in screens.SCREEN_BLOCKS:
        screens.open_screen(env, name, (x, y, z))
        return True
    return False


def sleep_in_bed(env: SimEnv, x: int, y: int, z: int) -> None:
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


def use_hand(env: SimEnv, hand: str, kind: str | None, thing: tuple) -> bool:
    """Right click with one hand: a mob-specific use first (aimed at a mob), then the item's own ``use``."""
    stack = env.player.inventory.hand(hand)
    if kind == "entity" and use_on_entity(env, hand, stack, thing):
        return True
    if stack is None or stack.kind.use is None:
        return False
    return USES[stack.kind.use](env, hand, stack, kind, thing)


def use_on_entity(env: SimEnv, hand: str, stack: ItemStack | None, e: Entity) -> bool:
    """Boarding a boat (main hand, whatever it holds), else the held item's ``use_on_mob``. False falls
    through to the item's ``use``: a bow or a shield still works while the crosshair is on a mob."""
    p = env.player
    if isinstance(e, Boat) and hand == "mainhand":
        p.riding = e
        e.rider = p
        p.body.pos[:] = e.pos + np.array([0, 0.25, 0])
        env.emit("mount:boat")
        return True
    if stack is None or stack.kind.use_on_mob is None:
        return False
    return MOB_USES[stack.kind.use_on_mob](env, hand, stack, e)


def release_use(env: SimEnv) -> None:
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


def drop_one(env: SimEnv) -> None:
    p = env.player
    s = p.inventory.mainhand
    if s is None:
        return
    one = s.copy(1)
    p.inventory.consume("mainhand")
    look = p.look()
    env.spawn_item(one, p.eye - np.array([0, 0.3, 0]), vel=look * 0.3 + np.array([0, 0.1, 0]), pickup_delay=40)
    env.emit(f"drop:{one.item}")


def pick_block(env: SimEnv) -> None:
    kind, thing, _ = env.target()
    if kind != "block":
        return
    name = env.world.name(*thing[:3])
    inv = env.player.inventory
    for i in range(HOTBAR_SLOTS):
        if inv.slots[i] is not None and inv.slots[i].item == name:
            inv.selected = i
            return


def dismount(env: SimEnv) -> None:
    p = env.player
    boat = p.riding
    p.riding = None
    if boat is not None:
        boat.rider = None
        p.body.pos[:] = boat.pos + np.array([0, 0.6, 0])
    env.emit("dismount:boat")


