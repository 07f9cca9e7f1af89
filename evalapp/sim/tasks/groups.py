"""The group starts: within each of the six SkillForge groups, every task starts from the same state.

A task's own precondition (the paper's, in its task module) builds a world for that one task: a forest for
collect_wood, the sea for collect_seagrass, a bow in the hand for use_bow. A goal-blind policy can read the task
off the first frame and inventory. Here the five tasks of a group start from one ``Precondition``: the same world
generator and biome, the same structures in reach, the same hotbar, inventory, armour, animals, time and weather,
so that only the goal (the reference video) says which of them to do. The world seed alone decides the world, the
spawn and where the animals stand (evalapp/sim/env.py seeds nothing with the task), so with the same seed the five
tasks' first observations are identical; ``evalapp.research.start_probe`` measures it.

The task keeps its rubric, scorer and step limit. Its own precondition is where its reference videos are
recorded (another biome, as in the paper); its tool, the item that precondition puts in the main hand, is one
hotbar key away in the group start (the empty hand: the first empty slot).

    from evalapp.sim.env import SimEnv
    env = SimEnv(group_start_task("climb_the_mountain"), seed=123, render_size=(128, 128))
"""
from __future__ import annotations

from .base import SPECS, TASKS, MobSpawn, Precondition
from .shared import SharedStartTask

RIPTIDE = ("trident", 1, {"riptide": 3})

# group -> the start of its five tasks. Slot 0 is the main hand; ``hotbar`` fills slots 1..8.
GROUP_STARTS: dict[str, Precondition] = {
    # coast (evalapp/sim/worldgen_groups.py): grass field, a wood on the left, the sea with seagrass ahead
    "collect": Precondition(biome="coast", hotbar=[("iron_axe", 1), ("shears", 1)], offhand=("blue_dye", 64),
                            mobs=[MobSpawn("sheep", 5)]),
    # highlands: the mountain behind, the sea ahead-right, a house with a chest off to the left
    "explore": Precondition(biome="highlands", hotbar=[("iron_pickaxe", 1), ("oak_boat", 1)]),
    # the shared start's field; every craft task's blocks and ingredients at once
    "craft": Precondition(biome="forest_edge",
                          hotbar=[("crafting_table", 1), ("enchanting_table", 1), ("furnace", 1), ("stonecutter", 1)],
                          inventory=[("oak_planks", 64), ("diamond_sword", 1), ("lapis_lazuli", 64), ("mutton", 64),
                                     ("coal", 64), ("stone", 64)]),
    # rain for the riptide trident; shears and pumpkins in slots 1 and 2 as carve_pumpkins' own start has them
    "tool": Precondition(biome="forest_edge", mainhand=("shears", 1),
                         hotbar=[("pumpkin", 64), ("bow", 1), ("flint_and_steel", 1), ("lead", 64), RIPTIDE],
                         inventory=[("arrow", 64)], mobs=[MobSpawn("sheep", 4), MobSpawn("cow", 4)], rain=True),
    # night (a bed works only then) with the monsters far enough ahead for a bed to be slept in after a walk
    "survive": Precondition(biome="forest_edge", armor="diamond", offhand=("wheat_seeds", 64),
                            hotbar=[("iron_sword", 1), ("diamond_sword", 1), ("shield", 1), ("iron_hoe", 1),
                                    ("white_bed", 1)],
                            mobs=[MobSpawn("sheep", 4), MobSpawn("cow", 4), MobSpawn("spider", 3, "far"),
                                  MobSpawn("zombie", 3, "far")], time=13000),
    # build_obsidian's buckets in slots 0-3 as its own start has them; slot 8 is the empty hand
    "build": Precondition(biome="forest_edge", mainhand=("water_bucket", 1),
                          hotbar=[("water_bucket", 1), ("lava_bucket", 1), ("lava_bucket", 1), ("dirt", 64),
                                  ("oak_planks", 64), ("snow_block", 64), ("carved_pumpkin", 64)]),
}


def group_of(task_id: str) -> str:
    return SPECS[task_id].group


def group_tasks(group: str) -> tuple[str, ...]:
    """The ids of the group's tasks, in the registry's order."""
    if group not in GROUP_STARTS:
        raise ValueError(f"unknown group {group!r}; groups: {', '.join(GROUP_STARTS)}")
    return tuple(t for t in TASKS if SPECS[t].group == group)


def group_start_task(task_id: str) -> SharedStartTask:
    """``task_id`` (a registered task) from its group's start."""
    from . import get_task

    base = get_task(task_id)
    return SharedStartTask(base, GROUP_STARTS[group_of(task_id)])
