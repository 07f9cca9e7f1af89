"""The inventory and container screens: cursor, click semantics, recipes, the furnace, malformed GUI input."""
from __future__ import annotations

import numpy as np
import pytest

from evalapp.sim import make_env
from evalapp.sim.actions import noop
from evalapp.sim.items import ItemStack
from evalapp.sim.screens import PX_PER_DEGREE, close_screen, layout, open_screen
from evalapp.sim.screens.machines import Furnace
from evalapp.sim.screens.recipes import COOK_TICKS, CRAFTING, STONECUTTING, match


@pytest.fixture
def env():
    e = make_env(None, biome="flat", render_size=(128, 128))
    e.reset()
    return e


def act(**kw) -> dict:
    a = noop()
    a.update(kw)
    return a


def point(env, section: str, index: int = 0) -> None:
    """Put the cursor on a widget's centre through camera actions only (at most 10 degrees a step)."""
    g = env.player.gui
    tx, ty = layout.find(g.kind, g.book_open, section, index).centre
    for _ in range(60):
        dx, dy = tx - g.cursor[0], ty - g.cursor[1]
        if abs(dx) < 1 and abs(dy) < 1:
            return
        env.step(act(camera=[float(np.clip(dy / PX_PER_DEGREE, -10, 10)), float(np.clip(dx / PX_PER_DEGREE, -10, 10))]))
    raise AssertionError("cursor never arrived")


def click(env, button: str = "attack", shift: bool = False) -> list[str]:
    _, _, _, _, info = env.step(act(**{button: 1, "sneak": int(shift)}))
    env.step(act(sneak=int(shift)))
    return info["events"]


def open_inventory(env, stacks: dict[int, tuple[str, int]]):
    """Put ``stacks`` (inventory slot -> item, count) in, then open the inventory with its key; the inventory and
    the screen."""
    inv = env.player.inventory
    for slot, (item, count) in stacks.items():
        inv.slots[slot] = ItemStack(item, count)
    env.step(act(inventory=1))
    return inv, env.player.gui


def total(env, item: str) -> int:
    g = env.player.gui
    inv = env.player.inventory
    n = inv.total(item)
    if g is not None:
        n += g.carried.count if g.carried is not None and g.carried.item == item else 0
        n += g.work.count(item)
    return n


def test_inventory_key_opens_and_closes_and_esc_closes(env):
    _, _, _, _, info = env.step(act(inventory=1))
    assert env.player.screen == "inventory" and "open_screen:inventory" in info["events"]
    assert info["isGuiOpen"] and info["gui"]["screen"] == "inventory" and info["gui"]["cursor"] == [320.0, 180.0]
    _, _, _, _, info = env.step(act(inventory=1))      # held, not pressed again: stays open
    assert env.player.screen == "inventory"
    env.step(act())
    _, _, _, _, info = env.step(act(inventory=1))
    assert env.player.screen is None and "close_screen:inventory" in info["events"] and not info["isGuiOpen"]
    env.step(act(inventory=1))
    env.step(act())
    env.step(act(ESC=1))
    assert env.player.screen is None


def test_camera_moves_the_cursor_by_the_amount_it_says_and_not_the_view(env):
    env.step(act(inventory=1))
    yaw, pitch, pos = env.player.yaw, env.player.pitch, env.player.pos.copy()
    _, _, _, _, info = env.step(act(camera=[3.0, -6.0], forward=1, jump=1))
    assert info["gui"]["cursor"] == pytest.approx([320.0 - 6.0 * PX_PER_DEGREE, 180.0 + 3.0 * PX_PER_DEGREE])
    assert PX_PER_DEGREE == pytest.approx(10 / 3)         # MineRL: 0.15 degrees per mouse pixel at 720p
    assert (env.player.yaw, env.player.pitch) == (yaw, pitch)
    assert np.allclose(env.player.pos[[0, 2]], pos[[0, 2]])   # movement keys do nothing
    for _ in range(5):
        env.step(act(camera=[180.0, 180.0]))
    assert info["gui"]["cursor"] != env.player.gui.cursor
    assert env.player.gui.cursor == [639.0, 359.0]       # clamped to the window


def test_left_click_picks_up_places_merges_and_swaps(env):
    inv, g = open_inventory(env, {9: ("oak_planks", 10), 10: ("oak_planks", 60), 11: ("stick", 3)})
    point(env, "inventory", 9)
    ev = click(env)
    assert g.carried.count == 10 and inv.slots[9] is None and "take_item:inventory:oak_planks" in ev
    point(env, "inventory", 12)
    ev = click(env)
    assert g.carried is None and inv.slots[12].count == 10 and "put_item:inventory:oak_planks" in ev
    click(env)                                           # pick it up again, merge into the 60: 64 and 6 left
    point(env, "inventory", 10)
    click(env)
    assert inv.slots[10].count == 64 and g.carried.count == 6
    point(env, "inventory", 11)                          # different item: swap
    click(env)
    assert inv.slots[11].item == "oak_planks" and inv.slots[11].count == 6 and g.carried.item == "stick"
    assert total(env, "oak_planks") == 70 and total(env, "stick") == 3


def test_right_click_takes_half_and_puts_one(env):
    inv, g = open_inventory(env, {9: ("oak_planks", 7)})
    point(env, "inventory", 9)
    click(env, "use")
    assert g.carried.count == 4 and inv.slots[9].count == 3     # half, rounded up, to the cursor
    point(env, "inventory", 20)
    click(env, "use")
    click(env, "use")
    assert inv.slots[20].count == 2 and g.carried.count == 2
    point(env, "grid", 0)
    click(env, "use")
    assert g.work.slots[0].count == 1 and g.carried.count == 1
    assert total(env, "oak_planks") == 7


def test_shift_click_moves_between_sections(env):
    inv, _ = open_inventory(env, {20: ("stick", 5)})
    point(env, "inventory", 20)
    click(env, shift=True)                                # main -> hotbar
    assert inv.slots[20] is None and sum(s.count for s in inv.slots[:9] if s) == 5
    close_screen(env)
    pos = (0, 40, 3)
    env.world.block_entities[pos] = Furnace()
    open_screen(env, "furnace", pos)
    inv.slots[12] = ItemStack("mutton", 30)
    inv.slots[13] = ItemStack("coal", 8)
    point(env, "inventory", 12)
    click(env, shift=True)
    point(env, "inventory", 13)
    click(env, shift=True)
    f = env.world.block_entities[pos]
    assert f.slots[0].item == "mutton" and f.slots[0].count == 30 and f.slots[1].item == "coal"
    point(env, "input")
    ev = click(env, shift=True)                           # back to the inventory
    assert f.slots[0] is None and inv.total("mutton") == 30 and "put_item:inventory:mutton" in ev


def test_output_slot_crafts_only_gives_and_shift_crafts_all(env):
    inv, g = open_inventory(env, {9: ("oak_planks", 3), 10: ("stick", 1)})
    for i in (0, 2):                                      # two planks stacked vertically: sticks
        point(env, "inventory", 9)
        click(env, "use") if g.carried is None else None
        point(env, "grid", i)
        click(env, "use")
        if g.carried is not None:
            point(env, "inventory", 9)
            click(env)
    assert g.output() is not None and g.output().item == "stick" and g.output().count == 4
    point(env, "inventory", 10)
    click(env)                                            # hold a stick
    point(env, "output")
    ev = click(env)
    assert "craft_item:stick" in ev and g.carried.count == 5 and g.work.count("oak_planks") == 0
    assert g.output() is None
    ev = click(env)                                       # nothing to take: nothing happens
    assert not any(e.startswith("craft_item") for e in ev)
    point(env, "inventory", 30)                           # nothing can be put into the output
    click(env)
    point(env, "output")
    click(env, "use")
    assert g.output() is None and total(env, "stick") == 5


def test_recipe_book_fills_the_grid_and_shift_click_crafts_what_fits(env):
    inv, g = open_inventory(env, {9: ("oak_planks", 64)})
    point(env, "book")
    ev = click(env)
    assert "click_button:recipe_book" in ev and g.book_open
    idx = [r.output for r in g.book()].index("crafting_table")
    point(env, "recipe", idx)
    ev = click(env)
    assert "click_recipe:crafting_table" in ev and "fill_recipe:crafting_table" in ev
    assert g.work.count("oak_planks") == 4 and inv.total("oak_planks") == 60 and g.output().item == "crafting_table"
    point(env, "output")
    ev = click(env, shift=True)
    assert "craft_item:crafting_table" in ev and "put_item:inventory:crafting_table" in ev
    assert inv.total("crafting_table") == 1 and g.output() is None
    assert all(r.width <= 2 and r.height <= 2 for r in g.book())  # the 2x2 grid lists only what fits


@pytest.mark.parametrize("recipe", CRAFTING, ids=lambda r: r.output)
def test_each_recipe_matches_its_pattern_anywhere_and_mirrored(recipe):
    for side in (2, 3):
        if recipe.width > side or recipe.height > side:
            continue
        for dr in range(side - recipe.height + 1):
            for dc in range(side - recipe.width + 1):
                for mirror in (False, True):
                    grid = [None] * side * side
                    for i, row in enumerate(recipe.cells()):
                        for j, it in enumerate(row[::-1] if mirror else row):
                            if it is not None:
                                grid[(i + dr) * side + j + dc] = ItemStack(it)
                    m = match(grid, side)
                    assert m is not None and m.output == recipe.output, (side, dr, dc, mirror)
    assert match([None] * 9, 3) is None


def test_ladders_on_a_crafting_table_and_the_grid_returns_on_close(env):
    inv = env.player.inventory
    inv.slots[9] = ItemStack("stick", 9)
    open_screen(env, "crafting_table", (1, 33, 1))
    g = env.player.gui
    point(env, "book")
    click(env)
    point(env, "recipe", [r.output for r in g.book()].index("ladder"))
    click(env)
    assert g.output().item == "ladder" and g.output().count == 3 and inv.total("stick") == 2
    env.step(act(ESC=1))
    assert env.player.gui is None and inv.total("stick") == 9       # the grid went back


def test_furnace_cooks_one_mutton_in_200_ticks_and_burns_coal(env):
    f = Furnace()
    f.slots[0] = ItemStack("mutton", 2)
    f.slots[1] = ItemStack("coal", 1)
    events: list[str] = []
    for _ in range(COOK_TICKS - 1):
        f.tick(events.append)
    assert f.slots[2] is None and f.lit and f.slots[1] is None      # the coal was lit on the first tick
    f.tick(events.append)
    assert f.slots[2].item == "cooked_mutton" and f.slots[2].count == 1 and events == ["smelt_item:cooked_mutton"]
    for _ in range(COOK_TICKS):
        f.tick(events.append)
    assert f.slots[2].count == 2 and f.slots[0] is None
    assert f.burn == 1600 - (2 * COOK_TICKS - 1)          # lit on the first tick, one tick of fire each since
    unlit = Furnace()
    unlit.slots[0] = ItemStack("mutton", 1)
    for _ in range(COOK_TICKS * 2):
        unlit.tick(events.append)
    assert unlit.slots[2] is None and not unlit.lit                 # no fuel, no cooking


def test_furnace_keeps_cooking_with_the_screen_closed(env):
    pos = (2, 33, 2)
    g = open_screen(env, "furnace", pos)
    g.machine.slots[0] = ItemStack("mutton", 1)
    g.machine.slots[1] = ItemStack("coal", 1)
    env.step(act(ESC=1))
    events = []
    for _ in range(COOK_TICKS):
        events += env.step(act())[4]["events"]
    assert "smelt_item:cooked_mutton" in events and env.world.block_entities[pos].slots[2].item == "cooked_mutton"


def test_enchanting_consumes_lapis_and_offers_three(env):
    inv = env.player.inventory
    inv.slots[9] = ItemStack("diamond_sword")
    inv.slots[10] = ItemStack("lapis_lazuli", 64)
    open_screen(env, "enchanting_table", (3, 33, 3))
    g = env.player.gui
    point(env, "offer", 0)
    assert not any(e.startswith("enchant_item") for e in click(env))   # no sword yet: nothing
    for i in (9, 10):
        point(env, "inventory", i)
        click(env, shift=True)
    assert g.work.slots[0].item == "diamond_sword" and g.work.slots[1].count == 64 and len(g.offers()) == 3
    point(env, "offer", 2)
    ev = click(env)
    assert "enchant_item:diamond_sword" in ev and g.work.slots[1].count == 61
    assert g.work.slots[0].tags["enchantments"] and g.offers() == ()
    env.step(act(ESC=1))
    assert inv.total("lapis_lazuli") == 61 and any(s and s.tags.get("enchantments") for s in inv.slots)


def test_stonecutter_lists_cuts_and_gives_the_selected_one(env):
    inv = env.player.inventory
    inv.slots[9] = ItemStack("stone", 64)
    open_screen(env, "stonecutter", (4, 33, 4))
    g = env.player.gui
    point(env, "inventory", 9)
    click(env, shift=True)
    assert g.cuts() == STONECUTTING["stone"] and g.output() is None
    point(env, "cut", 0)
    ev = click(env)
    assert "select_recipe:stone_slab" in ev and g.output().item == "stone_slab" and g.output().count == 2
    point(env, "output")
    ev = click(env, shift=True)
    assert inv.total("stone_slab") == 128 and "craft_item:stone_slab" in ev and g.work.slots[0] is None


def test_chest_holds_items_between_openings(env):
    pos = (5, 33, 5)
    g = open_screen(env, "chest", pos)
    g.machine.slots[13] = ItemStack("diamond", 3)
    point(env, "chest", 13)
    click(env, shift=True)
    assert env.player.inventory.total("diamond") == 3
    env.step(act(ESC=1))
    env.player.inventory.slots[0] = ItemStack("stick", 2)
    g = open_screen(env, "chest", pos)
    point(env, "inventory", 0)
    click(env, shift=True)
    env.step(act(ESC=1))
    assert env.world.block_entities[pos].count("stick") == 2 and env.world.block_entities[pos].count("diamond") == 0


def test_malformed_gui_input_loses_nothing(env):
    inv, g = open_inventory(env, {9: ("oak_planks", 20)})
    x0, y0, x1, y1 = layout.window_rect("inventory", False)
    g.cursor = [x0 + 60.0, y0 + 161.0]                 # on the window, between the player box and the slots
    assert g.hovered() is None
    ev = click(env)
    assert "gui_click:left:window" in ev and total(env, "oak_planks") == 20
    point(env, "inventory", 9)
    click(env)
    g.cursor = [x0 + 60.0, y0 + 161.0]
    click(env)
    click(env, "use")
    assert g.carried.count == 20                          # clicks on no slot keep the stack on the cursor
    env.step(act(inventory=1, attack=1, use=1, camera=[5.0, 5.0]))  # closing with a stack held, clicking at once
    assert env.player.gui is None and inv.total("oak_planks") == 20
    assert env.player.screen is None and not any(e.kind == "item" for e in env.entities)


def test_click_outside_the_window_throws_the_stack_into_the_world(env):
    inv, g = open_inventory(env, {9: ("oak_planks", 20)})
    point(env, "inventory", 9)
    click(env)
    g.cursor = [5.0, 5.0]
    ev = click(env, "use")
    assert "drop:oak_planks" in ev and g.carried.count == 19
    ev = click(env)
    dropped = sum(e.stack.count for e in env.entities if e.kind == "item")
    assert g.carried is None and dropped == 20 and inv.total("oak_planks") == 0


def test_use_on_placed_work_blocks_opens_their_screens(env):
    p = env.player
    x, y, z = (int(v) for v in np.floor(p.pos))
    for kind in ("crafting_table", "furnace", "enchanting_table", "stonecutter", "chest"):
        env.world.set(x, y, z + 2, kind)
        p.pitch, p.yaw = 35.0, 0.0
        _, _, _, _, info = env.step(act(use=1))
        assert p.screen == kind and f"open_screen:{kind}" in info["events"], (kind, info["events"])
        env.step(act(ESC=1))
        env.step(act())


def test_screen_is_drawn_in_both_frame_sizes(env):
    before = env.render((640, 360)).copy()
    env.step(act(inventory=1))
    big, small = env.render((640, 360)), env.render((128, 128))
    x0, y0, x1, y1 = layout.window_rect("inventory", False)
    win = big[y0 + 20:y1 - 20, x0 + 20:x1 - 20].astype(int)
    assert abs(win.mean() - 150) < 60 and np.abs(win - before[y0 + 20:y1 - 20, x0 + 20:x1 - 20]).mean() > 20
    assert small.shape == (128, 128, 3) and np.abs(small.astype(int) - obs_resize(big)).mean() < 25
    g = env.player.gui
    c0 = big.copy()
    env.step(act(camera=[0.0, 10.0]))                      # the cursor moved: the frame shows it elsewhere
    assert np.abs(env.render((640, 360)).astype(int) - c0).sum() > 0 and g.cursor[0] > 320


def obs_resize(frame):
    from evalapp.sim import agent_view
    return agent_view(frame, (128, 128)).astype(int)
