"""What the screens make, as data: shaped crafting recipes, furnace smelting and fuel, stonecutter cuts, and
the enchantments the table offers.

A shaped recipe is a pattern of rows (one character per cell, ``" "`` empty) and a key from character to item;
it matches a grid whose non-empty cells, trimmed to their bounding box, equal the pattern or its mirror image,
as in Minecraft. Shapeless recipes (one log -> four planks) are patterns of one cell.
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from ..items import ItemStack


@dataclass(frozen=True)
class Recipe:
    output: str
    count: int
    pattern: tuple[str, ...]
    key: tuple[tuple[str, str], ...]

    @property
    def width(self) -> int:
        return max(len(r) for r in self.pattern)

    @property
    def height(self) -> int:
        return len(self.pattern)

    def cells(self) -> list[list[str | None]]:
        """The pattern as rows of item names (None = empty), padded to ``width``."""
        k = dict(self.key)
        return [[k.get(c) for c in r.ljust(self.width)] for r in self.pattern]

    def ingredients(self) -> dict[str, int]:
        """Item -> how many one craft consumes."""
        out: dict[str, int] = {}
        for row in self.cells():
            for it in row:
                if it is not None:
                    out[it] = out.get(it, 0) + 1
        return out


def _r(output: str, count: int, *pattern: str, **key: str) -> Recipe:
    return Recipe(output, count, tuple(pattern), tuple(sorted(key.items())))


# The recipe book lists them in this order. What the six GUI tasks and their experts need (planks, sticks, the
# crafting table, ladders), and the items other tasks hand out, made the way Minecraft makes them.
CRAFTING: tuple[Recipe, ...] = (
    _r("oak_planks", 4, "L", L="oak_log"),
    _r("stick", 4, "P", "P", P="oak_planks"),
    _r("crafting_table", 1, "PP", "PP", P="oak_planks"),
    _r("ladder", 3, "S S", "SSS", "S S", S="stick"),
    _r("chest", 1, "PPP", "P P", "PPP", P="oak_planks"),
    _r("furnace", 1, "CCC", "C C", "CCC", C="cobblestone"),
    _r("wooden_pickaxe", 1, "PPP", " S ", " S ", P="oak_planks", S="stick"),
    _r("wooden_axe", 1, "PP", "PS", " S", P="oak_planks", S="stick"),
    _r("wooden_shovel", 1, "P", "S", "S", P="oak_planks", S="stick"),
    _r("wooden_sword", 1, "P", "P", "S", P="oak_planks", S="stick"),
    _r("stone_pickaxe", 1, "CCC", " S ", " S ", C="cobblestone", S="stick"),
    _r("oak_boat", 1, "P P", "PPP", P="oak_planks"),
    _r("bucket", 1, "I I", " I ", I="iron_ingot"),
    _r("shears", 1, " I", "I ", I="iron_ingot"),
    _r("white_bed", 1, "WWW", "PPP", W="white_wool", P="oak_planks"),
)
RECIPES: dict[str, Recipe] = {r.output: r for r in CRAFTING}


def _trim(grid: Sequence[ItemStack | None], side: int) -> list[list[str | None]]:
    rows = [[grid[r * side + c].item if grid[r * side + c] is not None else None for c in range(side)]
            for r in range(side)]
    used_r = [i for i, row in enumerate(rows) if any(row)]
    used_c = [j for j in range(side) if any(rows[i][j] for i in range(side))]
    if not used_r:
        return []
    return [row[used_c[0]:used_c[-1] + 1] for row in rows[used_r[0]:used_r[-1] + 1]]


def match(grid: Sequence[ItemStack | None], side: int) -> Recipe | None:
    """The recipe a ``side`` x ``side`` crafting grid (row-major) makes, or None."""
    shape = _trim(grid, side)
    if not shape:
        return None
    for r in CRAFTING:
        cells = r.cells()
        if shape == cells or shape == [row[::-1] for row in cells]:
            return r
    return None


def fits(recipe: Recipe, side: int) -> bool:
    return recipe.width <= side and recipe.height <= side


# ---- furnace ------------------------------------------------------------------------------------------
COOK_TICKS = 200                    # Minecraft: 10 s an item
SMELTING: dict[str, str] = {"mutton": "cooked_mutton", "beef": "cooked_beef", "iron_ore": "iron_ingot",
                            "sand": "glass", "cobblestone": "stone"}
FUEL_TICKS: dict[str, int] = {"coal": 1600, "oak_log": 300, "birch_log": 300, "oak_planks": 300,
                              "crafting_table": 300, "stick": 100}

# ---- stonecutter: input -> (output, count) in the order of its list ---------------------------------------
STONECUTTING: dict[str, tuple[tuple[str, int], ...]] = {
    "stone": (("stone_slab", 2), ("stone_stairs", 1), ("stone_bricks", 1), ("stone_brick_slab", 2),
              ("stone_brick_stairs", 1), ("stone_brick_wall", 1), ("chiseled_stone_bricks", 1)),
    "cobblestone": (("cobblestone_slab", 2), ("cobblestone_stairs", 1), ("cobblestone_wall", 1)),
}

# ---- enchanting: what the three offers draw from, and each offer's lapis cost ------------------------------
ENCHANTABLE = ("diamond_sword", "iron_sword", "stone_sword", "wooden_sword", "golden_sword", "diamond_pickaxe",
               "iron_pickaxe", "diamond_axe", "bow", "trident")
SWORD_ENCHANTMENTS = ("sharpness", "smite", "bane_of_arthropods", "knockback", "fire_aspect", "looting",
                      "unbreaking")
TOOL_ENCHANTMENTS = ("efficiency", "unbreaking", "fortune", "silk_touch")
OFFER_COSTS = (1, 2, 3)
