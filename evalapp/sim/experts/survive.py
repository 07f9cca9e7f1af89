"""Experts for the survive tasks: hunt_animals, combat_enemies, use_shield, plant_wheats,
sleep_on_the_bed."""
from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np

from ..actions import noop
from ..blocks import SOLID
from ..entities import Mob
from ..items import HAND
from .base import Expert, look_at, register_expert, walk_to
from .collect import find_blocks
from .explore import _Walker
from .tool import (TURN, approach_and_aim, click, click_on, ground_cell, look_level, mob_centre, nearest_mob,
                   top_centre)

if TYPE_CHECKING:
    from ..env import SimEnv


def melee(expert: Expert, env: SimEnv, kinds: tuple[str, ...], sprint: bool = True) -> dict:
    """Chase the nearest mob of ``kinds`` and hit it whenever the weapon is fully charged."""
    e = nearest_mob(env, kinds)
    if e is None:
        return look_level(env)
    a, on = approach_and_aim(env, e, reach=2.4, sprint=sprint)
    p = env.player
    item = p.inventory.mainhand.kind if p.inventory.mainhand is not None else HAND
    if on and p.attack_ticks >= max(1, item.cooldown):
        click(expert, a, "attack")
    return a


@register_expert("hunt_animals")
class HuntAnimalsExpert(Expert):
    """Sprint after the nearest sheep or cow and strike it with fully charged sword swings."""

    def act(self, obs: dict[str, Any], env: SimEnv) -> dict:
        return melee(self, env, ("sheep", "cow"))


@register_expert("combat_enemies")
class CombatEnemiesExpert(Expert):
    """Face the nearest spider, let it come, and strike with fully charged sword swings."""

    def act(self, obs: dict[str, Any], env: SimEnv) -> dict:
        return melee(self, env, ("spider",), sprint=False)


APPROACH_ZOMBIE = 9.0     # farther than a "front" spawn (4-8 blocks): walk up to the zombie


@register_expert("use_shield")
class UseShieldExpert(Expert):
    """Turn to the nearest zombie and hold the shield up while it is close; lower it when none is. A zombie that
    stays away (held up behind another mob or the ground) is walked up to."""

    def act(self, obs: dict[str, Any], env: SimEnv) -> dict:
        p = env.player
        e = nearest_mob(env, ("zombie",))
        a = noop()
        if e is None:
            return look_level(env)
        d = math.hypot(e.pos[0] - p.pos[0], e.pos[2] - p.pos[2])
        if d > APPROACH_ZOMBIE:
            w = walk_to(env, e.pos, stop=APPROACH_ZOMBIE - 1.0)
            if w is not None:
                w["camera"] = look_at(env, mob_centre(e), TURN)
                return w
        a["camera"] = look_at(env, mob_centre(e), TURN)
        if d < 5.0:
            a["use"] = 1
        return a


@register_expert("plant_wheats")
class PlantWheatsExpert(Expert):
    """Till the grass block in front with the hoe, sow it with the seeds from the offhand, and carry
    on along a little row."""

    def act(self, obs: dict[str, Any], env: SimEnv) -> dict:
        p, m, w = env.player, self.mem, env.world
        if "yaw" not in m:
            m["yaw"], m["row"] = p.yaw, 0
        if m.get("wait", 0) > 0:
            m["wait"] -= 1
            return noop()
        g = m.get("cell")
        if g is None:
            # the next cell of the row: 2 blocks ahead, shifted one block sideways per plant
            fx, fz = -math.sin(math.radians(m["yaw"])), math.cos(math.radians(m["yaw"]))
            rx, rz = fz, -fx
            x = int(math.floor(p.pos[0] + fx * 2.2 + rx * (m["row"] - 1)))
            z = int(math.floor(p.pos[2] + fz * 2.2 + rz * (m["row"] - 1)))
            g = m["cell"] = (x, w.surface_y(x, z) - 1, z)
        name, above = w.name(*g), w.name(g[0], g[1] + 1, g[2])
        a = noop()
        if name == "farmland" and not m.get("tilled"):
            m["tilled"], m["wait"] = True, 5          # a beat between tilling and sowing
            return a
        if above == "wheat" or name not in ("grass_block", "dirt", "farmland") or m.get("tries", 0) > 60:
            m["row"] += 1
            m["cell"], m["tries"], m["wait"], m["tilled"] = None, 0, 4, False
            return a
        m["tries"] = m.get("tries", 0) + 1
        return click_on(self, env, a, (g,), top_centre(g))


FLEE_TO = 32.0        # monsters chase within 24 blocks; a bed will not do with one within 8
FLEE_AGAIN = 12.0     # once away, run again only if a monster comes this near before the bed is down


def open_heading(env: SimEnv, yaw: float, reach: int = 40) -> float:
    """Of the headings within 60 degrees of ``yaw``, the one whose way ahead has the fewest blocks at head height and
    above (trees, walls): open ground to run over and to put a bed down on."""
    p, w = env.player, env.world
    feet = int(math.floor(p.pos[1] + 1e-6))

    def blocked(h: float) -> int:
        r = math.radians(h)
        cells = {(int(math.floor(p.pos[0] - math.sin(r) * k)), int(math.floor(p.pos[2] + math.cos(r) * k)))
                 for k in range(2, reach)}
        return sum(int(SOLID[w.get(x, y, z)]) for x, z in cells for y in range(feet + 1, feet + 5))

    offsets = (0, -20, 20, -40, 40, -60, 60)            # nearest to straight away first: min keeps the first best
    return (yaw + min(offsets, key=lambda off: blocked(yaw + off))) % 360


@register_expert("sleep_on_the_bed")
class SleepExpert(_Walker):
    """If monsters are about, first run from them until none is near enough to chase; then put the bed down two
    blocks ahead, right-click it, and sleep through the night."""

    def act(self, obs: dict[str, Any], env: SimEnv) -> dict:
        p, m, w = env.player, self.mem, env.world
        a = noop()
        monster = nearest_mob(env, ("zombie", "spider"), radius=math.inf)
        d = math.inf if monster is None else math.dist(monster.pos, p.pos)
        limit = FLEE_TO if m.get("fleeing") or not m.get("fled") else FLEE_AGAIN
        if d < limit and p.inventory.total("white_bed") > 0 and not p.sleeping:
            if not m.get("fleeing"):             # one heading away from the monsters as they stand now
                c = np.mean([e.pos for e in env.entities if isinstance(e, Mob) and e.hostile and e.alive], axis=0)
                m["away"] = open_heading(env, math.degrees(math.atan2(-(p.pos[0] - c[0]), p.pos[2] - c[2])))
            m["fleeing"], m["fled"] = True, True
            return self.heading_action(env, m["away"], sprint=True)
        m["fleeing"] = False
        if p.sleeping:
            m["slept"] = True
            return a
        if m.get("slept"):                    # morning: get up and look around
            return look_level(env, 0.0)
        if m.get("wait", 0) > 0:
            m["wait"] -= 1
            return a
        bed = m.get("bed")
        if bed is None or not w.name(*bed).startswith("white_bed"):
            if p.inventory.total("white_bed") == 0:
                # the bed is down: find it
                beds = find_blocks(env, ("white_bed_foot", "white_bed_head"), radius=5, dy=(-2, 2))
                if beds:
                    m["bed"], m["wait"] = beds[0], 8
                return a
            if "cell" not in m or m.get("tries", 0) > 40:
                m["tries"] = 0
                if "cell" in m:
                    m["yaw_off"] = m.get("yaw_off", 0) + 45
                m["cell"] = ground_cell(env, 2.2, p.yaw + m.get("yaw_off", 0))
            g = m["cell"]
            m["tries"] = m.get("tries", 0) + 1
            foot = (g[0], g[1] + 1, g[2])
            click_on(self, env, a, (g, foot), top_centre(g))
            return a
        centre = np.array([bed[0] + 0.5, bed[1] + 0.4, bed[2] + 0.5])
        click_on(self, env, a, (bed,), centre)
        return a
