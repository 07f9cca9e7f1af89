"""Entities: mobs with simple behaviour, dropped items, arrows, tridents, boats.

Every entity owns a :class:`~evalapp.sim.physics.Body` and draws itself as a few yaw-rotated
textured boxes (``parts``). Behaviour draws its randomness from the env's seeded generator so
episodes replay exactly.
"""
from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from .items import DYE_COLORS, ItemStack
from .physics import Body, step_body
from .textures import TEX

if TYPE_CHECKING:
    from .env import SimEnv

WHITE = (1.0, 1.0, 1.0)


def _tint(rgb: tuple) -> tuple:
    return tuple(c / 235.0 for c in rgb)


class Entity:
    """Base entity. ``kind`` is the Minecraft name used in events (``kill_entity:<kind>``)."""

    kind = "entity"
    max_health = 1.0
    half_w, height = 0.3, 0.6
    hostile = False
    living = False
    _next_id = 0

    def __init__(self, pos: np.ndarray, yaw: float = 0.0):
        self.body = Body(pos, self.half_w, self.height)
        self.yaw = float(yaw)
        self.health = float(self.max_health)
        self.alive = True
        self.hurt_ticks = 0          # red flash / invulnerability
        self.age = 0
        self.leashed_to = None       # "player" when on a lead
        Entity._next_id += 1
        self.id = Entity._next_id

    @property
    def pos(self) -> np.ndarray:
        return self.body.pos

    def parts(self) -> list[tuple]:
        """[(local offset (x, y, z), half extents (x, y, z), (side, top, front, bottom) textures, tint)]."""
        return []

    def update(self, env: SimEnv) -> None:
        self.age += 1
        if self.hurt_ticks > 0:
            self.hurt_ticks -= 1

    def boxes(self) -> list[tuple]:
        """Render records (see render.E_*) for this entity: one 16-float tuple per part."""
        out = []
        yaw = math.radians(self.yaw)
        c, s = math.cos(yaw), math.sin(yaw)
        px, py, pz = float(self.body.pos[0]), float(self.body.pos[1]), float(self.body.pos[2])
        flash = 1.0 if self.hurt_ticks > 0 and self.living else 0.0
        for off, half, tex, tint in self.parts():
            out.append((px + c * off[0] - s * off[2], py + off[1], pz + s * off[0] + c * off[2],
                        half[0], half[1], half[2], yaw, tex[0], tex[1], tex[2], tint[0], tint[1], tint[2],
                        flash, tex[3], 0.0))
        return out


class Mob(Entity):
    living = True
    speed = 0.1            # walking acceleration per tick (player walk = 0.1)
    attack_damage = 0.0
    drops: tuple = ()

    def __init__(self, pos: np.ndarray, yaw: float = 0.0):
        super().__init__(pos, yaw)
        self.goal = None
        self.goal_ticks = 0
        self.panic = 0
        self.attack_cooldown = 0
        self.walk_phase = 0.0

    def hurt(self, env: SimEnv, amount: float, source: str = "player",
             knock: tuple[float, float] | None = None) -> bool:
        """Apply damage (with Minecraft's 10-tick invulnerability). Returns True if it took damage."""
        if self.hurt_ticks > 0 or not self.alive:
            return False
        self.health -= amount
        self.hurt_ticks = 10
        self.panic = 60
        if knock is not None:
            self.body.vel[0] += knock[0] * 0.4
            self.body.vel[2] += knock[1] * 0.4
            self.body.vel[1] = 0.3
        if self.health <= 0:
            self.alive = False
            for item, n in self.drops:
                env.spawn_item(ItemStack(item, n), self.pos + np.array([0, 0.5, 0]))
        return True

    def move_towards(self, env: SimEnv, target: np.ndarray, speed: float) -> float:
        dx, dz = target[0] - self.pos[0], target[2] - self.pos[2]
        d = math.hypot(dx, dz)
        if d < 1e-6:
            return 0.0
        want = math.degrees(math.atan2(-dx, dz))
        diff = (want - self.yaw + 180) % 360 - 180
        self.yaw += max(-20, min(20, diff))
        f = speed
        ax, az = -math.sin(math.radians(self.yaw)) * f, math.cos(math.radians(self.yaw)) * f
        self._accel = (ax, az)
        return d

    def update(self, env: SimEnv) -> None:
        super().update(env)
        self._accel = (0.0, 0.0)
        self.think(env)
        jump = self.body.hit_wall and self.body.on_ground
        swim = self.body.in_water
        step_body(self.body, env.world.blocks, self._accel, jump=jump, swim_up=swim)
        if self.leashed_to == "player":
            p = env.player.body.pos
            d = np.linalg.norm(p - self.pos)
            if d > 3.0:
                pull = (p - self.pos) / d * min(0.25, 0.05 * (d - 3))
                self.body.vel[0] += pull[0]
                self.body.vel[2] += pull[2]
                if pull[1] > 0.05 and self.body.on_ground:
                    self.body.vel[1] = 0.42
            if d > 10.0:
                self.leashed_to = None
                env.emit(f"unlead_entity:{self.kind}")
        if abs(self._accel[0]) + abs(self._accel[1]) > 0:
            self.walk_phase += 0.6
        if self.pos[1] < -10:
            self.alive = False

    def wander(self, env: SimEnv, speed: float = 0.05) -> None:
        if self.panic > 0:
            self.panic -= 1
            speed = speed * 2.4
            if self.goal is None or self.goal_ticks <= 0:
                a = env.rng.uniform(0, 2 * math.pi)
                self.goal = self.pos + np.array([math.cos(a) * 8, 0, math.sin(a) * 8])
                self.goal_ticks = 30
        if self.goal is None or self.goal_ticks <= 0:
            if env.rng.random() < 0.02:
                a = env.rng.uniform(0, 2 * math.pi)
                r = env.rng.uniform(2, 7)
                self.goal = self.pos + np.array([math.cos(a) * r, 0, math.sin(a) * r])
                self.goal_ticks = int(env.rng.integers(40, 120))
            return
        self.goal_ticks -= 1
        if self.move_towards(env, self.goal, speed) < 0.7:
            self.goal = None

    def think(self, env: SimEnv) -> None:
        self.wander(env)


def _legs(front_z: float, back_z: float, y: float, half: tuple, tex: tuple, tint: tuple, phase: float,
          width: float = 0.18) -> list[tuple]:
    sw = 0.08 * math.sin(phase)
    return [((x, y, z + d), half, tex, tint)
            for (x, z, d) in ((width, front_z, sw), (-width, front_z, -sw), (width, back_z, -sw), (-width, back_z, sw))]


class Sheep(Mob):
    kind = "sheep"
    max_health = 8.0
    half_w, height = 0.45, 1.3
    speed = 0.05

    def __init__(self, pos: np.ndarray, yaw: float = 0.0, color: str = "white"):
        super().__init__(pos, yaw)
        self.color = color
        self.sheared = False
        self.dyed = False

    @property
    def drops(self) -> tuple:
        return (("mutton", 1),) + (() if self.sheared else ((f"{self.color}_wool", 1),))

    def parts(self) -> list[tuple]:
        wool = TEX["e:wool"]
        skin = TEX["e:sheep_skin"]
        face = TEX["e:sheep_face"]
        tint = _tint(DYE_COLORS[self.color])
        body_tex = (skin, skin, skin, skin) if self.sheared else (wool, wool, wool, wool)
        body_tint = WHITE if self.sheared else tint
        bh = (0.3, 0.26, 0.5) if not self.sheared else (0.24, 0.2, 0.45)
        parts = [((0, 0.85, -0.05), bh, body_tex, body_tint),
                 ((0, 1.05, 0.55), (0.2, 0.2, 0.2), (wool if not self.sheared else skin, wool if not self.sheared else skin, face, skin),
                  body_tint if not self.sheared else WHITE)]
        parts += _legs(0.3, -0.4, 0.3, (0.08, 0.3, 0.08), (skin, skin, skin, skin), WHITE, self.walk_phase)
        return parts


class Cow(Mob):
    kind = "cow"
    max_health = 10.0
    half_w, height = 0.45, 1.4
    speed = 0.05
    drops = (("beef", 2),)

    def parts(self) -> list[tuple]:
        c, f = TEX["e:cow"], TEX["e:cow_face"]
        parts = [((0, 0.95, -0.05), (0.3, 0.3, 0.55), (c, c, c, c), WHITE),
                 ((0, 1.15, 0.65), (0.22, 0.22, 0.18), (c, c, f, c), WHITE)]
        parts += _legs(0.35, -0.45, 0.32, (0.09, 0.33, 0.09), (c, c, c, c), WHITE, self.walk_phase)
        return parts


class Zombie(Mob):
    kind = "zombie"
    max_health = 20.0
    half_w, height = 0.3, 1.95
    hostile = True
    speed = 0.075
    attack_damage = 3.0
    drops = (("rotten_flesh", 1),)

    def think(self, env: SimEnv) -> None:
        chase_attack(self, env, reach=1.6, cooldown=20)

    def parts(self) -> list[tuple]:
        s, f, sh, pa = TEX["e:zombie_skin"], TEX["e:zombie_face"], TEX["e:zombie_shirt"], TEX["e:zombie_pants"]
        sw = 0.12 * math.sin(self.walk_phase)
        return [((0.12, 0.38, sw), (0.12, 0.38, 0.12), (pa, pa, pa, pa), WHITE),
                ((-0.12, 0.38, -sw), (0.12, 0.38, 0.12), (pa, pa, pa, pa), WHITE),
                ((0, 1.12, 0), (0.25, 0.37, 0.13), (sh, sh, sh, sh), WHITE),
                ((0, 1.74, 0), (0.25, 0.25, 0.25), (s, s, f, s), WHITE),
                ((0.37, 1.38, 0.3), (0.12, 0.12, 0.38), (s, s, s, s), WHITE),
                ((-0.37, 1.38, 0.3), (0.12, 0.12, 0.38), (s, s, s, s), WHITE)]


class Spider(Mob):
    kind = "spider"
    max_health = 16.0
    half_w, height = 0.7, 0.9
    hostile = True
    speed = 0.1
    attack_damage = 2.0
    drops = (("string", 1), ("spider_eye", 1))

    def think(self, env: SimEnv) -> None:
        chase_attack(self, env, reach=1.9, cooldown=20)

    def parts(self) -> list[tuple]:
        b, f, leg = TEX["e:spider"], TEX["e:spider_face"], TEX["e:spider_leg"]
        parts = [((0, 0.5, -0.45), (0.45, 0.35, 0.5), (b, b, b, b), WHITE),
                 ((0, 0.5, 0.3), (0.3, 0.25, 0.25), (b, b, f, b), WHITE)]
        sw = 0.1 * math.sin(self.walk_phase)
        for i, z in enumerate((0.35, 0.15, -0.05, -0.25)):
            d = sw if i % 2 else -sw
            parts.append(((0.7, 0.45, z + d), (0.45, 0.05, 0.05), (leg, leg, leg, leg), WHITE))
            parts.append(((-0.7, 0.45, z - d), (0.45, 0.05, 0.05), (leg, leg, leg, leg), WHITE))
        return parts


def chase_attack(mob: Mob, env: SimEnv, reach: float, cooldown: int) -> None:
    """Hostile behaviour: walk at the player within 24 blocks, hit when in reach (Minecraft-like)."""
    p = env.player
    if not p.alive or env.player.sleeping:
        mob.wander(env)
        return
    d = mob.move_towards(env, p.body.pos, mob.speed) if np.linalg.norm(p.body.pos - mob.pos) < 24 else None
    if d is None:
        mob.wander(env)
        return
    if mob.attack_cooldown > 0:
        mob.attack_cooldown -= 1
    dy = abs(p.body.pos[1] - mob.pos[1])
    if d < reach and dy < 2.0 and mob.attack_cooldown == 0:
        mob.attack_cooldown = cooldown
        env.player_hurt(mob.attack_damage, mob.kind, attacker=mob)
    if d < reach * 0.7:
        mob._accel = (0.0, 0.0)


class SnowGolem(Mob):
    kind = "snow_golem"
    max_health = 4.0
    half_w, height = 0.35, 1.9
    speed = 0.06
    drops = (("snowball", 4),)

    def think(self, env: SimEnv) -> None:
        self.wander(env, 0.05)
        # throws snowballs at hostile mobs within 10 blocks: knockback, no damage (except to blazes)
        if self.age % 20 == 0:
            for e in env.entities:
                if isinstance(e, Mob) and e.hostile and np.linalg.norm(e.pos - self.pos) < 10:
                    d = e.pos - self.pos
                    n = max(1e-6, math.hypot(d[0], d[2]))
                    e.body.vel[0] += d[0] / n * 0.2
                    e.body.vel[2] += d[2] / n * 0.2
                    self.yaw = math.degrees(math.atan2(-d[0], d[2]))
                    break

    def parts(self) -> list[tuple]:
        s, p, c = TEX["e:snow"], TEX["pumpkin_side"], TEX["carved_pumpkin"]
        pt = TEX["pumpkin_top"]
        return [((0, 0.33, 0), (0.33, 0.33, 0.33), (s, s, s, s), WHITE),
                ((0, 0.95, 0), (0.26, 0.26, 0.26), (s, s, s, s), WHITE),
                ((0, 1.48, 0), (0.25, 0.25, 0.25), (p, pt, c, pt), WHITE),
                ((0.42, 0.95, 0), (0.25, 0.03, 0.03), (TEX["e:stick"],) * 4, WHITE),
                ((-0.42, 0.95, 0), (0.25, 0.03, 0.03), (TEX["e:stick"],) * 4, WHITE)]


class ItemEntity(Entity):
    """A dropped stack: falls, bobs, spins; the player picks it up after a short delay."""

    targetable = False
    kind = "item"
    half_w, height = 0.125, 0.25

    def __init__(self, pos: np.ndarray, stack: ItemStack, pickup_delay: int = 10):
        super().__init__(pos)
        self.stack = stack
        self.pickup_delay = pickup_delay

    def update(self, env: SimEnv) -> None:
        super().update(env)
        if self.pickup_delay > 0:
            self.pickup_delay -= 1
        step_body(self.body, env.world.blocks, gravity=0.04, swim_up=self.body.in_water)
        self.yaw = (self.age * 6) % 360
        if self.age > 6000 or self.pos[1] < -10:
            self.alive = False

    def parts(self) -> list[tuple]:
        t = TEX["icon:" + self.stack.item]
        bob = 0.1 + 0.05 * math.sin(self.age * 0.15)
        return [((0, 0.125 + bob, 0), (0.125, 0.125, 0.125), (t, t, t, t), WHITE)]


class Projectile(Entity):
    """Arrows and thrown tridents: ballistic flight, hit mobs, stick in blocks."""

    targetable = False
    kind = "arrow"
    half_w, height = 0.1, 0.1
    gravity = 0.05

    def __init__(self, pos: np.ndarray, vel: np.ndarray, damage_scale: float = 2.0, shooter: str = "player"):
        super().__init__(pos)
        self.body.vel[:] = vel
        self.damage_scale = damage_scale
        self.stuck = False
        self.shooter = shooter
        self._set_yaw()

    def _set_yaw(self) -> None:
        v = self.body.vel
        if abs(v[0]) + abs(v[2]) > 1e-6:
            self.yaw = math.degrees(math.atan2(-v[0], v[2]))

    def update(self, env: SimEnv) -> None:
        super().update(env)
        if self.stuck:
            if self.age > 1200:
                self.alive = False
            return
        v = self.body.vel.copy()
        speed = float(np.linalg.norm(v))
        # hit a mob along the segment
        for e in env.entities:
            if isinstance(e, Mob) and e.alive and _segment_hits(self.pos, v, e):
                dmg = math.ceil(speed * self.damage_scale)
                if e.hurt(env, dmg, self.kind, knock=(v[0] / max(speed, 1e-6), v[2] / max(speed, 1e-6))):
                    env.emit(f"hurt_entity:{e.kind}")
                    if not e.alive:
                        env.emit(f"kill_entity:{e.kind}")
                self.alive = False
                return
        from .physics import BOX_LUT, SOLID_LUT, move_box
        d = move_box(env.world.blocks, SOLID_LUT, BOX_LUT, self.body.pos, 0.05, 0.1, v, False)
        self.body.pos += d
        if np.abs(d - v).max() > 1e-6:
            self.stuck = True
            self.body.vel[:] = 0
            env.emit(f"projectile_hit_block:{self.kind}")
            return
        self.body.vel *= 0.99
        self.body.vel[1] -= self.gravity
        self._set_yaw()
        if self.pos[1] < -10:
            self.alive = False

    def parts(self) -> list[tuple]:
        t = TEX["e:arrow"] if self.kind == "arrow" else TEX["e:trident"]
        ln = 0.25 if self.kind == "arrow" else 0.5
        return [((0, 0.05, 0), (0.03, 0.03, ln), (t, t, t, t), WHITE)]


def _segment_hits(p: np.ndarray, v: np.ndarray, e: Entity) -> bool:
    lo = e.pos - np.array([e.body.half_w, 0, e.body.half_w])
    hi = e.pos + np.array([e.body.half_w, e.body.height, e.body.half_w])
    t0, t1 = 0.0, 1.0
    for a in range(3):
        if abs(v[a]) < 1e-12:
            if p[a] < lo[a] or p[a] > hi[a]:
                return False
            continue
        ta, tb = (lo[a] - p[a]) / v[a], (hi[a] - p[a]) / v[a]
        if ta > tb:
            ta, tb = tb, ta
        t0, t1 = max(t0, ta), min(t1, tb)
        if t0 > t1:
            return False
    return True


class Trident(Projectile):
    kind = "trident"
    gravity = 0.05


class Boat(Entity):
    """A rowable boat: floats on water, carries the player, steered with left/right, rowed with forward."""

    kind = "boat"
    half_w, height = 0.7, 0.5

    def __init__(self, pos: np.ndarray, yaw: float = 0.0):
        super().__init__(pos, yaw)
        self.rider = None
        self.distance_rowed = 0.0

    def update(self, env: SimEnv) -> None:
        super().update(env)
        b = self.body
        from .physics import update_liquid_flags
        update_liquid_flags(b, env.world.blocks)
        from .physics import BOX_LUT, SOLID_LUT, move_box
        from .blocks import WATER
        # buoyancy: float with the hull half under the water surface
        cell = env.world.get(int(math.floor(b.pos[0])), int(math.floor(b.pos[1] + 0.3)), int(math.floor(b.pos[2])))
        if b.in_water and cell == WATER:
            b.vel[1] = min(b.vel[1] + 0.04, 0.1)
        elif b.in_water:
            b.vel[1] *= 0.5
        else:
            b.vel[1] -= 0.04
        d = move_box(env.world.blocks, SOLID_LUT, BOX_LUT, b.pos, self.half_w, self.height, b.vel.copy(), False)
        b.pos += d
        if abs(d[1] - b.vel[1]) > 1e-9:
            b.vel[1] = 0
        fr = 0.9 if b.in_water else 0.5
        b.vel[0] *= fr
        b.vel[2] *= fr
        self.distance_rowed += math.hypot(d[0], d[2]) if self.rider is not None else 0.0

    def row(self, forward: float, turn: float) -> None:
        self.yaw += turn * 4.0
        if forward:
            a = math.radians(self.yaw)
            self.body.vel[0] += -math.sin(a) * 0.04 * forward
            self.body.vel[2] += math.cos(a) * 0.04 * forward

    def parts(self) -> list[tuple]:
        t = TEX["e:boat"]
        return [((0, 0.12, 0), (0.62, 0.1, 0.9), (t, t, t, t), WHITE),
                ((0.58, 0.35, 0), (0.06, 0.2, 0.9), (t, t, t, t), WHITE),
                ((-0.58, 0.35, 0), (0.06, 0.2, 0.9), (t, t, t, t), WHITE),
                ((0, 0.35, 0.86), (0.62, 0.2, 0.06), (t, t, t, t), WHITE),
                ((0, 0.35, -0.86), (0.62, 0.2, 0.06), (t, t, t, t), WHITE)]


MOBS = {"sheep": Sheep, "cow": Cow, "zombie": Zombie, "spider": Spider, "snow_golem": SnowGolem}
