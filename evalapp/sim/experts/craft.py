"""Experts of the craft group: everything through the screens with the cursor moved by the camera."""
from __future__ import annotations

from typing import TYPE_CHECKING

from .base import register_expert
from .gui import ScriptExpert, Script, act, click_on, empty_slot, place_and_open, press, recipe_index

if TYPE_CHECKING:
    from ..env import SimEnv


def slot_of(env: SimEnv, item: str) -> int:
    inv = env.player.inventory
    return next(i for i, s in enumerate(inv.slots) if s is not None and s.item == item)


def shift_in(env: SimEnv, *items: str) -> Script:
    """Shift-click the first inventory stack of each item, in turn, into the open screen's slots for it."""
    for item in items:
        yield from click_on(env, "inventory", slot_of(env, item), shift=True)


def take_output(env: SimEnv) -> Script:
    """Pick up the output slot's item and put it down on an empty inventory slot."""
    yield from click_on(env, "output")
    yield from click_on(env, "inventory", empty_slot(env))


@register_expert("craft_the_crafting_table")
class CraftingTableExpert(ScriptExpert):
    def script(self, env: SimEnv) -> Script:
        yield act()
        yield from press(inventory=1)
        yield from click_on(env, "book")
        yield from click_on(env, "recipe", recipe_index(env, "crafting_table"))
        yield from take_output(env)                           # the table on the cursor, into the inventory


@register_expert("craft_ladders")
class LadderExpert(ScriptExpert):
    def script(self, env: SimEnv) -> Script:
        yield from place_and_open(env, "crafting_table")
        yield from click_on(env, "book")
        for _ in range(2):                                     # 8 sticks: two crafts of two planks
            yield from click_on(env, "recipe", recipe_index(env, "stick"))
            yield from click_on(env, "output", shift=True)
        yield from click_on(env, "recipe", recipe_index(env, "ladder"))
        yield from take_output(env)


@register_expert("enchant_sword")
class EnchantExpert(ScriptExpert):
    def script(self, env: SimEnv) -> Script:
        yield from place_and_open(env, "enchanting_table")
        yield from shift_in(env, "diamond_sword", "lapis_lazuli")
        yield from click_on(env, "offer", 0)


@register_expert("smelt_food")
class SmeltExpert(ScriptExpert):
    def script(self, env: SimEnv) -> Script:
        yield from place_and_open(env, "furnace")
        yield from shift_in(env, "mutton", "coal")
        furnace = env.player.gui.machine if env.player.gui is not None else None
        while furnace is not None and furnace.slots[2] is None:   # wait for the first cooked mutton
            yield act()
        yield from take_output(env)


@register_expert("cut_stone")
class CutStoneExpert(ScriptExpert):
    def script(self, env: SimEnv) -> Script:
        yield from place_and_open(env, "stonecutter")
        yield from shift_in(env, "stone")
        yield from click_on(env, "cut", 0)
        yield from take_output(env)
