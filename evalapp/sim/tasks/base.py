"""The task interface: a SkillForge task = its registry entry + a precondition + a rubric scorer.

A :class:`Task` is stateless; each episode gets a fresh :class:`Scorer` from ``task.new_scorer()``,
whose ``update(env, events)`` is called by the env after every step and which keeps
``level`` (the highest rung of the rubric ladder reached so far, a 0-based index into the task's
``rubric`` in evalapp/tasks/skillforge.json) and ``success`` (the paper's programmatic rule, where
it gives one). Register a task with ``@register``; modules in this package are discovered
automatically, so adding a task is adding one file.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from ...tasks import REGISTRY_FILE, TaskSpec, load_tasks

if TYPE_CHECKING:
    from ..env import SimEnv
    from ..world import World

SIM_GROUPS = ("collect", "explore", "craft", "tool", "survive", "build")
EXCLUDED: tuple[str, ...] = ()

SPECS: dict[str, TaskSpec] = load_tasks()  # the SkillForge registry (researchers' own files are not simulated)
SIM_TASK_IDS: tuple[str, ...] = tuple(i for i, s in SPECS.items() if s.group in SIM_GROUPS and i not in EXCLUDED)


@dataclass
class MobSpawn:
    """``count`` mobs of ``kind`` placed ``where``: "near" (a ring 3-8 blocks around) or "front"
    (4-8 blocks ahead of the player within +-35 degrees of the view)."""

    kind: str
    count: int
    where: str = "near"       # "near" | "front" | "far" (evalapp/sim/spawner.py)


@dataclass
class Precondition:
    """What the paper's precondition sets up. Items are (name, count) or (name, count, tags)."""

    biome: str = "plains"
    mainhand: tuple | None = None
    offhand: tuple | None = None
    hotbar: list = field(default_factory=list)        # more hotbar slots after the main hand (slot 0)
    inventory: list = field(default_factory=list)     # main inventory slots 9..35
    armor: str | None = None                          # "diamond" | "iron": a full suit
    mobs: list = field(default_factory=list)          # [MobSpawn, ...]
    time: int = 1000                                  # tick of day (1000 morning, 13000 night)
    rain: bool = False
    night_vision: bool = True                         # the paper gave the agent night vision


class Scorer:
    """Per-episode rubric state. Subclasses implement ``update``; ``level`` only ever goes up."""

    def __init__(self, task: "Task"):
        self.task = task
        self.level = 0
        self.success = False
        self.state: dict = {}

    def reach(self, level: int) -> None:
        self.level = max(self.level, min(level, self.task.max_level))

    def update(self, env: SimEnv, events: list[str]) -> None:       # pragma: no cover - interface
        raise NotImplementedError


class Task:
    """A SkillForge task in the embedded world. Subclasses set ``id``, ``precondition`` and ``scorer``."""

    id: str = ""
    precondition: Precondition = Precondition()
    scorer: type = Scorer
    max_steps: int = 600

    def __init__(self):
        if self.id not in SPECS:
            raise ValueError(f"task id {self.id!r} is not in {REGISTRY_FILE.name}")
        self.spec = SPECS[self.id]

    @property
    def max_level(self) -> int:
        return len(self.spec.rubric) - 1

    @property
    def rubric(self) -> tuple[str, ...]:
        return self.spec.rubric

    def new_scorer(self) -> Scorer:
        return self.scorer(self)

    def setup(self, env: SimEnv, rng: np.random.Generator) -> None:
        """Apply the precondition to a freshly generated world (env.world, env.player already exist).
        Override to add more (e.g. place a specific block) and call ``super().setup``."""
        apply_precondition(env, self.precondition, rng)


def apply_precondition(env: SimEnv, pre: Precondition, rng: np.random.Generator) -> None:
    from ..items import MAIN_SLOT0, ItemStack

    inv = env.player.inventory

    def stack(spec: tuple):
        name, count, *rest = spec
        return ItemStack(name, count, tags=dict(rest[0]) if rest else {})

    if pre.mainhand is not None:
        inv.slots[0] = stack(pre.mainhand)
    for i, it in enumerate(pre.hotbar):
        inv.slots[1 + i] = stack(it)
    for i, it in enumerate(pre.inventory):
        inv.slots[MAIN_SLOT0 + i] = stack(it)
    if pre.offhand is not None:
        inv.offhand = stack(pre.offhand)
    if pre.armor:
        for part, slot in (("helmet", "head"), ("chestplate", "chest"), ("leggings", "legs"), ("boots", "feet")):
            inv.armor[slot] = ItemStack(f"{pre.armor}_{part}")
    inv.selected = 0
    env.world.time = pre.time
    env.world.raining = pre.rain
    env.player.night_vision = pre.night_vision
    for m in pre.mobs:
        for _ in range(m.count):
            env.spawn_mob_around(m.kind, m.where, rng)


# ---- registry -------------------------------------------------------------------------------------
TASKS: dict[str, Task] = {}


def finished(info: dict) -> bool:
    """Whether an episode has nothing left to show: the task's top rung and its success (the paper's) are both
    reached. Neither implies the other: smelt_food's success is its rung 3 of 5, and sleep_on_the_bed's top rung
    (lying down) comes before its success (the night skipped)."""
    return int(info.get("level", 0) or 0) >= int(info.get("max_level", 0) or 0) and bool(info.get("success"))


def register(cls: type) -> type:
    """Class decorator: instantiate and add the task to ``TASKS``."""
    inst = cls()
    if inst.id in TASKS:
        raise ValueError(f"task {inst.id!r} registered twice")
    TASKS[inst.id] = inst
    return cls


# ---- helpers scorers share --------------------------------------------------------------------------
def horizontal_distance(a: np.ndarray, b: np.ndarray) -> float:
    return math.hypot(float(a[0]) - float(b[0]), float(a[2]) - float(b[2]))


def log_columns(world: World, pos: np.ndarray, radius: int, below: int = 4, above: int = 8) -> np.ndarray:
    """(n, 2) centres (x + 0.5, z + 0.5), in the player's unwrapped coordinates, of the columns within
    ``radius`` blocks (a square) of ``pos`` that hold a log between ``below`` blocks under and ``above``
    blocks over its feet: the tree trunks around."""
    from ..blocks import BLOCK_LIST

    x0, y0, z0 = (int(math.floor(v)) for v in pos)
    xs = np.arange(x0 - radius, x0 + radius + 1)
    zs = np.arange(z0 - radius, z0 + radius + 1)
    ys = np.arange(max(y0 - below, 0), min(y0 + above, world.sy))
    logs = np.array([b.name.endswith("_log") for b in BLOCK_LIST])
    window = world.blocks[np.ix_(xs & (world.sx - 1), ys, zs & (world.sz - 1))]
    ix, iz = np.nonzero(logs[window].any(axis=1))
    return np.stack([xs[ix] + 0.5, zs[iz] + 0.5], axis=1).astype(np.float64)
