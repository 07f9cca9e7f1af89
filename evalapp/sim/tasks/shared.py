"""The shared start (issue 13): one world family, spawn, inventory and set of animals from which many tasks
can all be done, so that the first frames of an episode do not say which task it is.

Each task's own precondition builds a world for that task (a forest for collect_wood, plains with sheep for
collect_wool, ...), so a policy can tell the task from the frames alone and has no use for its goal. Here every
task of ``SHARED_START_TASKS`` starts from ``SHARED_PRECONDITION``: the ``forest_edge`` biome
(evalapp/sim/worldgen.py), the same hotbar (empty hand selected; the task's tool is one key press away) and the
same animals. With the same world seed, every task's episode starts from the same state.

    from evalapp.sim.env import SimEnv
    env = SimEnv(shared_start_task("collect_wood"), seed=123, render_size=(128, 128))

The task keeps its own rubric and scorer; only where and with what it starts changes.
"""
from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from .base import TASKS, MobSpawn, Precondition, Task, apply_precondition

if TYPE_CHECKING:
    from ..env import SimEnv

SHARED_BIOME = "forest_edge"
# slot 0 (hotbar.1) empty and selected: every episode starts with the empty hand, the task's item is one key away
SHARED_HOTBAR = [("iron_axe", 1), ("iron_sword", 1), ("dirt", 64), ("lead", 64), ("shears", 1),
                 ("flint_and_steel", 1), ("iron_pickaxe", 1), ("wheat_seeds", 64)]
SHARED_PRECONDITION = Precondition(biome=SHARED_BIOME, hotbar=list(SHARED_HOTBAR), offhand=("blue_dye", 64),
                                   mobs=[MobSpawn("sheep", 4), MobSpawn("cow", 4)])
# the tasks whose scripted experts reach a positive level from the shared start (tests/sim/test_shared_start.py)
SHARED_START_TASKS = ("collect_wood", "collect_dirt", "collect_grass", "collect_wool", "hunt_animals",
                      "lead_animals", "build_pillar", "dig_three_down_and_fill_one_up", "run_and_explore",
                      "set_fires")


class SharedStartTask(Task):
    """``base`` (a registered task) with a start shared with other tasks (``SHARED_PRECONDITION`` unless told;
    the group starts of evalapp/sim/tasks/groups.py are the others): same id, rubric, scorer and step limit."""

    def __init__(self, base: Task, precondition: Precondition = SHARED_PRECONDITION):
        self.id = base.id
        self.base = base
        self.precondition = precondition
        self.scorer = base.scorer
        self.max_steps = base.max_steps
        super().__init__()

    @property
    def tool(self) -> str | None:
        """The item the task's own precondition puts in the main hand (None: the empty hand)."""
        mh = self.base.precondition.mainhand
        return None if mh is None else mh[0]

    def setup(self, env: SimEnv, rng: np.random.Generator) -> None:
        apply_precondition(env, self.precondition, rng)


def tool_slot(task_id: str) -> int:
    """The hotbar slot (0-8) of the task's tool in the shared start (0, the empty slot, for the bare hand)."""
    return start_tool_slot(shared_start_task(task_id))


def start_tool_slot(task: SharedStartTask) -> int:
    """The first hotbar slot (0-8) of ``task``'s start that holds its tool (the first empty one for the bare hand)."""
    pre = task.precondition
    slots = [pre.mainhand, *pre.hotbar] + [None] * (8 - len(pre.hotbar))
    held = [None if it is None else it[0] for it in slots]
    return held.index(task.tool)


def shared_start_task(task_id: str) -> SharedStartTask:
    """The shared-start version of ``task_id`` (one of ``SHARED_START_TASKS``)."""
    if task_id not in SHARED_START_TASKS:
        raise ValueError(f"{task_id!r} has no shared start; shared-start tasks: {', '.join(SHARED_START_TASKS)}")
    return SharedStartTask(TASKS[task_id])
