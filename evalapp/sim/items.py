"""Items, stacks and containers.

The player's inventory is a :class:`Container` with Minecraft's slot layout (0-8 hotbar, 9-35 main)
plus the offhand and four armour slots. Chests are containers too, stored per block position in
``World.block_entities``; a crafting or furnace screen is one more container whose slots a GUI moves
stacks between, so craft tasks fit this model without changing it.

What an item does on a right click is data too: ``Item.use`` and ``Item.use_on_mob`` name a behaviour
in :mod:`evalapp.sim.uses`, so a new item is one ``_add`` line here, not a branch in the interaction code.
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

from ..suggest import did_you_mean
from .blocks import BLOCKS


@dataclass(frozen=True)
class Item:
    """An item type. ``places`` is the block a right-click puts down (block items, beds, buckets);
    ``use`` / ``use_on_mob`` are the keys of its right-click behaviours in ``uses.USES`` / ``uses.MOB_USES``
    (None: the click does nothing)."""

    name: str
    max_stack: int = 64
    tool: str | None = None       # pickaxe | axe | shovel | hoe | sword | shears
    tier: int = 0                 # 0 wood, 1 stone, 2 iron, 3 diamond (gold counts as 0 for harvesting)
    speed: float = 1.0            # mining speed multiplier on effective blocks
    damage: float = 1.0           # melee damage (hand = 1)
    cooldown: int = 0             # ticks for a full-strength swing (MC attack speed)
    places: str | None = None     # block placed by `use`
    armor: int = 0                # armour points
    armor_slot: str | None = None  # head | chest | legs | feet
    color: tuple = (200, 200, 200)  # icon base colour (RGB) for procedural icons
    max_damage: int = 0
    use: str | None = None        # behaviour of `use` (aimed at a block, a mob or the air)
    use_on_mob: str | None = None  # behaviour of `use` aimed at a mob, tried before ``use``


ITEM_LIST: list[Item] = []


def _add(name: str, **kw) -> None:
    if kw.get("places") is not None:
        kw.setdefault("use", "place")
    ITEM_LIST.append(Item(name, **kw))


# Block items: every block with a sensible item form places itself.
for _name in ("stone", "grass_block", "dirt", "cobblestone", "oak_planks", "sand", "gravel", "oak_log",
              "oak_leaves", "birch_log", "birch_leaves", "glass", "obsidian", "pumpkin", "carved_pumpkin",
              "snow_block", "chest", "coal_ore", "iron_ore", "crafting_table", "white_wool", "blue_wool",
              "mossy_cobblestone", "dandelion", "poppy", "cornflower", "oak_sapling", "bedrock", "seagrass",
              "grass"):
    _add(_name, places=_name)

_TIERS = {"wooden": (0, 2.0, (150, 110, 60)), "stone": (1, 4.0, (130, 130, 130)),
          "iron": (2, 6.0, (220, 220, 220)), "golden": (0, 12.0, (250, 210, 60)),
          "diamond": (3, 8.0, (90, 230, 220))}
_SWORD_DMG = {"wooden": 4, "stone": 5, "iron": 6, "golden": 4, "diamond": 7}
_AXE_DMG = {"wooden": 7, "stone": 9, "iron": 9, "golden": 7, "diamond": 9}
for _mat, (_tier, _speed, _col) in _TIERS.items():
    _add(f"{_mat}_pickaxe", max_stack=1, tool="pickaxe", tier=_tier, speed=_speed, damage=_tier + 2, cooldown=17, color=_col, max_damage=250)
    _add(f"{_mat}_axe", max_stack=1, tool="axe", tier=_tier, speed=_speed, damage=_AXE_DMG[_mat], cooldown=20, color=_col, max_damage=250)
    _add(f"{_mat}_shovel", max_stack=1, tool="shovel", tier=_tier, speed=_speed, damage=_tier + 1.5, cooldown=20, color=_col, max_damage=250)
    _add(f"{_mat}_hoe", max_stack=1, tool="hoe", use="till", tier=_tier, speed=_speed, damage=1, cooldown=5, color=_col, max_damage=250)
    _add(f"{_mat}_sword", max_stack=1, tool="sword", tier=_tier, speed=1.5, damage=_SWORD_DMG[_mat], cooldown=12, color=_col, max_damage=250)

for _part, _slot, _pts in (("helmet", "head", 3), ("chestplate", "chest", 8), ("leggings", "legs", 6), ("boots", "feet", 3)):
    _add(f"diamond_{_part}", max_stack=1, armor=_pts, armor_slot=_slot, color=(90, 230, 220))
    _add(f"iron_{_part}", max_stack=1, armor=max(1, _pts - 2), armor_slot=_slot, color=(220, 220, 220))

DYE_COLORS = {
    "white": (240, 240, 240), "orange": (240, 130, 30), "magenta": (200, 80, 190), "light_blue": (100, 170, 230),
    "yellow": (250, 220, 50), "lime": (120, 200, 30), "pink": (240, 150, 170), "gray": (70, 70, 75),
    "light_gray": (160, 160, 155), "cyan": (20, 140, 150), "purple": (130, 50, 180), "blue": (50, 60, 170),
    "brown": (120, 75, 40), "green": (80, 110, 25), "red": (170, 40, 35), "black": (25, 25, 30),
}
for _c, _rgb in DYE_COLORS.items():
    _add(f"{_c}_dye", color=_rgb, use_on_mob="dye")
    if f"{_c}_wool" not in [i.name for i in ITEM_LIST]:
        _add(f"{_c}_wool", color=_rgb)

_add("shears", max_stack=1, tool="shears", speed=1.5, color=(220, 220, 220), max_damage=238, use="carve",
     use_on_mob="shear")
_add("bow", max_stack=1, color=(140, 90, 40), max_damage=384, use="draw_bow")
_add("arrow", color=(200, 200, 200))
_add("flint_and_steel", max_stack=1, color=(120, 120, 120), max_damage=64, use="ignite")
_add("lead", color=(170, 130, 80), use_on_mob="leash")
_add("trident", max_stack=1, damage=9, cooldown=22, color=(90, 190, 170), max_damage=250, use="raise_trident")
_add("shield", max_stack=1, color=(150, 110, 60), max_damage=336, use="raise_shield")
_add("wheat_seeds", places="wheat", color=(90, 160, 40), use="sow")
_add("wheat", color=(220, 200, 90))
_add("white_bed", max_stack=1, places="white_bed_foot", color=(240, 240, 240), use="place_bed")
_add("bucket", max_stack=16, color=(200, 200, 200), use="fill_bucket")
_add("water_bucket", max_stack=1, places="water", color=(50, 90, 230), use="pour")
_add("lava_bucket", max_stack=1, places="lava", color=(240, 110, 20), use="pour")
_add("oak_boat", max_stack=1, color=(150, 110, 60), use="launch_boat")
_add("snowball", max_stack=16, color=(245, 250, 255))
_add("stick", color=(140, 100, 50))
_add("apple", color=(210, 30, 30), use="eat")
_add("coal", color=(30, 30, 30))
_add("iron_ingot", color=(220, 220, 220))
_add("diamond", color=(90, 230, 220))
_add("lapis_lazuli", color=(40, 70, 190))
_add("mutton", color=(200, 70, 70), use="eat")
_add("cooked_mutton", color=(150, 90, 50), use="eat")
_add("beef", color=(190, 50, 50), use="eat")
_add("rotten_flesh", color=(120, 90, 50))
_add("string", color=(240, 240, 240))
_add("spider_eye", color=(150, 30, 50))
_add("pumpkin_seeds", color=(220, 210, 150))
_add("oak_door", places="oak_door_lower", color=(160, 120, 70))
_add("birch_sapling", places="oak_sapling", color=(120, 170, 60))
_add("furnace", places="furnace", color=(120, 120, 120))
_add("enchanting_table", places="enchanting_table", color=(120, 30, 40))
_add("stonecutter", places="stonecutter", color=(130, 130, 130))
_add("ladder", color=(150, 110, 60))
_add("cooked_beef", color=(140, 80, 45), use="eat")
# what the stonecutter makes (items only: this world does not place slabs, stairs or walls)
for _name, _col in (("stone_slab", (150, 150, 150)), ("stone_stairs", (135, 135, 135)),
                    ("stone_bricks", (125, 125, 125)), ("stone_brick_slab", (120, 120, 120)),
                    ("stone_brick_stairs", (115, 115, 115)), ("stone_brick_wall", (110, 110, 110)),
                    ("chiseled_stone_bricks", (140, 140, 140)), ("cobblestone_slab", (105, 105, 105)),
                    ("cobblestone_stairs", (100, 100, 100)), ("cobblestone_wall", (95, 95, 95))):
    _add(_name, color=_col)

ITEMS: dict[str, Item] = {i.name: i for i in ITEM_LIST}
ITEM_NAMES: tuple[str, ...] = tuple(ITEMS)
HAND = Item("air", damage=1.0, cooldown=5)
assert all(i.places is None or i.places in BLOCKS for i in ITEM_LIST)


def get_item(name: str) -> Item:
    """The :class:`Item` of a name; ``"air"`` is the empty hand. Unknown names get a "did you mean"."""
    if name in ("air", "", None):
        return HAND
    try:
        return ITEMS[name]
    except KeyError:
        raise KeyError(f"unknown item {name!r}{did_you_mean(name, ITEMS, n=3)}") from None


@dataclass
class ItemStack:
    """A stack in a slot. ``damage`` is tool wear; ``tags`` holds enchantments etc. (e.g. {"riptide": 1})."""

    item: str
    count: int = 1
    damage: int = 0
    tags: dict = field(default_factory=dict)

    def __post_init__(self):
        get_item(self.item)   # validates the name
        if self.count < 1:
            raise ValueError(f"stack of {self.item} needs count >= 1, got {self.count}")

    @property
    def kind(self) -> Item:
        return get_item(self.item)

    def copy(self, count: int | None = None) -> "ItemStack":
        """The same item, wear and tags (their own dict), ``count`` of it (default: as many as this stack)."""
        return ItemStack(self.item, self.count if count is None else count, self.damage, dict(self.tags))


class Container:
    """A fixed number of slots holding :class:`ItemStack` or None. Chests (and crafting grids and furnaces)
    are containers; GUI screens move stacks between two containers."""

    def __init__(self, size: int):
        self.slots: list[ItemStack | None] = [None] * size

    def __len__(self):
        return len(self.slots)

    def count(self, item: str) -> int:
        return sum(s.count for s in self.slots if s is not None and s.item == item)

    def add(self, stack: ItemStack, order: Sequence[int] | None = None) -> int:
        """Merge ``stack`` into the container (existing stacks first, then empty slots, in ``order``).
        Returns how many items did not fit."""
        order = range(len(self.slots)) if order is None else order
        left = stack.count
        cap = stack.kind.max_stack
        for i in order:
            s = self.slots[i]
            if s is not None and s.item == stack.item and s.tags == stack.tags and s.count < cap:
                n = min(cap - s.count, left)
                s.count += n
                left -= n
                if left == 0:
                    return 0
        for i in order:
            if self.slots[i] is None:
                n = min(cap, left)
                self.slots[i] = stack.copy(n)
                left -= n
                if left == 0:
                    return 0
        return left

    def remove(self, item: str, count: int = 1) -> int:
        """Take up to ``count`` of ``item``; returns how many were taken."""
        taken = 0
        for i, s in enumerate(self.slots):
            if s is not None and s.item == item and taken < count:
                n = min(s.count, count - taken)
                s.count -= n
                taken += n
                if s.count == 0:
                    self.slots[i] = None
        return taken


ARMOR_SLOTS = ("head", "chest", "legs", "feet")
HOTBAR_SLOTS = 9            # slots 0-8: the hotbar (keys hotbar.1 .. hotbar.9)
MAIN_SLOT0 = HOTBAR_SLOTS   # slots 9-35: the main inventory
INVENTORY_SLOTS = 36


class Inventory(Container):
    """The player's 36 slots (0-8 hotbar, 9-35 main), the offhand and armour, the selected hotbar slot."""

    HOTBAR = HOTBAR_SLOTS

    def __init__(self):
        super().__init__(INVENTORY_SLOTS)
        self.offhand: ItemStack | None = None
        self.armor: dict[str, ItemStack | None] = {k: None for k in ARMOR_SLOTS}
        self.selected = 0

    # -- hands -------------------------------------------------------------------------------------
    @property
    def mainhand(self) -> ItemStack | None:
        return self.slots[self.selected]

    @mainhand.setter
    def mainhand(self, stack: ItemStack | None):
        self.slots[self.selected] = stack

    def hand(self, which: str) -> ItemStack | None:
        return self.mainhand if which == "mainhand" else self.offhand

    def set_hand(self, which: str, stack: ItemStack | None) -> None:
        if which == "mainhand":
            self.mainhand = stack
        else:
            self.offhand = stack

    def consume(self, which: str, n: int = 1) -> None:
        """Use up ``n`` of the stack in a hand (placing a block, using dye)."""
        s = self.hand(which)
        if s is None:
            return
        s.count -= n
        if s.count <= 0:
            self.set_hand(which, None)

    def swap_hands(self) -> None:
        self.slots[self.selected], self.offhand = self.offhand, self.slots[self.selected]

    def pickup(self, stack: ItemStack) -> int:
        """Add a picked-up stack as Minecraft does (offhand if it matches, hotbar first). Returns leftover."""
        left = stack.count
        if self.offhand is not None and self.offhand.item == stack.item and self.offhand.tags == stack.tags:
            n = min(self.offhand.kind.max_stack - self.offhand.count, left)
            self.offhand.count += n
            left -= n
        if left:
            left = self.add(stack.copy(left))
        return left

    def total(self, item: str) -> int:
        n = self.count(item)
        if self.offhand is not None and self.offhand.item == item:
            n += self.offhand.count
        return n

    def armor_points(self) -> int:
        return sum(s.kind.armor for s in self.armor.values() if s is not None)

    def counts(self) -> dict[str, int]:
        """MineRL-style inventory observation: every item name -> count held (slots + offhand)."""
        out = dict.fromkeys(ITEM_NAMES, 0)
        for s in self.slots:
            if s is not None:
                out[s.item] += s.count
        if self.offhand is not None:
            out[self.offhand.item] += self.offhand.count
        return out
