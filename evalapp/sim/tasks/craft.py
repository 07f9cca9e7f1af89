"""The craft group: the crafting table from the inventory, ladders on a crafting table, enchanting a sword,
smelting mutton, cutting stone. The rubric rungs are read from the screens' events (see docs/sim.md): a screen
opened, the recipe book clicked, a recipe clicked, an item put into a slot, an output taken into the inventory."""
from __future__ import annotations

from typing import TYPE_CHECKING

from ..screens.recipes import STONECUTTING
from .base import Precondition, Scorer, Task, register

if TYPE_CHECKING:
    from ..env import SimEnv

CUT_ITEMS = {out for cuts in STONECUTTING.values() for out, _ in cuts}


def _output_shows(env: SimEnv, item: str) -> bool:
    g = env.player.gui
    out = g.output() if g is not None else None
    return out is not None and out.item == item


class CraftingTableScorer(Scorer):
    """0 open the inventory; 1 click the recipe button; 2 click the crafting table (or lay it out by hand);
    3 put the crafted table into an inventory slot. Success = level 3."""

    def update(self, env: SimEnv, events: list[str]) -> None:
        if "click_button:recipe_book" in events:
            self.reach(1)
        if "click_recipe:crafting_table" in events or _output_shows(env, "crafting_table"):
            self.reach(2)
        if "put_item:inventory:crafting_table" in events:
            self.reach(3)
            self.success = True


class LadderScorer(Scorer):
    """0 place the crafting table; 1 open it; 2 click the recipe book there; 3 click the ladder (or lay it out);
    4 put the ladders into the inventory. Success = level 4."""

    def update(self, env: SimEnv, events: list[str]) -> None:
        on_table = env.player.screen == "crafting_table"
        if "open_screen:crafting_table" in events:
            self.reach(1)
        if on_table and "click_button:recipe_book" in events:
            self.reach(2)
        if on_table and ("click_recipe:ladder" in events or _output_shows(env, "ladder")):
            self.reach(3)
        if "put_item:inventory:ladder" in events:
            self.reach(4)
            self.success = True


class EnchantScorer(Scorer):
    """0 place the enchanting table; 1 open it; 2 lapis or the sword in its slot; 3 both; 4 choose an enchantment
    (the paper's success)."""

    def update(self, env: SimEnv, events: list[str]) -> None:
        g = env.player.gui
        if "open_screen:enchanting_table" in events:
            self.reach(1)
        if g is not None and g.kind == "enchanting_table":
            tool, lapis = g.work.slots
            if tool is not None or lapis is not None:
                self.reach(2)
            if tool is not None and lapis is not None:
                self.reach(3)
        if any(e.startswith("enchant_item:") for e in events):
            self.reach(4)
            self.success = True


class SmeltScorer(Scorer):
    """0 place the furnace; 1 open it; 2 mutton or coal in its slot; 3 both (the paper's success: the furnace
    placed and coal and mutton dragged into their slots); 4 the mutton cooked; 5 cooked mutton taken out."""

    def update(self, env: SimEnv, events: list[str]) -> None:
        g = env.player.gui
        if "open_screen:furnace" in events:
            self.reach(1)
        if g is not None and g.kind == "furnace":
            src, fuel = g.machine.slots[0], g.machine.slots[1]
            meat = src is not None and src.item == "mutton"
            coal = (fuel is not None and fuel.item == "coal") or g.machine.lit
            if meat or coal:
                self.reach(2)
            if meat and coal:
                self.reach(3)
                self.success = True
        if "smelt_item:cooked_mutton" in events:
            self.reach(4)
        if "take_item:output:cooked_mutton" in events and env.player.screen == "furnace":
            self.reach(5)


class CutStoneScorer(Scorer):
    """0 place the stonecutter; 1 open it; 2 put stone in; 3 select a cut; 4 put the cut stone into the inventory.
    Success = level 4."""

    def update(self, env: SimEnv, events: list[str]) -> None:
        if "open_screen:stonecutter" in events:
            self.reach(1)
        if "put_item:input:stone" in events and env.player.screen == "stonecutter":
            self.reach(2)
        if any(e.startswith("select_recipe:") for e in events):
            self.reach(3)
        if any(e.startswith("put_item:inventory:") and e.split(":")[2] in CUT_ITEMS for e in events):
            self.reach(4)
            self.success = True


@register
class CraftTheCraftingTable(Task):
    id = "craft_the_crafting_table"
    precondition = Precondition(biome="plains", inventory=[("oak_planks", 64)])
    scorer = CraftingTableScorer


@register
class CraftLadders(Task):
    id = "craft_ladders"
    precondition = Precondition(biome="plains", mainhand=("crafting_table", 1), inventory=[("oak_planks", 64)])
    scorer = LadderScorer


@register
class EnchantSword(Task):
    id = "enchant_sword"
    precondition = Precondition(biome="plains", mainhand=("enchanting_table", 1),
                                inventory=[("diamond_sword", 1)] * 3 + [("lapis_lazuli", 64)] * 3)
    scorer = EnchantScorer


@register
class SmeltFood(Task):
    id = "smelt_food"
    precondition = Precondition(biome="plains", mainhand=("furnace", 1),
                                inventory=[("mutton", 64)] * 3 + [("coal", 64)] * 3)
    scorer = SmeltScorer


@register
class CutStone(Task):
    id = "cut_stone"
    precondition = Precondition(biome="plains", mainhand=("stonecutter", 1), inventory=[("stone", 64)] * 6)
    scorer = CutStoneScorer
