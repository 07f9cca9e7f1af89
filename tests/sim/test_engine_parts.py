"""The engine's parts on their own: item behaviour as data, the slab test, the controls' press detection,
and SimEnv composing its collaborators."""
from __future__ import annotations

import math

import numpy as np
import pytest

from evalapp.sim import make_env
from evalapp.sim.blocks import FACE_BOTTOM, FACE_NEG_X, FACE_POS_Z, FACE_TOP, OPPOSITE_FACE
from evalapp.sim.controls import Controls
from evalapp.sim.items import ITEM_LIST, ITEMS, ItemStack
from evalapp.sim.slab import slab
from evalapp.sim.uses import MOB_USES, USES

G = 33          # the flat world's surface: the player stands at y = 33


def test_every_item_use_names_a_registered_behaviour_and_block_items_place_themselves():
    for item in ITEM_LIST:
        assert item.use is None or item.use in USES, item.name
        assert item.use_on_mob is None or item.use_on_mob in MOB_USES, item.name
    assert ITEMS["dirt"].use == "place" and ITEMS["oak_door"].use == "place"
    assert ITEMS["wheat_seeds"].use == "sow" and ITEMS["water_bucket"].use == "pour"   # places, but not as a block
    assert ITEMS["shears"].use == "carve" and ITEMS["shears"].use_on_mob == "shear"
    assert all(ITEMS[f"{m}_hoe"].use == "till" for m in ("wooden", "stone", "iron", "golden", "diamond"))
    assert ITEMS["stick"].use is None and ITEMS["stick"].use_on_mob is None


def test_use_dispatches_on_the_item_data(flat):
    p = flat.player
    p.body.pos[:] = (128.5, G, 128.5)
    p.yaw, p.pitch = 0.0, 60.0
    p.food = 10
    p.inventory.slots[0] = ItemStack("apple", 2)
    p.inventory.selected = 0
    _, _, _, _, info = flat.step({"use": 1})
    assert "use_item:apple" in info["events"] and p.food == 14 and p.inventory.total("apple") == 1
    p.inventory.slots[0] = ItemStack("stick")           # no behaviour: the click does nothing
    flat.step({})
    _, _, _, _, info = flat.step({"use": 1})
    assert not [e for e in info["events"] if e.startswith(("use_item", "place_block"))]


def test_slab_enters_through_the_face_towards_the_ray_and_misses_beside_the_box():
    # a unit box at the origin, rays from -x, from above, along +z
    tn, tf, face = slab(-2.0, 0.5, 0.5, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 1.0, 1.0)
    assert (tn, tf, face) == (2.0, 3.0, FACE_NEG_X)
    tn, tf, face = slab(0.5, 3.0, 0.5, 0.0, -1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 1.0, 1.0)
    assert (tn, tf, face) == (2.0, 3.0, FACE_TOP)
    tn, tf, face = slab(0.5, 0.5, 4.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, 1.0, 1.0, 1.0)
    assert (tn, tf, face) == (3.0, 4.0, FACE_POS_Z)
    tn, tf, _ = slab(-2.0, 1.5, 0.5, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 1.0, 1.0)   # parallel, above the box
    assert tn > tf
    d = np.array([1.0, 1.0, 0.0]) / math.sqrt(2)                                    # diagonal, past a corner
    tn, tf, _ = slab(-2.0, 0.0, 0.5, d[0], d[1], d[2], 0.0, 0.0, 0.0, 1.0, 1.0, 1.0)
    assert tn > tf
    tn, tf, face = slab(0.5, 0.5, 0.5, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 1.0, 1.0)  # from inside
    assert tn < 0 < tf and face == FACE_BOTTOM
    assert [OPPOSITE_FACE[OPPOSITE_FACE[f]] for f in range(6)] == list(range(6))


def test_controls_tell_a_press_from_a_hold_and_check_the_action():
    c = Controls()
    first = c.decode({"drop": 1, "forward": 1, "camera": [1.0, -2.0]})
    assert first.pressed["drop"] and first.held["forward"] and (first.dpitch, first.dyaw) == (1.0, -2.0)
    second = c.decode({"drop": 1})
    assert not second.pressed["drop"] and second.held["drop"]
    assert c.decode({}).held["drop"] == 0 and c.decode({"drop": 1}).pressed["drop"]
    with pytest.raises(ValueError, match="did you mean 'forward'"):
        c.decode({"forwad": 1})


def test_env_composes_its_collaborators_over_the_same_episode_state():
    env = make_env("collect_wood", seed=1, render_size=(64, 64))
    env.reset()
    assert env.spawner.entities is env.entities and env.spawner.rng is env.rng
    assert env.clock.world is env.world and env.vitals.player is env.player
    env.step({})
    assert env.steps == env.clock.steps == 1
    env.spawn_item(ItemStack("dirt"), env.player.pos + np.array([0.0, 0.5, 0.0]), pickup_delay=0)
    _, _, _, _, info = env.step({})
    assert "pickup:dirt" in info["events"] and env.entities is env.spawner.entities
    assert env.player_hurt(3.0, "zombie") and "damage_taken:zombie" in env.events
    env.hud_enabled = False
    assert env.view.hud_enabled is False and env.render().shape == (64, 64, 3)
