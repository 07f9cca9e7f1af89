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
from typing import TYPE_CHECKING

import cv2
import numpy as np

from . import fluids, screens
from .clock import Clock
from .controls import Controls
from .observation import observe, step_info
from .player import Player
from .raycast import ray_block, ray_entity
from .spawner import Spawner
from .view import View
from .vitals import Vitals
from .generate import generate

if TYPE_CHECKING:
    from .entities import Entity, ItemEntity, Mob
    from .items import ItemStack
    from .tasks.base import Task

BLOCK_REACH = 4.5
ENTITY_REACH = 3.0


class SimEnv:
    """One episode at a time of one task (or free play in a biome when ``task`` is None).

    The env composes the episode's collaborators, each owning its part of the state: :class:`Controls`
    (the last step's buttons), :class:`Clock` (steps, game time, sleep), :class:`Vitals` (damage, air,
    regeneration), :class:`Spawner` (the entities; items picked up), :class:`View` (the frame); the
    liquids and fires waiting to tick are ``liquid_queue`` and ``fire`` (see :mod:`fluids`).
    """

    metadata = {"render_fps": 20}

    def __init__(self, task: Task | None = None, seed: int = 0, render_size: tuple[int, int] = (640, 360),
                 max_steps: int | None = None,
                 biome: str = "plains", fov: float = 70.0, hud: bool = True, scene_scale: float | None = None):
        self.view = View(render_size, fov, hud, scene_scale)
        self.task = task
        self.biome = task.precondition.biome if task is not None else biome
        self.seed = int(seed)
        self.max_steps = int(max_steps if max_steps is not None else (task.max_steps if task else 600))
        self.world = None
        self.player = None
        self.entities: list = []
        self.events: list[str] = []
        self.scorer = None
        self.clock = None
        self.rng = np.random.default_rng(self.seed)

    # ------------------------------------------------------------------ gymnasium API
    def reset(self, seed: int | None = None, options: dict | None = None) -> tuple[dict, dict]:
        if seed is not None:
            self.seed = int(seed)
        self.rng = np.random.default_rng([self.seed, 7])
        self.world = generate(self.biome, self.seed)
        self.player = Player(self.world.spawn, self.world.spawn_yaw)
        self.entities = []
        self.events = []
        self.fire = {}                     # (x, y, z) -> age in ticks
        self.liquid_queue = {}             # (x, y, z) -> tick when it next flows
        self.controls = Controls()
        self.clock = Clock(self.world, self.player, self.emit)
        self.vitals = Vitals(self.player, self.world, self.emit)
        self.spawner = Spawner(self.entities, self.rng, self.world, self.player, self.emit)
        if self.task is not None:
            self.task.setup(self, np.random.default_rng([self.seed, 11]))
            self.scorer = self.task.new_scorer()
        self.world.changes.clear()
        self.start_pos = self.player.pos.copy()
        return self._obs(), self._info()

    def step(self, action: dict) -> tuple[dict, float, bool, bool, dict]:
        if self.world is None:
            raise RuntimeError("call reset() before step()")
        inp = self.controls.decode(action)
        self.events = []
        self.controls.apply(self, inp)
        self.spawner.update(self)
        self.spawner.pickup()
        fluids.world_tick(self)
        screens.world_tick(self)
        self.clock.tick(self.vitals)
        reward = 0.0
        if self.scorer is not None:
            before = self.scorer.level
            self.scorer.update(self, self.events)
            reward = float(self.scorer.level - before)
        truncated = self.steps >= self.max_steps
        return self._obs(), reward, False, truncated, self._info()

    def close(self) -> None:
        pass

    @property
    def steps(self) -> int:
        return self.clock.steps if self.clock is not None else 0

    # ------------------------------------------------------------------ what the world's code calls
    def emit(self, event: str) -> None:
        self.events.append(event)

    def player_hurt(self, amount: float, source: str, attacker: Mob | None = None) -> bool:
        """Damage the player (armour, shield blocking, invulnerability ticks). True if damage was taken."""
        return self.vitals.hurt(amount, source, attacker)

    def spawn(self, entity: Entity) -> Entity:
        return self.spawner.spawn(entity)

    def spawn_item(self, stack: ItemStack, pos: np.ndarray, vel: np.ndarray | None = None,
                   pickup_delay: int = 10) -> ItemEntity:
        return self.spawner.spawn_item(stack, pos, vel, pickup_delay)

    def spawn_mob(self, kind: str, pos: np.ndarray, yaw: float = 0.0, **kw) -> Mob:
        return self.spawner.spawn_mob(kind, pos, yaw, **kw)

    def spawn_mob_around(self, kind: str, where: str, rng: np.random.Generator) -> Mob:
        """Place a mob on free ground near the player ("near": 3-8 blocks all around; "front": ahead)."""
        return self.spawner.spawn_mob_around(kind, where, rng)

    def target(self) -> tuple:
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

    # ------------------------------------------------------------------ observations and frames
    def _obs(self):
        return observe(self.render(), self.player, self.world)

    def _info(self):
        return step_info(self.events, self.steps, self.world, self.task, self.scorer, screens.gui_info(self))

    def render(self, size: tuple[int, int] | None = None) -> np.ndarray:
        """The first-person frame (H, W, 3) uint8 at ``size`` = (width, height) (default render_size)."""
        return self.view.frame(self.world, self.player, self.entities, self.target(), size)

    @property
    def render_size(self) -> tuple[int, int]:
        return self.view.render_size

    @property
    def hud_enabled(self) -> bool:
        return self.view.hud_enabled

    @hud_enabled.setter
    def hud_enabled(self, on: bool) -> None:
        self.view.hud_enabled = on

    @property
    def row_work(self) -> np.ndarray | None:
        """Per-row DDA iteration counts of the last frame (a load-independent cost measure for benchmarks)."""
        return self.view.row_work


def agent_view(pov: np.ndarray, size: tuple[int, int] = (128, 128)) -> np.ndarray:
    """VPT's resize of a frame for the agent: cv2 INTER_LINEAR to ``size`` = (width, height)."""
    return cv2.resize(pov, tuple(size), interpolation=cv2.INTER_LINEAR)


START_KINDS = ("task", "group")


def make_env(task_id: str | None = None, seed: int = 0, render_size: tuple[int, int] = (640, 360),
             start: str = "task", **kw) -> SimEnv:
    """Build the env for a SkillForge task id (see ``evalapp.sim.tasks.TASKS``) or free play (None).

    ``render_size`` = (width, height) of ``obs["pov"]``; (128, 128) is the fast path that renders the
    agent's 128x128 view directly (same 16:9 camera, as if the 640x360 frame had been resized).
    ``start`` = "task": the task's own precondition (the paper's; reference videos are recorded there) or
    "group": its group's shared start (evalapp/sim/tasks/groups.py), where the arena's rollouts play it.
    """
    if start not in START_KINDS:
        raise ValueError(f"unknown start {start!r}; starts: {', '.join(START_KINDS)}")
    task = None
    if task_id is not None:
        from .tasks import get_task
        task = get_task(task_id)
        if start == "group":
            from .tasks.groups import group_start_task
            task = group_start_task(task_id)
    env = SimEnv(task, seed=seed, render_size=render_size, **kw)
    return env
