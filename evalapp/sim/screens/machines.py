"""The block entities behind the work screens: the furnace that burns fuel and cooks over game ticks, and the
enchanting table's three offers.

A furnace keeps its slots and fire when its screen is closed (it lives in ``World.block_entities``) and ticks
every step; the enchanting table, crafting grids and stonecutter hold nothing once closed.
"""
from __future__ import annotations

from collections.abc import Callable

import numpy as np

from ..items import Container, ItemStack
from .recipes import COOK_TICKS, ENCHANTABLE, FUEL_TICKS, OFFER_COSTS, SMELTING, SWORD_ENCHANTMENTS, TOOL_ENCHANTMENTS

INPUT, FUEL, OUTPUT = 0, 1, 2


class Furnace(Container):
    """Slots 0 input, 1 fuel, 2 output; ``burn`` ticks of fire left of ``burn_total``; ``cook`` ticks of the item in
    progress (done at ``COOK_TICKS``)."""

    def __init__(self):
        super().__init__(3)
        self.burn = 0
        self.burn_total = 0
        self.cook = 0

    def _can_cook(self) -> bool:
        src, out = self.slots[INPUT], self.slots[OUTPUT]
        if src is None or src.item not in SMELTING:
            return False
        result = SMELTING[src.item]
        return out is None or (out.item == result and out.count < out.kind.max_stack)

    def tick(self, emit: Callable[[str], None]) -> None:
        """One game tick, as Minecraft's furnace: light new fuel when there is something to cook, cook while lit,
        cool the progress down when the fire is out."""
        if self.burn > 0:
            self.burn -= 1
        can = self._can_cook()
        fuel = self.slots[FUEL]
        if self.burn == 0 and can and fuel is not None and fuel.item in FUEL_TICKS:
            self.burn = self.burn_total = FUEL_TICKS[fuel.item]
            fuel.count -= 1
            if fuel.count == 0:
                self.slots[FUEL] = None
        if self.burn > 0 and can:
            self.cook += 1
            if self.cook >= COOK_TICKS:
                self.cook = 0
                src = self.slots[INPUT]
                result = SMELTING[src.item]
                src.count -= 1
                if src.count == 0:
                    self.slots[INPUT] = None
                if self.slots[OUTPUT] is None:
                    self.slots[OUTPUT] = ItemStack(result, 1)
                else:
                    self.slots[OUTPUT].count += 1
                emit(f"smelt_item:{result}")
        elif self.cook > 0:
            self.cook = max(0, self.cook - 2)

    @property
    def lit(self) -> bool:
        return self.burn > 0


def tick_furnaces(block_entities: dict, emit: Callable[[str], None]) -> None:
    for be in block_entities.values():
        if isinstance(be, Furnace):
            be.tick(emit)


def enchant_offers(item: str, seed: int) -> tuple[tuple[str, int, int], ...]:
    """The table's three offers for an item: (enchantment, level, lapis cost); () for an item that takes none.
    Drawn from ``seed`` (the player's enchantment seed) so the same item shows the same offers until one is taken."""
    if item not in ENCHANTABLE:
        return ()
    pool = SWORD_ENCHANTMENTS if item.endswith("_sword") else TOOL_ENCHANTMENTS
    rng = np.random.default_rng([seed, len(item)])
    picks = rng.choice(len(pool), size=3, replace=len(pool) < 3)
    return tuple((pool[int(k)], 1 + i if i < 2 else 3, OFFER_COSTS[i]) for i, k in enumerate(picks))
