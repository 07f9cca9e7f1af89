"""Staging the embedded world for the engine and render tests (the ``flat`` world is a fixture in tests/sim), and
which slow per-task check covers which task (tests/sim/test_tasks_screens.py checks that together they cover all 30).
"""
from __future__ import annotations

from evalapp.sim.items import ItemStack

EXAMPLE_TASKS = ("collect_dirt", "collect_wood")  # test_env_cli_and_tasks
COLLECT_EXPLORE_BUILD_TASKS = ("collect_grass", "collect_seagrass", "collect_wool", "run_and_explore",
                               "climb_the_mountain", "mine_horizontally", "travel_by_boat", "build_pillar",
                               "dig_three_down_and_fill_one_up", "build_gate")  # test_tasks_collect_explore_build
TOOL_TASKS = ("use_bow", "set_fires", "lead_animals", "carve_pumpkins", "use_trident")  # test_tasks_tool_survive
SURVIVE_TASKS = ("hunt_animals", "combat_enemies", "use_shield", "plant_wheats", "sleep_on_the_bed")  # same
BUILD_TASKS = ("build_obsidian", "build_snow_golems")  # same
SCREEN_TASKS = ("craft_the_crafting_table", "craft_ladders", "enchant_sword", "smelt_food", "cut_stone",
                "explore_the_treasure")  # test_tasks_screens


def give(env, item, count=1, slot=0, **tags):
    env.player.inventory.slots[slot] = ItemStack(item, count, tags=tags)
    env.player.inventory.selected = slot


def run(env, action, n=1):
    """Step ``n`` times with the same action; returns the list of all events and the last info."""
    events, info = [], None
    for _ in range(n):
        _, _, _, _, info = env.step(dict(action))
        events += info["events"]
    return events, info


def look(env, yaw=None, pitch=None):
    if yaw is not None:
        env.player.yaw = float(yaw)
    if pitch is not None:
        env.player.pitch = float(pitch)


def place_player(env, x, y, z, yaw=0.0, pitch=0.0):
    env.player.body.pos[:] = (x, y, z)
    env.player.body.vel[:] = 0
    env.player.yaw, env.player.pitch = float(yaw), float(pitch)
    env.step({})   # settle: gravity pulls, the floor stops it, on_ground becomes true
    env.step({})
