"""Tasks collect_grass, collect_seagrass, collect_wool, run_and_explore, climb_the_mountain,
mine_horizontally, travel_by_boat, build_pillar, dig_three_down_and_fill_one_up, build_gate:
preconditions, rubric scorers (staged by hand), and the scripted experts against a random policy.

The default suite plays 3 seeds per expert (stopping at the top level) and one 600-step random
episode per task. The full check (10 seeds x 600 steps, expert and random) is marked slow:
    .venv/bin/pytest tests/sim/test_tasks_collect_explore_build.py -m slow -q
"""
from __future__ import annotations

import numpy as np
import pytest

from evalapp.sim import make_env, noop
from evalapp.sim.experts import angles_to, make_expert
from evalapp.sim.experts.build import aim_for_cell
from evalapp.sim.items import ItemStack
from evalapp.sim.tasks import get_task
from evalapp.sim.tasks.build import find_gate
from tests.helpers.sim import COLLECT_EXPLORE_BUILD_TASKS as TASK_IDS

SMALL = (32, 18)            # the scorers read state, not pixels: render as little as the env allows


def random_action(rng: np.random.Generator) -> dict:
    """The random policy: every MineRL button pressed with probability 1/2 (except ESC and inventory,
    whose screens would freeze the player), the camera turning N(0, 10 deg) on each axis."""
    a = noop()
    for k in a:
        if k not in ("camera", "ESC", "inventory"):
            a[k] = int(rng.random() < 0.5)
    a["camera"] = np.clip(rng.normal(0, 10, 2), -180, 180)
    return a


def play(task_id: str, seed: int, policy: str, steps: int = 600, stop_at_top: bool = True) -> dict:
    """One episode; returns {"level", "max_level", "success", "steps"}."""
    env = make_env(task_id, seed=seed, render_size=SMALL)
    obs, info = env.reset()
    expert = make_expert(task_id) if policy == "scripted" else None
    if expert is not None:
        expert.reset(env)
    rng = np.random.default_rng([seed, 99])
    n = 0
    for _ in range(steps):
        n += 1
        a = expert(obs, env) if expert is not None else random_action(rng)
        obs, _, _, _, info = env.step(a)
        if stop_at_top and info["level"] == info["max_level"]:
            break
    return {"level": info["level"], "max_level": info["max_level"], "success": info["success"], "steps": n}


# --------------------------------------------------------------------------------------- preconditions
def test_preconditions_follow_the_paper():
    env = make_env("collect_wool", seed=0, render_size=SMALL)
    obs, _ = env.reset()
    assert obs["equipped_items"]["mainhand"]["type"] == "shears"
    assert obs["equipped_items"]["offhand"]["type"] == "blue_dye"
    sheep = [e for e in env.entities if e.kind == "sheep"]
    assert len(sheep) == 5 and all(np.linalg.norm(s.pos - env.player.pos) < 9 for s in sheep)
    for tid, biome, hand in (("mine_horizontally", "cave", "iron_pickaxe"), ("travel_by_boat", "sea", "oak_boat"),
                             ("build_pillar", "plains", "dirt"), ("build_gate", "plains", "oak_planks"),
                             ("climb_the_mountain", "stone_shore", "air"), ("collect_seagrass", "sea", "air")):
        env = make_env(tid, seed=1, render_size=SMALL)
        obs, _ = env.reset()
        assert obs["location_stats"]["biome"] == biome, tid
        assert obs["equipped_items"]["mainhand"]["type"] == hand, tid


# ------------------------------------------------------------------------------ scorers, staged by hand
def test_wool_shearing_before_dyeing_is_not_the_top_level():
    env = make_env("collect_wool", seed=0, render_size=SMALL)
    env.reset()
    sheep = [e for e in env.entities if e.kind == "sheep"]
    sheep[0].sheared = True                       # sheared without dye
    env.step(noop())
    assert env.scorer.level == 2 and not env.scorer.success
    sheep[1].color, sheep[1].dyed = "blue", True  # dyed first ...
    env.step(noop())
    sheep[1].sheared = True                       # ... then sheared
    env.step(noop())
    assert env.scorer.level == 3 and env.scorer.success


def test_run_and_explore_counts_horizontal_distance_from_the_spawn():
    env = make_env("run_and_explore", seed=0, render_size=SMALL)
    env.reset()
    env.player.body.pos[0] += 30.0
    env.step(noop())
    assert env.scorer.level == 0
    env.player.body.pos[2] += 60.0
    env.step(noop())
    assert env.scorer.level == 1 and env.scorer.success


def test_dig_three_fill_one_needs_the_digging_first():
    """Sealing a hole that the player did not dig (the paper's order) does not count."""
    env = make_env("dig_three_down_and_fill_one_up", seed=0, render_size=SMALL)
    env.reset()
    p = env.player
    x, y, z = (int(np.floor(v)) for v in p.pos)
    for k in range(1, 4):                       # a hole made by the world, not the player
        env.world.set(x, y - k, z, "air")
    p.body.pos[1] = y - 3
    p.inventory.slots[0] = ItemStack("dirt", 4)
    env.step(noop())
    found = aim_for_cell(env, (x, y - 1, z))       # a side face of the rim above the head
    assert found is not None
    p.yaw, p.pitch = angles_to(p.eye, found[0])
    env.step({"use": 1})
    assert env.world.name(x, y - 1, z) == "dirt"   # the hole is sealed ...
    assert env.scorer.level < 4 and not env.scorer.success   # ... but nobody dug it


def test_gate_detector_on_hand_built_structures():
    env = make_env("build_gate", seed=0, render_size=SMALL)
    env.reset()
    w = env.world
    x, g, z = (int(np.floor(v)) for v in env.player.pos)       # the flat meadow round the spawn
    x, z = x - 2, z + 3
    pillars = {(x, g, z), (x, g + 1, z), (x + 4, g, z), (x + 4, g + 1, z)}
    lintel = {(x + k, g + 2, z) for k in range(0, 5)}
    for c in pillars | lintel:
        w.set(*c, "oak_planks")
    # clear plants under the lintel: an open archway
    for k in range(1, 4):
        for dy in (0, 1):
            w.set(x + k, g + dy, z, "air")
    assert find_gate(pillars | lintel, w) is not None
    assert find_gate(pillars, w) is None                       # two pillars, no lintel
    w.set(x + 2, g + 1, z, "oak_planks")                       # the opening blocked: a wall, not a gate
    assert find_gate(pillars | lintel | {(x + 2, g + 1, z)}, w) is None


# ------------------------------------------------------------------------------- experts vs random
@pytest.mark.parametrize("task_id", TASK_IDS)
def test_expert_reaches_the_top_and_beats_random(task_id):
    task = get_task(task_id)
    runs = [play(task_id, seed, "scripted") for seed in range(3)]
    top = sum(r["level"] == task.max_level for r in runs)
    assert top >= 2, (task_id, runs)
    assert all(r["success"] == (r["level"] == task.max_level) for r in runs), runs
    rnd = play(task_id, 0, "random", stop_at_top=False)
    assert rnd["level"] < np.mean([r["level"] for r in runs]), (task_id, rnd, runs)


@pytest.mark.slow
@pytest.mark.parametrize("task_id", TASK_IDS)
def test_expert_top_level_in_8_of_10_seeds_and_random_is_lower(task_id):
    task = get_task(task_id)
    ex = [play(task_id, seed, "scripted", stop_at_top=False) for seed in range(10)]
    rnd = [play(task_id, seed, "random", stop_at_top=False) for seed in range(10)]
    assert sum(r["level"] == task.max_level for r in ex) >= 8, ex
    assert np.mean([r["level"] for r in rnd]) < np.mean([r["level"] for r in ex]), (rnd, ex)
