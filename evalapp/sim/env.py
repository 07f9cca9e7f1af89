"""The embedded SkillForge world as a gymnasium-style environment with MineRL's interface.

    env = make_env("collect_wood", seed=3)
    obs, info = env.reset()
    obs, reward, terminated, truncated, info = env.step({"forward": 1, "camera": [0, 5]})

``obs`` = {"pov", "inventory", "equipped_items", "life_stats", "location_stats"}; ``info["events"]``
holds the step's game events ("mine_block:oak_log", "pickup:oak_log", ...); ``info["level"]`` and
``info["success"]`` are the task scorer's. 20 steps are one second of game time. The privileged
state (``env.world``, ``env.player``, ``env.entities``) is there for scripted experts and scorers.
"""
from __future__ import annotations

import math

import cv2
import numba
import numpy as np

from . import fluids, interact
from .actions import validate
from .blocks import BLOCKS
from .entities import MOBS, Boat, ItemEntity, Mob
from .hud import HudCache
from .items import ITEM_NAMES, ItemStack
from .physics import (GROUND_FRICTION, JUMP_VELOCITY, SNEAK_FACTOR, SPRINT_ACCEL, WALK_ACCEL, WATER_ACCEL,
                      box_free, BOX_LUT, SOLID_LUT, step_body)
from .player import MAX_AIR, Player
from .raycast import ray_block, ray_entity
from .render import (ATLAS, BOX_LUT as R_BOX, FACE_LUT, FACING_LUT, SHAPE_LUT, WATERLOGGED, Camera,
                     rain_kernel, render_kernel, row_order, sky_params)
from .world import TICKS_PER_DAY
from .worldgen import generate

BLOCK_REACH = 4.5
ENTITY_REACH = 3.0


class SimEnv:
    """One episode at a time of one task (or free play in a biome when ``task`` is None)."""

    metadata = {"render_fps": 20}

    def __init__(self, task=None, seed: int = 0, render_size=(640, 360), max_steps: int | None = None,
                 biome: str = "plains", fov: float = 70.0, hud: bool = True, scene_scale: float | None = None):
        W, H = int(render_size[0]), int(render_size[1])
        if W < 8 or H < 8:
            raise ValueError(f"render_size must be (width, height) of at least 8x8, got {render_size!r}")
        self.render_size = (W, H)
        self.task = task
        self.biome = task.precondition.biome if task is not None else biome
        self.seed = int(seed)
        self.max_steps = int(max_steps if max_steps is not None else (task.max_steps if task else 600))
        self.camera = Camera(fov, 16 / 9)       # Minecraft's 16:9 window, whatever the output size
        self.hud_enabled = hud
        # The 3D scene of frames wider than 320 px is ray cast at half resolution and upscaled 2x (nearest)
        # before the HUD is drawn at full resolution: 4x fewer rays keeps 640x360 above 60 steps/s on two
        # cores, and Minecraft's 16-texel blocks stay crisp. scene_scale=1.0 casts every pixel.
        if scene_scale is not None and not 0.1 <= float(scene_scale) <= 1.0:
            raise ValueError(f"scene_scale must be in [0.1, 1], got {scene_scale!r}")
        self.scene_scale = scene_scale
        self._hud = HudCache()
        self.world = None
        self.player = None
        self.entities: list = []
        self.events: list[str] = []
        self.scorer = None
        self.steps = 0
        self.rng = np.random.default_rng(self.seed)

    # ------------------------------------------------------------------ gymnasium API
    def reset(self, seed: int | None = None, options=None):
        if seed is not None:
            self.seed = int(seed)
        self.rng = np.random.default_rng([self.seed, 7])
        self.world = generate(self.biome, self.seed)
        self.player = Player(self.world.spawn, self.world.spawn_yaw)
        self.entities = []
        self.events = []
        self.steps = 0
        self.fire = {}                     # (x, y, z) -> age in ticks
        self.liquid_queue = {}             # (x, y, z) -> tick when it next flows
        if self.task is not None:
            self.task.setup(self, np.random.default_rng([self.seed, 11]))
            self.scorer = self.task.new_scorer()
        self.world.changes.clear()
        self.start_pos = self.player.pos.copy()
        obs = self._obs()
        return obs, self._info(0.0)

    def step(self, action):
        if self.world is None:
            raise RuntimeError("call reset() before step()")
        buttons, dpitch, dyaw = validate(action)
        self.events = []
        p = self.player
        press = {k: v and not p.prev.get(k, 0) for k, v in buttons.items()}
        p.prev = buttons
        self._controls(p, buttons, press, dpitch, dyaw)
        for e in list(self.entities):
            if e.alive:
                e.update(self)
        self.entities = [e for e in self.entities if e.alive]
        self._pickup()
        fluids.world_tick(self)
        self._clock(p)
        self.steps += 1
        reward = 0.0
        if self.scorer is not None:
            before = self.scorer.level
            self.scorer.update(self, self.events)
            reward = float(self.scorer.level - before)
        truncated = self.steps >= self.max_steps
        return self._obs(), reward, False, truncated, self._info(reward)

    def close(self):
        pass

    # ------------------------------------------------------------------ controls
    def _controls(self, p: Player, b, press, dpitch, dyaw):
        if press["ESC"] and p.screen is not None:
            p.screen = None
        if press["inventory"]:
            p.screen = None if p.screen else "inventory"
            if p.screen:
                self.emit("open_screen:inventory")
        if p.screen is not None or not p.alive:
            return
        if p.sleeping:
            return
        p.pitch = min(90.0, max(-90.0, float(p.pitch + dpitch)))
        p.yaw = (p.yaw + dyaw) % 360.0
        for i in range(1, 10):
            if b[f"hotbar.{i}"]:
                p.inventory.selected = i - 1
        if press["swapHands"]:
            p.inventory.swap_hands()
            self.emit("swap_hands")
        if press["drop"]:
            interact.drop_one(self)
        if press["pickItem"]:
            interact.pick_block(self)
        self._move(p, b)
        interact.attack(self, b["attack"], press["attack"])
        interact.use(self, b["use"], press["use"])

    def _move(self, p: Player, b):
        if p.riding is not None:
            boat = p.riding
            if b["sneak"]:
                interact.dismount(self)
            else:
                fwd = b["forward"] - b["back"]
                turn = b["right"] - b["left"]
                boat.row(fwd, turn)
                p.yaw = (p.yaw + turn * 4.0) % 360.0
                if fwd:
                    self.emit("row:boat")
                p.body.pos[:] = boat.pos + np.array([0.0, 0.25, 0.0])
                p.body.vel[:] = 0
                return
        fwd = b["forward"] - b["back"]
        strafe = b["left"] - b["right"]
        p.sneaking = bool(b["sneak"])
        p.sprinting = bool(b["sprint"] and fwd > 0 and not p.sneaking and p.food > 6)
        body = p.body
        liquid = body.in_water or body.in_lava
        acc = WATER_ACCEL * (2.0 if p.sprinting else 1.0) if liquid else (SPRINT_ACCEL if p.sprinting else WALK_ACCEL)
        if p.sneaking and not liquid:
            acc *= SNEAK_FACTOR
        if p.using in ("bow", "trident", "shield"):
            acc *= 0.2                      # Minecraft slows you while drawing / blocking
        n = math.hypot(fwd, strafe)
        ax = az = 0.0
        if n > 0:
            f, s = fwd / n * acc, strafe / n * acc
            y = math.radians(p.yaw)
            ax = s * math.cos(y) - f * math.sin(y)
            az = f * math.cos(y) + s * math.sin(y)
        jump = bool(b["jump"])
        if jump and body.on_ground and p.sprinting and not liquid:
            y = math.radians(p.yaw)
            body.vel[0] += -math.sin(y) * 0.2
            body.vel[2] += math.cos(y) * 0.2
        if liquid and p.sneaking:
            body.vel[1] -= 0.03
        if jump and body.on_ground and not liquid:
            self.emit("jump")
        fall = step_body(body, self.world.blocks, (ax, az), jump=jump, sneak_edge=p.sneaking,
                         swim_up=jump and liquid)
        if fall > 3.0:
            self.player_hurt(math.ceil(fall - 3.0), "fall")

    # ------------------------------------------------------------------ clock, air, sleep
    def _clock(self, p: Player):
        w = self.world
        w.time += 1
        if p.hurt_ticks > 0:
            p.hurt_ticks -= 1
        if p.hurt_flash > 0:
            p.hurt_flash -= 1
        p.attack_ticks += 1
        if p.swing > 0:
            p.swing = (p.swing + 1) % 7
        if p.body.eyes_in_water:
            p.air -= 1
            if p.air <= -20:
                p.air = 0
                self.player_hurt(2.0, "drown")
        else:
            p.air = min(MAX_AIR, p.air + 4)
        if p.body.in_lava:
            self.player_hurt(4.0, "lava")
        if p.sleeping:
            p.sleep_ticks += 1
            if p.sleep_ticks >= 100:
                w.time += (TICKS_PER_DAY - w.time_of_day) % TICKS_PER_DAY
                w.raining = False
                p.sleeping = False
                p.sleep_ticks = 0
                self.emit("wake_up")
                self.emit("skip_night")
        if self.steps % 80 == 0 and p.health < 20 and p.food >= 18 and p.alive:
            p.health = min(20.0, p.health + 1.0)

    def player_hurt(self, amount: float, source: str, attacker=None) -> bool:
        """Damage the player (armour, shield blocking, invulnerability ticks). True if damage was taken."""
        p = self.player
        if p.hurt_ticks > 0 or not p.alive or amount <= 0:
            return False
        if attacker is not None and p.blocking:
            d = attacker.pos - p.pos
            look = p.look()
            if d[0] * look[0] + d[2] * look[2] > 0:        # attacker in front of the shield
                self.emit(f"block_damage:{attacker.kind}")
                n = max(1e-6, math.hypot(d[0], d[2]))
                attacker.body.vel[0] += d[0] / n * 0.5
                attacker.body.vel[2] += d[2] / n * 0.5
                p.hurt_ticks = 10
                return False
        if source not in ("fall", "drown", "lava", "fire"):
            armor = p.inventory.armor_points()
            amount = amount * (1 - min(20.0, max(armor / 5.0, armor - amount / 2.0)) / 25.0)
        p.health -= amount
        p.hurt_ticks = 10
        p.hurt_flash = 6
        self.emit(f"damage_taken:{source}")
        if attacker is not None:
            d = p.pos - attacker.pos
            n = max(1e-6, math.hypot(d[0], d[2]))
            p.body.vel[0] += d[0] / n * 0.3
            p.body.vel[2] += d[2] / n * 0.3
            p.body.vel[1] = max(p.body.vel[1], 0.25)
        if p.health <= 0:
            self.emit("death")
            p.deaths += 1
            p.health = 20.0
            p.air = MAX_AIR
            p.body.pos[:] = self.world.spawn
            p.body.vel[:] = 0
            p.riding = None
            p.sleeping = False
        return True

    # ------------------------------------------------------------------ entities
    def emit(self, event: str) -> None:
        self.events.append(event)

    def spawn(self, entity):
        self.entities.append(entity)
        return entity

    def spawn_item(self, stack: ItemStack, pos, vel=None, pickup_delay: int = 10):
        e = ItemEntity(np.asarray(pos, np.float64).copy(), stack, pickup_delay)
        if vel is None:
            vel = (self.rng.uniform(-0.05, 0.05), 0.2, self.rng.uniform(-0.05, 0.05))
        e.body.vel[:] = vel
        return self.spawn(e)

    def spawn_mob(self, kind: str, pos, yaw: float = 0.0, **kw):
        if kind not in MOBS:
            raise ValueError(f"unknown mob {kind!r}; known: {', '.join(MOBS)}")
        return self.spawn(MOBS[kind](np.asarray(pos, np.float64), yaw, **kw))

    def spawn_mob_around(self, kind: str, where: str, rng: np.random.Generator):
        """Place a mob on free ground near the player ("near": 3-8 blocks all around; "front": ahead)."""
        p = self.player
        cls = MOBS[kind]
        for _ in range(60):
            if where == "front":
                a = math.radians(p.yaw + rng.uniform(-35, 35))
                r = rng.uniform(4, 8)
            else:
                a = rng.uniform(0, 2 * math.pi)
                r = rng.uniform(3, 8)
            x = p.pos[0] - math.sin(a) * r
            z = p.pos[2] + math.cos(a) * r
            y = self.world.surface_y(int(math.floor(x)), int(math.floor(z)))
            pos = np.array([x, float(y), z])
            if box_free(self.world.blocks, SOLID_LUT, BOX_LUT, pos, cls.half_w, cls.height) and \
                    self.world.name(int(math.floor(x)), y, int(math.floor(z))) not in ("water", "lava"):
                yaw = math.degrees(math.atan2(-(p.pos[0] - x), p.pos[2] - z)) if where == "front" else rng.uniform(0, 360)
                return self.spawn_mob(kind, pos, yaw)
        return self.spawn_mob(kind, p.pos + np.array([2.0, 0, 2.0]))

    def _pickup(self):
        p = self.player
        for e in self.entities:
            if isinstance(e, ItemEntity) and e.alive and e.pickup_delay <= 0:
                d = e.pos - p.pos
                if abs(d[0]) < 1.3 and abs(d[2]) < 1.3 and -0.5 < d[1] < 2.3:
                    left = p.inventory.pickup(e.stack)
                    if left < e.stack.count:
                        self.emit(f"pickup:{e.stack.item}")
                    if left == 0:
                        e.alive = False
                    else:
                        e.stack.count = left

    # ------------------------------------------------------------------ targeting
    def target(self):
        """(kind, thing, distance): ("entity", e, t) or ("block", (x, y, z, face), t) or (None, None, inf)."""
        p = self.player
        eye, look = p.eye, p.look()
        ent, te = ray_entity([e for e in self.entities if e is not p.riding], eye, look, ENTITY_REACH)
        blk = ray_block(self.world, eye, look, BLOCK_REACH)
        if ent is not None and (blk is None or te <= blk[4]):
            return "entity", ent, te
        if blk is not None:
            return "block", blk[:4], blk[4]
        return None, None, math.inf

    # ------------------------------------------------------------------ observations
    def _obs(self):
        return {"pov": self.render(), "inventory": self.player.inventory.counts(),
                "equipped_items": self._equipped(), "life_stats": self._life(), "location_stats": self._location()}

    def _equipped(self):
        inv = self.player.inventory

        def d(s):
            if s is None:
                return {"type": "air", "damage": 0, "maxDamage": 0}
            return {"type": s.item, "damage": s.damage, "maxDamage": s.kind.max_damage}
        out = {"mainhand": d(inv.mainhand), "offhand": d(inv.offhand)}
        for k, v in inv.armor.items():
            out[k] = d(v)
        return out

    def _life(self):
        p = self.player
        return {"life": float(p.health), "food": int(p.food), "saturation": 5.0, "xp": 0, "is_alive": bool(p.alive),
                "air": int(max(0, p.air)), "score": 0, "armor": p.inventory.armor_points()}

    def _location(self):
        p, w = self.player, self.world
        x, y, z = (float(v) for v in p.pos)
        wx, wz = w.wrap(math.floor(x), math.floor(z))
        return {"xpos": x, "ypos": y, "zpos": z, "pitch": float(p.pitch), "yaw": float(p.yaw), "biome": w.biome,
                "is_raining": bool(w.raining), "time_of_day": int(w.time_of_day),
                "can_see_sky": bool(y + 1.62 >= w.heightmap[wx, wz]), "sea_level": 31,
                "in_water": bool(p.body.in_water), "eyes_in_water": bool(p.body.eyes_in_water),
                "on_ground": bool(p.body.on_ground), "riding": p.riding.kind if p.riding is not None else None,
                "sleeping": bool(p.sleeping)}

    def _info(self, reward):
        info = {"events": list(self.events), "step": self.steps, "tick": int(self.world.time)}
        if self.scorer is not None:
            info.update(task=self.task.id, level=self.scorer.level, max_level=self.task.max_level,
                        success=bool(self.scorer.success))
        return info

    # ------------------------------------------------------------------ rendering
    def render(self, size=None) -> np.ndarray:
        """The first-person frame (H, W, 3) uint8 at ``size`` = (width, height) (default render_size)."""
        W, H = size if size is not None else self.render_size
        scale = self.scene_scale if self.scene_scale is not None else (0.5 if W > 320 else 1.0)
        if scale < 1.0:
            sw, sh = max(8, int(round(W * scale))), max(8, int(round(H * scale)))
            scene = self._render_scene(sw, sh)
            out = cv2.resize(scene, (W, H), interpolation=cv2.INTER_NEAREST)
        else:
            out = self._render_scene(W, H)
        self._overlays(out, W, H)
        return out

    def _render_scene(self, W, H) -> np.ndarray:
        p, w = self.player, self.world
        out = np.empty((H, W, 3), np.uint8)
        eye = p.eye
        cam = self.camera.vector(eye, p.yaw, p.pitch)
        params = sky_params(w, p.body.eyes_in_water, p.night_vision)
        wx, wz = w.wrap(math.floor(eye[0]), math.floor(eye[2]))
        if eye[1] < w.heightmap[wx, wz] - 1 and not p.night_vision:
            params[11:14] = (22, 22, 28)      # dark fog in caves
        ents, rects = self._entity_boxes(eye, W, H)
        kind, thing, _ = self.target()
        tgt = np.array([-(1 << 30), -1, 0, 0, 0], np.int64)
        if kind == "block":
            x, y, z, _f = thing
            tgt[:3] = (x & (w.sx - 1), y, z & (w.sz - 1))
            stage = int(p.break_progress * 10) if p.break_target == (x, y, z) else 0
            tgt[3] = min(10, stage)
            tgt[4] = 1
        # wrap the eye into the grid so that the masked indices line up
        cam[0] -= math.floor(eye[0] / w.sx) * w.sx
        cam[2] -= math.floor(eye[2] / w.sz) * w.sz
        if len(ents):
            ents[:, 0] -= math.floor(eye[0] / w.sx) * w.sx
            ents[:, 2] -= math.floor(eye[2] / w.sz) * w.sz
        render_kernel(out, w.blocks, w.meta, w.heightmap, w.ctop, w.ctop_solid, ATLAS, FACE_LUT, SHAPE_LUT, R_BOX,
                      WATERLOGGED, FACING_LUT, cam, params, ents if len(ents) else np.zeros((1, 16), np.float32), rects,
                      len(ents), tgt, int(min(w.sy, self._max_y())), self._row_work(H), self._row_order(H))
        return out

    def _overlays(self, out, W, H) -> None:
        """Rain, leads, hurt flash, sleep fade and the HUD, all drawn at the output resolution."""
        p, w = self.player, self.world
        eye = p.eye
        wx, wz = w.wrap(math.floor(eye[0]), math.floor(eye[2]))
        if w.raining and eye[1] >= w.heightmap[wx, wz]:
            rain_kernel(out, int(w.time), 0.45)
        self._draw_leads(out, eye, W, H)
        if p.hurt_flash > 0:
            out[:] = (out * 0.75 + np.array([255, 0, 0]) * 0.25).astype(np.uint8)
        if p.sleeping:
            k = min(1.0, p.sleep_ticks / 60.0)
            out[:] = (out * (1 - 0.9 * k)).astype(np.uint8)
        if self.hud_enabled:
            pose = "idle"
            if p.swing > 0:
                pose = f"swing{p.swing}"
            elif p.using in ("bow", "trident") and p.use_ticks > 0:
                pose = "draw"
            elif p.using == "shield":
                pose = "block"
            self._hud.draw(out, p, pose)

    def _row_work(self, H):
        """Per-row DDA iteration counts of the last frame (a load-independent cost measure for benchmarks)."""
        if getattr(self, "row_work", None) is None or len(self.row_work) != H:
            self.row_work = np.zeros(H, np.int64)
        return self.row_work

    def _row_order(self, H):
        """Interleaved rows for the kernel's threads (any permutation is correct; this one balances the load).
        The thread count is read once per frame height: numba.get_num_threads() costs ~15 us a call."""
        if getattr(self, "_row_order_h", None) != H:
            self._row_order_h, self._row_order_arr = H, row_order(H, numba.get_num_threads())
        return self._row_order_arr

    def _max_y(self):
        return self.world.max_y + 1

    def _entity_boxes(self, eye, W, H):
        recs = []
        fwd = self.player.look()
        ex, ey, ez = float(eye[0]), float(eye[1]), float(eye[2])
        for e in self.entities:
            vx, vy, vz = e.body.pos[0] - ex, e.body.pos[1] - ey, e.body.pos[2] - ez
            if max(abs(vx), abs(vy), abs(vz)) > 56 or vx * fwd[0] + vy * fwd[1] + vz * fwd[2] < -3.0:
                continue                                   # beyond the fog or behind the camera
            recs.extend(e.boxes())
        if not recs:
            return np.zeros((0, 16), np.float32), np.zeros((1, 4), np.int64)
        ents = np.array(recs, np.float32)
        # screen rectangles from the 8 corners of each box
        sgn = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], np.float64)
        c, s = np.cos(ents[:, 6]), np.sin(ents[:, 6])
        lx = sgn[None, :, 0] * ents[:, None, 3]
        ly = sgn[None, :, 1] * ents[:, None, 4]
        lz = sgn[None, :, 2] * ents[:, None, 5]
        wx = ents[:, None, 0] + c[:, None] * lx - s[:, None] * lz
        wy = ents[:, None, 1] + ly
        wz = ents[:, None, 2] + s[:, None] * lx + c[:, None] * lz
        pts = np.stack([wx, wy, wz], -1).reshape(-1, 3)
        p = self.player
        pix, front = self.camera.project(eye, p.yaw, p.pitch, pts, W, H)
        pix = pix.reshape(len(ents), 8, 2)
        front = front.reshape(len(ents), 8)
        rects = np.empty((len(ents), 4), np.int64)
        rects[:, 0] = np.floor(pix[..., 0].min(1)) - 1
        rects[:, 1] = np.floor(pix[..., 1].min(1)) - 1
        rects[:, 2] = np.ceil(pix[..., 0].max(1)) + 1
        rects[:, 3] = np.ceil(pix[..., 1].max(1)) + 1
        partial = ~front.all(1)
        rects[partial] = (0, 0, W, H)
        behind = ~front.any(1)
        rects[behind] = (1, 1, -1, -1)
        return ents, rects

    def _draw_leads(self, out, eye, W, H):
        p = self.player
        pts = [e.pos + np.array([0, e.body.height * 0.8, 0]) for e in self.entities
               if isinstance(e, Mob) and e.leashed_to == "player"]
        if not pts:
            return
        pix, front = self.camera.project(eye, p.yaw, p.pitch, np.array(pts), W, H)
        hand = (int(W * 0.78), H)
        for (x, y), f in zip(pix, front):
            if f:
                cv2.line(out, hand, (int(x), int(y)), (120, 85, 50), max(1, W // 320), cv2.LINE_AA)


def agent_view(pov: np.ndarray, size=(128, 128)) -> np.ndarray:
    """VPT's resize of a frame for the agent: cv2 INTER_LINEAR to ``size`` = (width, height)."""
    return cv2.resize(pov, tuple(size), interpolation=cv2.INTER_LINEAR)


def make_env(task_id: str | None = None, seed: int = 0, render_size=(640, 360), **kw) -> SimEnv:
    """Build the env for a SkillForge task id (see ``evalapp.sim.tasks.TASKS``) or free play (None).

    ``render_size`` = (width, height) of ``obs["pov"]``; (128, 128) is the fast path that renders the
    agent's 128x128 view directly (same 16:9 camera, as if the 640x360 frame had been resized).
    """
    task = None
    if task_id is not None:
        from .tasks import get_task
        task = get_task(task_id)
    env = SimEnv(task, seed=seed, render_size=render_size, **kw)
    return env
