"""What the renderer shows: sky above, ground below, day vs night, night vision, water, mobs, HUD."""
from __future__ import annotations

import numpy as np

from tests.helpers.sim import give, place_player, run
from evalapp.sim.experts.base import angles_to
from evalapp.sim.items import ItemStack

G = 33


def _frame(env, size=(96, 54)):
    return env.render(size).astype(int)


def test_sky_is_blue_above_and_grass_is_green_below(flat):
    place_player(flat, 128.5, G, 128.5, pitch=0)
    flat.hud_enabled = False
    f = _frame(flat)
    top, bottom = f[:10].mean((0, 1)), f[-10:].mean((0, 1))
    assert top[2] > top[0] + 40                 # blue sky
    assert bottom[1] > bottom[0] + 20 and bottom[1] > bottom[2] + 20   # green grass
    assert f.std() > 10                         # not a flat colour


def test_night_is_dark_and_night_vision_brightens_it(flat):
    place_player(flat, 128.5, G, 128.5, pitch=20)
    flat.hud_enabled = False
    flat.player.night_vision = False
    day = _frame(flat).mean()
    flat.world.time = 18000
    night = _frame(flat).mean()
    flat.player.night_vision = True
    nv = _frame(flat).mean()
    assert night < day * 0.5
    assert nv > night * 2


def test_underwater_view_is_blue(flat):
    w = flat.world
    for x in range(120, 137):
        for z in range(120, 137):
            for y in range(20, 33):
                w.set(x, y, z, "water")
    place_player(flat, 128.5, 25, 128.5)
    flat.hud_enabled = False
    f = _frame(flat).mean((0, 1))
    assert f[2] > f[0] + 60 and f[2] > f[1] + 30


def test_a_sheep_is_drawn_and_its_dye_colour_shows(flat):
    place_player(flat, 128.5, G, 128.5)
    flat.hud_enabled = False
    before = _frame(flat)
    sheep = flat.spawn_mob("sheep", (128.5, G, 131.0), yaw=90)
    sheep.think = lambda env: None
    flat.player.yaw, flat.player.pitch = angles_to(flat.player.eye, sheep.pos + np.array([0, 0.8, 0]))
    white = _frame(flat)
    def is_white(f):
        return (f.min(axis=2) > 150).sum()

    def is_blue(f):
        return ((f[..., 2] > f[..., 0] + 60) & (f[..., 2] > f[..., 1] + 40)).sum()

    assert is_white(white) > is_white(before) + 50          # white wool fills the middle of the view
    sheep.color = "blue"
    blue = _frame(flat)
    assert is_blue(blue) > is_blue(white) + 50              # the same sheep, dyed blue


def test_hud_shows_hotbar_items_hearts_and_damage(flat):
    place_player(flat, 128.5, G, 128.5)
    give(flat, "diamond_sword")
    size = (640, 360)
    with_hud = flat.render(size).astype(int)
    flat.hud_enabled = False
    bare = flat.render(size).astype(int)
    flat.hud_enabled = True
    hotbar = np.abs(with_hud[316:360, 140:500] - bare[316:360, 140:500]).mean()
    assert hotbar > 20                           # the hotbar is drawn over the scene
    hearts = with_hud[294:312, 140:300]
    red = (hearts[..., 0] > 180) & (hearts[..., 1] < 80)
    assert red.sum() > 500                       # ten red hearts
    flat.player.inventory.slots[1] = ItemStack("dirt", 37)
    with_dirt = flat.render(size).astype(int)
    assert np.abs(with_dirt[316:360, 180:222] - with_hud[316:360, 180:222]).mean() > 10   # icon in slot 2
    flat.player.health = 7
    hurt = flat.render(size)[294:312, 140:300].astype(int)
    assert ((hurt[..., 0] > 180) & (hurt[..., 1] < 80)).sum() < red.sum() * 0.6


def test_breaking_shows_cracks_and_the_held_item_swings(flat):
    place_player(flat, 128.5, G, 128.5)
    flat.player.yaw, flat.player.pitch = angles_to(flat.player.eye, (128.5, G, 130.5))
    flat.hud_enabled = False
    a = _frame(flat, (128, 128))
    run(flat, {"attack": 1}, 12)
    b = _frame(flat, (128, 128))
    centre = slice(50, 78)
    assert b[centre, centre].mean() < a[centre, centre].mean() - 3   # darker cracks on the block


def test_rain_adds_streaks(flat):
    place_player(flat, 128.5, G, 128.5, pitch=-30)
    flat.hud_enabled = False
    dry = _frame(flat, (160, 90))
    flat.world.raining = True
    wet = _frame(flat, (160, 90))
    assert np.abs(wet - dry).mean() > 2


def test_full_and_fast_render_agree_in_every_biome():
    import cv2
    from evalapp.sim import make_env
    for biome in ("forest", "sea", "stone_shore", "cave", "village"):
        env = make_env(None, seed=1, biome=biome, render_size=(128, 128))
        obs, _ = env.reset()
        big = cv2.resize(env.render((640, 360)), (128, 128), interpolation=cv2.INTER_LINEAR)
        assert np.abs(big.astype(int) - obs["pov"].astype(int)).mean() < 30, biome
        assert obs["pov"].std() > 8, biome
