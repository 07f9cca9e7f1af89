"""Physics: collision, gravity, jumping, walls, sneaking at edges, swimming, sprinting (20 steps = 1 s)."""
from __future__ import annotations

import numpy as np
import pytest

from tests.helpers.sim import place_player, run


def test_walking_speed_is_minecraft_like(flat):
    place_player(flat, 128.5, 33, 128.5, yaw=0)
    run(flat, {"forward": 1}, 20)
    walked = flat.player.pos[2] - 128.5
    assert 3.5 < walked < 4.6                       # 4.3 blocks/s walking
    place_player(flat, 128.5, 33, 128.5, yaw=0)
    run(flat, {"forward": 1, "sprint": 1}, 20)
    assert flat.player.pos[2] - 128.5 > walked * 1.2  # sprinting is faster


def test_cannot_walk_through_a_block_and_jumps_onto_one(flat):
    w = flat.world
    w.set(128, 33, 131, "stone")                    # a one-block step in front (+z)
    place_player(flat, 128.5, 33, 128.5, yaw=0)
    run(flat, {"forward": 1}, 30)
    assert flat.player.pos[2] < 131 - 0.3 + 1e-6    # stopped at the block face
    assert flat.player.pos[1] == pytest.approx(33)
    run(flat, {"forward": 1, "jump": 1}, 30)
    assert flat.player.pos[2] > 131 and flat.player.pos[1] >= 34 - 1e-6   # on top of it or past it


def test_two_block_wall_blocks_even_with_jumping(flat):
    w = flat.world
    for x in range(120, 137):
        w.set(x, 33, 131, "stone")
        w.set(x, 34, 131, "stone")
    place_player(flat, 128.5, 33, 128.5, yaw=0)
    run(flat, {"forward": 1, "jump": 1}, 60)
    assert flat.player.pos[2] < 131 - 0.3 + 1e-6


def test_falling_lands_on_the_ground_and_hurts_from_high(flat):
    place_player(flat, 128.5, 45, 128.5)
    events, _ = run(flat, {}, 40)
    assert flat.player.pos[1] == pytest.approx(33)
    assert flat.player.body.on_ground
    assert "damage_taken:fall" in events and flat.player.health < 20
    place_player(flat, 130.5, 35, 128.5)            # a 2-block drop does not hurt
    health = flat.player.health
    events, _ = run(flat, {}, 20)
    assert "damage_taken:fall" not in events and flat.player.health == health


def test_jump_is_about_one_block_high(flat):
    place_player(flat, 128.5, 33, 128.5)
    ys = []
    for _ in range(12):
        flat.step({"jump": 1} if not ys else {})
        ys.append(flat.player.pos[1])
    assert 1.1 < max(ys) - 33 < 1.3


def test_sneaking_does_not_walk_off_an_edge(flat):
    w = flat.world
    for x in range(120, 137):
        for z in range(130, 140):
            for y in range(28, 33):
                w.set(x, y, z, "air")
    place_player(flat, 128.5, 33, 128.5, yaw=0)
    run(flat, {"forward": 1, "sneak": 1}, 60)
    assert flat.player.pos[1] == pytest.approx(33)  # still on the ledge
    run(flat, {"forward": 1}, 30)
    assert flat.player.pos[1] < 32                  # without sneaking it falls


def test_swimming_up_and_sinking(flat):
    w = flat.world
    for x in range(124, 134):
        for z in range(124, 134):
            for y in range(24, 33):
                w.set(x, y, z, "water")
    place_player(flat, 128.5, 26, 128.5)
    run(flat, {}, 5)
    assert flat.player.body.in_water and flat.player.body.eyes_in_water
    run(flat, {"jump": 1}, 70)
    assert flat.player.pos[1] > 31                  # swam up to the surface
    run(flat, {"sneak": 1}, 40)
    assert flat.player.pos[1] < 28                  # dived down
    assert flat.player.air < 300                    # holding breath


def test_player_cannot_stand_inside_the_floor(flat):
    place_player(flat, 128.5, 33, 128.5, pitch=90)
    run(flat, {"forward": 1, "left": 1, "jump": 1, "camera": [0, 7]}, 100)
    x, y, z = (int(np.floor(v)) for v in flat.player.pos)
    assert flat.world.name(x, y, z) == "air" and flat.player.pos[1] >= 33 - 1e-9
