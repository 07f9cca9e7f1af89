"""The six tasks that need screens: preconditions, rubric ladders, experts that act only through the agent's
action space, and (slow) expert vs random over seeds 0-9: ``pytest -m slow tests/sim/test_tasks_screens.py -s``."""
from __future__ import annotations

import numpy as np
import pytest

from evalapp.sim.actions import KEYS
from evalapp.sim.env import make_env
from evalapp.sim.experts import make_expert
from evalapp.agents.episodes import play
from evalapp.sim.tasks import TASKS
from tests.helpers.sim import (BUILD_TASKS, COLLECT_EXPLORE_BUILD_TASKS, EXAMPLE_TASKS, SCREEN_TASKS, SURVIVE_TASKS,
                               TOOL_TASKS)

SIZE = (8, 8)                  # the tests read state, not pixels


def test_preconditions_as_the_paper_writes_them():
    hands = {"craft_the_crafting_table": None, "craft_ladders": "crafting_table", "enchant_sword": "enchanting_table",
             "smelt_food": "furnace", "cut_stone": "stonecutter", "explore_the_treasure": None}
    totals = {"craft_the_crafting_table": {"oak_planks": 64}, "craft_ladders": {"oak_planks": 64},
              "enchant_sword": {"diamond_sword": 3, "lapis_lazuli": 192}, "smelt_food": {"mutton": 192, "coal": 192},
              "cut_stone": {"stone": 384}, "explore_the_treasure": {}}
    for t in SCREEN_TASKS:
        env = make_env(t, seed=1, render_size=SIZE)
        env.reset()
        inv = env.player.inventory
        assert (inv.mainhand.item if inv.mainhand else None) == hands[t], t
        assert all(inv.total(k) == v for k, v in totals[t].items()), t
        assert env.world.biome == ("village" if t == "explore_the_treasure" else "plains")
        assert TASKS[t].max_level == len(TASKS[t].rubric) - 1
    env = make_env("explore_the_treasure", seed=1, render_size=SIZE)
    env.reset()
    chest = env.world.block_entities[env.world.landmarks["house_chest"]]
    assert chest.count("diamond") > 0 and env.world.name(*env.world.landmarks["house_door"]) == "oak_door_lower"


class Recorder:
    """Wraps an expert and checks that every action it sends is a plain MineRL action dict."""

    def __init__(self, task):
        self.inner = make_expert(task)

    def reset(self, env):
        self.inner.reset(env)

    def __call__(self, obs, env):
        a = self.inner(obs, env)
        assert set(a) <= set(KEYS)
        cam = np.asarray(a["camera"], float)
        assert cam.shape == (2,) and np.all(np.abs(cam) <= 12.0)
        return a


def run(task, seed, policy="expert", steps=600):
    env = make_env(task, seed=seed, render_size=SIZE, max_steps=steps)
    obs, info = env.reset()
    if policy == "expert":
        pol = Recorder(task)
        pol.reset(env)
    levels, events = [], []
    for _ in range(steps):
        obs, _, _, trunc, info = env.step(pol(obs, env))
        levels.append(info["level"])
        events += info["events"]
        if trunc:
            break
    return info, levels, events


@pytest.mark.parametrize("task", SCREEN_TASKS)
def test_expert_climbs_the_whole_ladder_through_the_screen(task):
    info, levels, events = run(task, 0)
    assert info["level"] == info["max_level"] and info["success"], (task, info["level"])
    assert levels == sorted(levels)                          # levels only go up
    assert len(set(levels)) >= 3                             # and it climbed rung by rung
    assert any(e.startswith("gui_click:") for e in events)   # by clicking, not by a shortcut


def test_the_scorers_read_the_screen_events():
    env = make_env("smelt_food", seed=0, render_size=SIZE)
    env.reset()
    sc = TASKS["smelt_food"].new_scorer()
    sc.update(env, ["open_screen:furnace"])
    assert sc.level == 1 and not sc.success
    sc.update(env, ["smelt_item:cooked_mutton"])
    assert sc.level == 4
    sc = TASKS["craft_the_crafting_table"].new_scorer()
    sc.update(env, ["click_button:recipe_book"])
    sc.update(env, ["put_item:inventory:oak_planks"])
    assert sc.level == 1
    sc.update(env, ["put_item:inventory:crafting_table"])
    assert sc.level == 3 and sc.success
    sc = TASKS["cut_stone"].new_scorer()
    sc.update(env, ["select_recipe:stone_slab", "put_item:inventory:stone"])
    assert sc.level == 3 and not sc.success


def test_the_per_task_slow_checks_together_cover_all_30_tasks():
    groups = [EXAMPLE_TASKS, COLLECT_EXPLORE_BUILD_TASKS, TOOL_TASKS, SURVIVE_TASKS, BUILD_TASKS, SCREEN_TASKS]
    assert sorted(t for g in groups for t in g) == sorted(TASKS) and len(TASKS) == 30


def test_random_opens_screens_and_leaves_them_again():
    """The random baseline presses inventory and ESC now and then (evalapp/agents/policies.py), so the crafting table its
    right click opens does not hold it for the rest of the episode."""
    ep = play("craft_ladders", "random", seed=0, steps=200, render_size=SIZE)
    seen = [e for step in ep.events for e in step if e.startswith(("open_screen:", "close_screen:"))]
    assert seen[:2] == ["open_screen:inventory", "close_screen:inventory"], seen
    assert "open_screen:crafting_table" in seen and "close_screen:crafting_table" in seen, seen


@pytest.mark.slow
@pytest.mark.parametrize("task", SCREEN_TASKS)
def test_full_expert_and_random_over_10_seeds(task):
    ex = [play(task, "scripted", seed=s, steps=600, render_size=SIZE) for s in range(10)]
    rd = [play(task, "random", seed=s, steps=600, render_size=SIZE) for s in range(10)]
    top = sum(r.level == r.max_level for r in ex)
    em, rm = np.mean([r.level for r in ex]), np.mean([r.level for r in rd])
    print(f"\nROW {task:<26} expert_top={top}/10 expert_mean={em:.2f} random_mean={rm:.2f} "
          f"max_level={ex[0].max_level} expert_steps={np.mean([r.steps for r in ex]):.0f}", flush=True)
    assert top >= 8, f"{task}: expert at the top in only {top}/10"
    assert rm < em
