"""The tool, survive, build_obsidian and build_snow_golems tasks of the embedded world.

Default suite (about 1-2 minutes on 2 cores): per task, the precondition a player would see, the
scripted expert reaching the top rubric level on 3 seeds, and a random policy scoring lower on
average; the scorers' ladders on hand-fed events. The full check (10 seeds x 600 steps, expert at
the top in >= 8 of 10, random mean below the expert's, a table printed) is
``pytest -m slow tests/sim/test_tasks_tool_survive.py -s``.
"""
from __future__ import annotations

from types import SimpleNamespace

import numba
import numpy as np
import pytest

from evalapp.sim.actions import noop
from evalapp.sim.entities import Mob
from evalapp.sim.env import make_env
from evalapp.sim.experts import EXPERTS
from evalapp.agents.episodes import play
from evalapp.sim.tasks import TASKS
from tests.helpers.sim import BUILD_TASKS as BUILD, SURVIVE_TASKS as SURVIVE, TOOL_TASKS as TOOL

MINE = TOOL + SURVIVE + BUILD
SIZE = (8, 8)                  # the smallest frame the env renders: the tests read state, not pixels


@pytest.fixture(scope="module", autouse=True)
def one_numba_thread():
    """The renderer's parallel kernel only fights for the 2 cores at this frame size."""
    old = numba.get_num_threads()
    numba.set_num_threads(1)
    yield
    numba.set_num_threads(old)


def run_episode(task_id: str, seed: int, policy: str, steps: int = 600) -> dict:
    """One episode through ``evalapp.agents.episodes`` (what ``evalapp sim record`` runs): the scripted
    expert stops at the top rung (the level only goes up), the random baseline plays on."""
    ep = play(task_id, "scripted" if policy == "expert" else "random", seed=seed, steps=steps,
              render_size=SIZE, until_top=policy == "expert")
    return {"level": ep.level, "max_level": ep.max_level, "success": ep.success, "steps": ep.steps}


# ------------------------------------------------------------------------------------ registration
def test_every_task_has_a_scorer_and_an_expert():
    for t in MINE:
        assert t in TASKS, t
        assert t in EXPERTS, t
        assert TASKS[t].max_level == len(TASKS[t].rubric) - 1 >= 1


# ------------------------------------------------------------------------------------ preconditions
def _check_precondition(env, task_id):
    p, inv, w = env.player, env.player.inventory, env.world
    mobs = [e.kind for e in env.entities if isinstance(e, Mob)]
    hand = inv.mainhand.item if inv.mainhand is not None else None
    off = inv.offhand.item if inv.offhand is not None else None
    hot = [s.item if s is not None else None for s in inv.slots[:9]]
    assert w.biome == ("forest" if task_id == "set_fires" else "plains")
    expect_hand = {"use_bow": "bow", "set_fires": "flint_and_steel", "lead_animals": "lead",
                   "carve_pumpkins": "shears", "use_trident": "trident", "hunt_animals": "iron_sword",
                   "combat_enemies": "diamond_sword", "use_shield": "shield", "plant_wheats": "iron_hoe",
                   "sleep_on_the_bed": "white_bed", "build_obsidian": "water_bucket",
                   "build_snow_golems": "snow_block"}[task_id]
    assert hand == expect_hand
    if task_id == "use_bow":
        assert inv.total("arrow") == 64
    if task_id == "use_trident":
        assert inv.mainhand.tags.get("riptide", 0) >= 1 and w.raining
    else:
        assert not w.raining
    if task_id == "carve_pumpkins":
        assert "pumpkin" in hot
    if task_id == "plant_wheats":
        assert off == "wheat_seeds" and inv.offhand.count == 64
    if task_id in ("combat_enemies", "use_shield"):
        assert all(s is not None and s.item.startswith("diamond_") for s in inv.armor.values())
    if task_id in ("lead_animals", "hunt_animals"):
        assert sorted(mobs) == ["cow"] * 5 + ["sheep"] * 5
        assert all(np.linalg.norm(e.pos - p.pos) < 9 for e in env.entities)
    if task_id in ("combat_enemies", "use_shield"):
        kind = "spider" if task_id == "combat_enemies" else "zombie"
        assert mobs == [kind] * 3
        look = p.look()
        for e in env.entities:                       # "in front of the player"
            d = e.pos - p.pos
            assert d[0] * look[0] + d[2] * look[2] > 0
    if task_id == "sleep_on_the_bed":
        assert w.is_night()
    if task_id == "build_obsidian":
        assert hot.count("water_bucket") == 2 and hot.count("lava_bucket") == 2
    if task_id == "build_snow_golems":
        assert hot.count("snow_block") == 2 and hot.count("carved_pumpkin") == 2


# ------------------------------------------------------------------------------------ expert vs random
@pytest.mark.parametrize("task_id", MINE)
def test_expert_reaches_top_and_beats_random(task_id):
    env = make_env(task_id, seed=0, render_size=SIZE)
    env.reset(seed=0)
    _check_precondition(env, task_id)
    expert = [run_episode(task_id, s, "expert") for s in range(3)]
    top = sum(r["level"] == r["max_level"] for r in expert)
    assert top >= 2, f"{task_id}: expert at the top in {top}/3: {expert}"
    assert all(r["success"] == (r["level"] == r["max_level"]) for r in expert)
    rand = [run_episode(task_id, s, "random", steps=400) for s in range(2)]
    e_mean = np.mean([r["level"] for r in expert])
    r_mean = np.mean([r["level"] for r in rand])
    assert r_mean < e_mean, f"{task_id}: random mean {r_mean} vs expert {e_mean}"


@pytest.mark.slow
@pytest.mark.parametrize("task_id", MINE)
def test_full_expert_and_random_over_10_seeds(task_id):
    """Prints one row of the measured table per task (run with -s)."""
    ex = [run_episode(task_id, s, "expert") for s in range(10)]
    rd = [run_episode(task_id, s, "random") for s in range(10)]
    top = sum(r["level"] == r["max_level"] for r in ex)
    succ = sum(r["success"] for r in ex)
    em, rm = np.mean([r["level"] for r in ex]), np.mean([r["level"] for r in rd])
    print(f"\nROW {task_id:<18} expert_top={top}/10 expert_success={succ}/10 expert_mean={em:.2f} "
          f"random_mean={rm:.2f} max_level={ex[0]['max_level']} expert_steps={np.mean([r['steps'] for r in ex]):.0f}",
          flush=True)
    assert top >= 8, f"{task_id}: expert at the top in only {top}/10"
    assert rm < em, f"{task_id}: random mean {rm} not below expert {em}"


# ------------------------------------------------------------------------------------ scorer ladders
def _scorer(task_id):
    return TASKS[task_id].new_scorer()


@pytest.fixture(scope="module")
def trident_env():
    env = make_env("use_trident", seed=0, render_size=SIZE)
    env.reset()
    return env


def test_bow_needs_a_full_charge_for_success():
    s = _scorer("use_bow")
    s.update(None, ["use_item:bow"])
    assert s.level == 0
    s.update(None, ["shoot_arrow:0.52"])
    assert (s.level, s.success) == (1, False)
    s.update(None, ["shoot_arrow:1.00"])
    assert (s.level, s.success) == (2, True)


def test_bow_full_charge_comes_from_holding_use_a_second():
    env = make_env("use_bow", seed=0, render_size=SIZE)
    env.reset()
    for _ in range(8):                     # a short draw: an arrow, not a charged one
        env.step({"use": 1})
    _o, _r, _t, _tr, info = env.step(noop())
    assert info["level"] == 1 and not info["success"]
    for _ in range(22):
        env.step({"use": 1})
    _o, _r, _t, _tr, info = env.step(noop())
    assert info["level"] == 2 and info["success"]


def test_trident_levels_follow_the_draw(trident_env):
    env = trident_env
    s = _scorer("use_trident")
    s.update(env, ["mine_block:grass_block"])
    assert s.level == 1
    env.player.using, env.player.use_ticks = "trident", 12
    s.update(env, [])
    env.player.using, env.player.use_ticks = None, 0
    s.update(env, ["use_item:trident", "riptide:3"])                    # a short draw
    assert (s.level, s.success) == (2, False)
    env.player.using, env.player.use_ticks = "trident", 24
    s.update(env, [])
    env.player.using, env.player.use_ticks = None, 0
    s.update(env, ["use_item:trident", "riptide:3"])
    assert (s.level, s.success) == (3, True)


def test_trident_riptide_needs_the_rain(trident_env):
    env = trident_env
    env.reset()
    env.world.raining = False
    for _ in range(25):
        env.step({"use": 1})
    _o, _r, _t, _tr, info = env.step(noop())
    assert not any(e.startswith("riptide") for e in info["events"]) and info["level"] < 2


def test_obsidian_and_golem_need_the_players_own_pouring_and_placing():
    s = _scorer("build_obsidian")
    s.update(None, ["form_block:obsidian"])
    assert s.level == 0
    s.update(None, ["empty_bucket:lava"])
    assert s.level == 1
    s.update(None, ["empty_bucket:lava", "form_block:cobblestone"])
    assert s.level == 1
    s.update(None, ["empty_bucket:water"])
    assert s.level == 2 and not s.success
    s.update(None, ["form_block:obsidian"])
    assert (s.level, s.success) == (3, True)
    g = _scorer("build_snow_golems")
    g.update(None, ["summon:snow_golem"])
    assert g.level == 0
    g.update(None, ["place_block:snow_block", "place_block:snow_block"])
    assert g.level == 1
    g.update(None, ["place_block:carved_pumpkin"])
    assert g.level == 2 and not g.success
    g.update(None, ["summon:snow_golem", "build:snow_golem"])
    assert (g.level, g.success) == (3, True)


def test_fire_goes_wild_only_on_trees_the_player_set_alight():
    env = SimpleNamespace(fire={})
    s = _scorer("set_fires")
    s.update(env, ["mine_block:oak_log"])               # attacking the tree is the bottom rung
    assert s.level == 0
    s.update(env, ["use_item:flint_and_steel", "place_block:fire", "ignite:grass_block"])
    assert (s.level, s.success) == (1, False)
    s.update(env, ["burn_block:oak_log"] * 6)           # a grass fire that spread: not "wild" yet
    assert s.level == 1
    s.update(env, ["place_block:fire", "ignite:oak_log", "place_block:fire", "ignite:birch_log"])
    assert s.level == 1
    s.update(env, ["place_block:fire", "ignite:oak_leaves"])
    assert (s.level, s.success) == (2, True)


def test_sleep_success_needs_the_night_spent_in_the_placed_bed():
    s = _scorer("sleep_on_the_bed")
    s.update(None, ["sleep", "skip_night"])            # someone else's bed: not this task
    assert s.level == 0
    s.update(None, ["place_block:white_bed"])
    assert s.level == 1
    s.update(None, ["sleep"])
    assert s.level == 2 and not s.success
    s.update(None, ["wake_up", "skip_night"])
    assert s.success


def test_hurt_then_kill_ladders_count_only_their_mobs():
    h = _scorer("hunt_animals")
    h.update(None, ["hurt_entity:zombie", "kill_entity:spider"])
    assert h.level == 0
    h.update(None, ["hurt_entity:cow"])
    assert h.level == 1
    h.update(None, ["kill_entity:sheep"])
    assert (h.level, h.success) == (2, True)
    c = _scorer("combat_enemies")
    c.update(None, ["kill_entity:cow"])
    assert c.level == 0
    c.update(None, ["hurt_entity:spider"])
    assert c.level == 1 and not c.success


def test_shield_counts_blocked_hits_only():
    s = _scorer("use_shield")
    s.update(None, ["use_item:shield", "damage_taken:zombie"])
    assert s.level == 0 and s.state["hits_taken"] == 1
    s.update(None, ["block_damage:zombie"])
    assert (s.level, s.success) == (1, True)


def test_plant_and_lead_and_carve_ladders():
    p = _scorer("plant_wheats")
    p.update(None, ["use_item:iron_hoe", "till_block:grass_block"])
    assert p.level == 1
    p.update(None, ["place_block:wheat"])
    assert (p.level, p.success) == (2, True)
    lead = _scorer("lead_animals")
    lead.update(None, ["use_item:lead"])
    assert lead.level == 0
    lead.update(None, ["lead_entity:cow"])
    assert (lead.level, lead.success) == (1, True)
    c = _scorer("carve_pumpkins")
    c.update(None, ["pickup:carved_pumpkin"])          # not carved by the player
    assert c.level == 0
    c.update(None, ["place_block:pumpkin"])
    c.update(None, ["carve_block:pumpkin"])
    assert c.level == 2
    c.update(None, ["pickup:carved_pumpkin"])
    assert (c.level, c.success) == (3, True)
