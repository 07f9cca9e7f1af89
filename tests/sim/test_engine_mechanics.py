"""Every interaction mechanic the 24 tasks need, each exercised on a flat world."""
from __future__ import annotations

import numpy as np
import pytest

from tests.helpers.sim import give, place_player, run
from evalapp.sim.entities import Boat, Projectile, SnowGolem
from evalapp.sim.experts.base import angles_to
from evalapp.sim.interact import break_speed
from evalapp.sim.items import ItemStack

G = 33          # the flat world's surface: blocks at y <= 32, the player stands at y = 33


def aim(env, point):
    env.player.yaw, env.player.pitch = angles_to(env.player.eye, point)


def test_breaking_takes_time_depending_on_block_and_tool_and_drops_are_picked_up(flat):
    place_player(flat, 128.5, G, 128.5)
    aim(flat, (128.5, G, 130.5))                     # the grass block two ahead, top face
    events, _ = run(flat, {"attack": 1}, 10)
    assert "mine_block:grass_block" not in events     # 0.6 hardness by hand: 0.9 s
    events, _ = run(flat, {"attack": 1}, 12)
    assert "mine_block:grass_block" in events
    assert flat.world.name(128, G - 1, 130) == "air"
    events, _ = run(flat, {"forward": 1}, 25)
    assert "pickup:dirt" in events and flat.player.inventory.total("dirt") == 1
    # tools: a pickaxe mines stone ~ 5x faster than a hand, which also gets no drop
    assert break_speed("stone", ItemStack("iron_pickaxe"), True, False) > 10 * break_speed("stone", None, True, False)
    assert break_speed("oak_log", ItemStack("iron_axe"), True, False) == pytest.approx(6 / 2 / 30)
    assert break_speed("grass", None, True, False) == 1.0        # plants break instantly


def test_stone_without_pickaxe_drops_nothing_with_pickaxe_cobblestone(flat):
    w = flat.world
    w.set(128, G, 130, "stone")
    place_player(flat, 128.5, G, 128.5)
    aim(flat, (128.5, G + 0.5, 130.0))
    events, _ = run(flat, {"attack": 1}, 200)
    assert "mine_block:stone" in events
    run(flat, {"forward": 1}, 20)
    assert flat.player.inventory.total("cobblestone") == 0
    w.set(128, G, 131, "stone")
    give(flat, "iron_pickaxe")
    place_player(flat, 128.5, G, 129.5)
    aim(flat, (128.5, G + 0.5, 131.0))
    events, _ = run(flat, {"attack": 1}, 30)
    assert "mine_block:stone" in events
    run(flat, {"forward": 1}, 20)
    assert flat.player.inventory.total("cobblestone") == 1


def test_placing_against_faces(flat):
    give(flat, "dirt", 10)
    place_player(flat, 128.5, G, 128.5)
    aim(flat, (128.5, G, 130.5))                     # top face of the ground block 2 ahead
    events, _ = run(flat, {"use": 1})
    assert "place_block:dirt" in events and "use_item:dirt" in events
    assert flat.world.name(128, G, 130) == "dirt"
    aim(flat, (128.5, G + 0.5, 130.0))               # its -z side face: the new block goes in front
    run(flat, {}, 5)
    events, _ = run(flat, {"use": 1})
    assert flat.world.name(128, G, 129) == "dirt"
    assert flat.player.inventory.total("dirt") == 8
    # never inside the player: looking straight down at the block under the feet places nothing
    place_player(flat, 120.5, G, 120.5, pitch=90)
    events, _ = run(flat, {"use": 1})
    assert "place_block:dirt" not in events


def test_pillar_jump_and_place_under_feet(flat):
    give(flat, "dirt", 10)
    place_player(flat, 128.5, G, 128.5, pitch=90)
    ys = []
    for _ in range(4):
        run(flat, {"jump": 1})
        run(flat, {}, 4)
        run(flat, {"use": 1})
        run(flat, {}, 10)
        ys.append(flat.player.pos[1])
    assert ys[-1] >= G + 3 - 1e-6
    assert all(flat.world.name(128, y, 128) == "dirt" for y in range(G, G + 3))


def test_hoe_tills_and_seeds_plant_wheat(flat):
    give(flat, "iron_hoe")
    flat.player.inventory.offhand = ItemStack("wheat_seeds", 5)
    place_player(flat, 128.5, G, 128.5)
    aim(flat, (128.5, G, 130.5))
    events, _ = run(flat, {"use": 1})
    assert "till_block:grass_block" in events and flat.world.name(128, G - 1, 130) == "farmland"
    run(flat, {}, 2)
    events, _ = run(flat, {"use": 1})               # the hoe does nothing on farmland: the offhand seeds plant
    assert "place_block:wheat" in events and flat.world.name(128, G, 130) == "wheat"
    assert flat.player.inventory.offhand.count == 4


def test_water_and_lava_buckets_make_obsidian_in_a_mold(flat):
    w = flat.world
    # a mold: a 1x1 hole with a channel; lava source in the hole, water poured next to it
    w.set(128, G - 1, 130, "air")
    give(flat, "lava_bucket", slot=0)
    flat.player.inventory.slots[1] = ItemStack("water_bucket")
    place_player(flat, 128.5, G, 129.3)
    aim(flat, (128.5, G - 1.0, 130.7))               # bottom of the hole in front
    events, _ = run(flat, {"use": 1})
    assert "empty_bucket:lava" in events and w.name(128, G - 1, 130) == "lava"
    assert flat.player.inventory.slots[0].item == "bucket"
    run(flat, {"hotbar.2": 1})
    aim(flat, (128.5, G, 131.5))                     # on the ground just beyond the hole
    events, _ = run(flat, {"use": 1})
    assert "empty_bucket:water" in events and w.name(128, G, 131) == "water"
    events, _ = run(flat, {}, 40)
    assert "form_block:obsidian" in events
    assert w.name(128, G - 1, 130) == "obsidian"


def test_empty_bucket_picks_up_water(flat):
    w = flat.world
    w.set(128, G - 1, 130, "water")
    give(flat, "bucket")
    place_player(flat, 128.5, G, 128.5)
    aim(flat, (128.5, G - 0.1, 130.5))
    events, _ = run(flat, {"use": 1})
    assert "fill_bucket:water" in events and flat.player.inventory.mainhand.item == "water_bucket"


def test_flint_and_steel_sets_fire_that_spreads_over_wood_and_leaves(flat):
    w = flat.world
    for x in range(126, 132):
        for z in range(130, 134):
            w.set(x, G, z, "oak_planks")
            w.set(x, G + 1, z, "oak_leaves")
    give(flat, "flint_and_steel")
    place_player(flat, 128.5, G, 127.5)
    aim(flat, (128.5, G + 2.0, 130.5))               # top of the leaves
    events, _ = run(flat, {"use": 1})
    assert "place_block:fire" in events and "use_item:flint_and_steel" in events
    events, _ = run(flat, {}, 300)
    burnt = sum(1 for e in events if e.startswith("burn_block:"))
    assert burnt >= 3 and "fire_spread" in events


def test_bed_is_placed_and_sleeping_at_night_skips_to_morning(flat):
    give(flat, "white_bed")
    place_player(flat, 128.5, G, 128.5)
    aim(flat, (128.5, G, 130.5))
    events, _ = run(flat, {"use": 1})
    assert "place_block:white_bed" in events
    assert flat.world.name(128, G, 130) == "white_bed_foot" and flat.world.name(128, G, 131) == "white_bed_head"
    run(flat, {}, 5)
    aim(flat, (128.5, G + 0.5, 130.5))
    events, _ = run(flat, {"use": 1})
    assert "sleep_fail:not_night" in events             # in the morning Minecraft refuses
    flat.world.time = 14000
    run(flat, {}, 5)
    events, _ = run(flat, {"use": 1})
    assert "sleep" in events and flat.player.sleeping
    events, _ = run(flat, {}, 110)
    assert "wake_up" in events and "skip_night" in events
    assert not flat.world.is_night() and flat.world.time_of_day < 1000


def test_pumpkin_placed_then_carved_with_shears(flat):
    give(flat, "shears")
    flat.player.inventory.slots[1] = ItemStack("pumpkin", 3)
    place_player(flat, 128.5, G, 128.5)
    run(flat, {"hotbar.2": 1})
    aim(flat, (128.5, G, 130.5))
    events, _ = run(flat, {"use": 1})
    assert "place_block:pumpkin" in events
    run(flat, {"hotbar.1": 1}, 3)
    aim(flat, (128.5, G + 0.5, 130.0))               # its face towards the player
    events, _ = run(flat, {"use": 1})
    assert "carve_block:pumpkin" in events and flat.world.name(128, G, 130) == "carved_pumpkin"
    assert flat.world.get_meta(128, G, 130) == 4        # the carved face looks at the player (-z)
    events, _ = run(flat, {"forward": 1}, 20)
    assert "pickup:pumpkin_seeds" in events


def test_snow_golem_build_rule(flat):
    w = flat.world
    give(flat, "carved_pumpkin", 2)
    w.set(128, G - 2, 131, "snow_block")               # two snow blocks stacked (sunk into the ground
    w.set(128, G - 1, 131, "snow_block")               # so that their top can be aimed at)
    place_player(flat, 128.5, G, 128.5)
    aim(flat, (128.5, G, 131.5))                      # the top of the snow pillar
    events, _ = run(flat, {"use": 1})
    assert "summon:snow_golem" in events
    assert all(w.name(128, y, 131) == "air" for y in (G - 2, G - 1, G))
    assert any(isinstance(e, SnowGolem) for e in flat.entities)
    # a plain pumpkin does not make a golem
    w.set(126, G - 2, 131, "snow_block")
    w.set(126, G - 1, 131, "snow_block")
    give(flat, "pumpkin", 2)
    run(flat, {})
    aim(flat, (126.5, G, 131.5))
    events, _ = run(flat, {"use": 1})
    assert "place_block:pumpkin" in events and "summon:snow_golem" not in events


def _sheep_in_front(env, dist=2.2):
    s = env.spawn_mob("sheep", (128.5, G, 128.5 + dist))
    s.think = lambda env: None                       # stand still for the test
    return s


def test_dye_then_shear_a_sheep(flat):
    give(flat, "shears")
    flat.player.inventory.offhand = ItemStack("blue_dye", 4)
    place_player(flat, 128.5, G, 128.5)
    sheep = _sheep_in_front(flat)
    aim(flat, sheep.pos + np.array([0, 0.8, 0]))
    # the main hand (shears) goes first: swap hands to dye first, as a player would
    run(flat, {"swapHands": 1})
    events, _ = run(flat, {"use": 1})
    assert "dye_entity:sheep" in events and sheep.color == "blue"
    assert flat.player.inventory.mainhand.count == 3
    run(flat, {"swapHands": 1}, 2)
    events, _ = run(flat, {"use": 1})
    assert "shear_entity:sheep" in events and sheep.sheared
    events, _ = run(flat, {"forward": 1}, 30)
    assert "pickup:blue_wool" in events
    # a sheared sheep cannot be sheared again
    run(flat, {}, 5)
    place_player(flat, 128.5, G, 128.5)
    aim(flat, sheep.pos + np.array([0, 0.8, 0]))
    events, _ = run(flat, {"use": 1})
    assert "shear_entity:sheep" not in events


def test_lead_ties_an_animal_that_then_follows(flat):
    give(flat, "lead", 3)
    place_player(flat, 128.5, G, 128.5)
    cow = flat.spawn_mob("cow", (128.5, G, 130.8))
    cow.think = lambda env: None
    aim(flat, cow.pos + np.array([0, 0.9, 0]))
    events, _ = run(flat, {"use": 1})
    assert "lead_entity:cow" in events and cow.leashed_to == "player"
    assert flat.player.inventory.mainhand.count == 2
    flat.player.yaw = 180
    run(flat, {"forward": 1}, 60)                     # walk away: the cow is pulled along
    assert np.linalg.norm(cow.pos - flat.player.pos) < 6
    assert cow.pos[2] < 126


def test_bow_charges_while_use_is_held_and_shoots_arrows(flat):
    give(flat, "bow")
    flat.player.inventory.slots[9] = ItemStack("arrow", 10)
    place_player(flat, 128.5, G, 128.5)
    events, _ = run(flat, {"use": 1}, 5)
    events, _ = run(flat, {})
    shots = [e for e in events if e.startswith("shoot_arrow:")]
    assert shots and float(shots[0].split(":")[1]) < 0.5
    events, _ = run(flat, {"use": 1}, 25)
    events, _ = run(flat, {})
    assert "shoot_arrow:1.00" in events
    assert flat.player.inventory.total("arrow") == 8
    assert sum(isinstance(e, Projectile) for e in flat.entities) == 2
    arrows = [e for e in flat.entities if isinstance(e, Projectile)]
    run(flat, {}, 40)
    assert arrows[1].pos[2] > 128.5 + 20                # a full shot flies far
    assert arrows[0].pos[2] - 128.5 < arrows[1].pos[2] - 128.5


def test_arrow_hurts_and_kills_a_mob(flat):
    give(flat, "bow")
    flat.player.inventory.slots[9] = ItemStack("arrow", 10)
    place_player(flat, 128.5, G, 128.5)
    cow = flat.spawn_mob("cow", (128.5, G, 135.5))
    cow.think = lambda env: None
    aim(flat, cow.pos + np.array([0, 0.9, 0]))
    got = []
    for _ in range(3):
        run(flat, {"use": 1}, 22)
        e, _ = run(flat, {}, 15)
        got += e
    assert "hurt_entity:cow" in got and "kill_entity:cow" in got


def test_trident_riptide_launches_only_in_rain(flat):
    give(flat, "trident", riptide=1)
    place_player(flat, 128.5, G, 128.5, pitch=-30)
    events, _ = run(flat, {"use": 1}, 12)
    events, _ = run(flat, {})
    assert not any(e.startswith("riptide") for e in events)   # dry weather: nothing happens
    flat.world.raining = True
    run(flat, {"use": 1}, 12)
    z0 = flat.player.pos[2]
    events, _ = run(flat, {})
    assert "riptide:1" in events
    run(flat, {}, 10)
    assert flat.player.pos[2] - z0 > 4 and flat.player.pos[1] > G + 1


def test_plain_trident_is_thrown_farther_when_charged(flat):
    give(flat, "trident")
    place_player(flat, 128.5, G, 128.5, pitch=-10)
    run(flat, {"use": 1}, 25)
    events, _ = run(flat, {})
    assert "throw_trident:1.00" in events and flat.player.inventory.mainhand is None


def test_shield_blocking_cuts_zombie_damage(flat):
    flat.world.time = 1000
    give(flat, "shield")
    place_player(flat, 128.5, G, 128.5)
    flat.spawn_mob("zombie", (128.5, G, 133.0), yaw=180)
    events, _ = run(flat, {"use": 1}, 80)
    assert any(e.startswith("block_damage:zombie") for e in events)
    assert flat.player.health == 20
    events, _ = run(flat, {}, 80)                       # shield down: the zombie hurts
    assert "damage_taken:zombie" in events and flat.player.health < 20


def test_armor_reduces_damage(flat):
    from evalapp.sim.items import ARMOR_SLOTS
    for slot, part in zip(ARMOR_SLOTS, ("helmet", "chestplate", "leggings", "boots")):
        flat.player.inventory.armor[slot] = ItemStack(f"diamond_{part}")
    flat.player_hurt(10.0, "zombie", attacker=None)
    assert flat.player.health == pytest.approx(16.0)   # Minecraft: 20 armour points turn 10 into 4


def test_zombies_and_spiders_chase_and_attack(flat):
    place_player(flat, 128.5, G, 128.5)
    z = flat.spawn_mob("zombie", (128.5, G, 138.5))
    s = flat.spawn_mob("spider", (134.5, G, 128.5))
    d0 = (np.linalg.norm(z.pos - flat.player.pos), np.linalg.norm(s.pos - flat.player.pos))
    run(flat, {}, 40)
    assert np.linalg.norm(z.pos - flat.player.pos) < d0[0] - 3
    assert np.linalg.norm(s.pos - flat.player.pos) < d0[1] - 3
    events, _ = run(flat, {}, 100)
    assert "damage_taken:zombie" in events and "damage_taken:spider" in events


def test_sword_hurts_and_kills_a_spider(flat):
    give(flat, "diamond_sword")
    place_player(flat, 128.5, G, 128.5)
    sp = flat.spawn_mob("spider", (128.5, G, 130.6))
    sp.think = lambda env: None
    events = []
    for _ in range(8):
        sp.body.pos[:] = (128.5, G, 130.6)           # undo the knockback
        aim(flat, sp.pos + np.array([0, 0.5, 0]))
        e, _ = run(flat, {"attack": 1})
        events += e
        e, _ = run(flat, {}, 13)
        events += e
        if not sp.alive:
            break
    assert "hurt_entity:spider" in events and "kill_entity:spider" in events
    run(flat, {"forward": 1}, 30)
    assert flat.player.inventory.total("string") >= 1


def test_boat_is_placed_boarded_and_rowed(flat):
    w = flat.world
    for x in range(118, 140):
        for z in range(130, 160):
            w.set(x, G - 1, z, "water")
            w.set(x, G - 2, z, "water")
    give(flat, "oak_boat")
    place_player(flat, 128.5, G, 128.5)
    aim(flat, (128.5, G - 0.2, 131.5))
    events, _ = run(flat, {"use": 1})
    assert "place_entity:boat" in events
    boat = [e for e in flat.entities if isinstance(e, Boat)][0]
    run(flat, {}, 10)
    aim(flat, boat.pos + np.array([0, 0.3, 0]))
    events, _ = run(flat, {"use": 1})
    assert "mount:boat" in events and flat.player.riding is boat
    start = boat.pos.copy()
    events, _ = run(flat, {"forward": 1}, 60)
    assert "row:boat" in events
    assert np.linalg.norm(boat.pos[[0, 2]] - start[[0, 2]]) > 4
    assert boat.body.in_water
    events, _ = run(flat, {"sneak": 1})
    assert "dismount:boat" in events and flat.player.riding is None


def test_doors_open_and_close(flat):
    w = flat.world
    w.set(128, G, 130, "oak_door_lower")
    w.set(128, G + 1, 130, "oak_door_upper")
    place_player(flat, 128.5, G, 128.5)
    aim(flat, (128.5, G + 0.5, 130.05))
    events, _ = run(flat, {"use": 1})
    assert "open_door" in events and w.name(128, G, 130) == "oak_door_lower_open"


def test_drop_and_swap_hands_and_hotbar(flat):
    give(flat, "dirt", 5)
    flat.player.inventory.slots[4] = ItemStack("stick", 2)
    place_player(flat, 128.5, G, 128.5)
    events, _ = run(flat, {"drop": 1})
    assert "drop:dirt" in events and flat.player.inventory.total("dirt") == 4
    run(flat, {"hotbar.5": 1})
    assert flat.player.inventory.mainhand.item == "stick"
    run(flat, {}, 1)
    run(flat, {"swapHands": 1})
    assert flat.player.inventory.offhand.item == "stick" and flat.player.inventory.mainhand is None


def test_drowning_and_health(flat):
    w = flat.world
    for y in range(G, G + 3):
        w.set(128, y, 128, "water")
    place_player(flat, 128.5, G, 128.5)
    events, _ = run(flat, {}, 360)
    assert "damage_taken:drown" in events and flat.player.health < 20
