"""Block registry: ids, hardness, tool effectiveness, drops, shapes.

Blocks are small integers (uint8) so that the voxel grid is a plain NumPy array the numba ray caster
and the collision code can read. Everything per block the kernels need is flattened into lookup
tables (``SHAPE``, ``BOX``, ``SOLID`` ...) built once at import.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..suggest import did_you_mean

# Shapes the renderer and collision code understand.
SHAPE_NONE = 0     # air: rays pass, no collision
SHAPE_CUBE = 1     # full cube (may have cut-out texels, e.g. leaves)
SHAPE_CROSS = 2    # two diagonal planes (grass, flowers, seagrass, wheat, fire)
SHAPE_BOX = 3      # axis-aligned box inside the cell (farmland, bed, door)
SHAPE_LIQUID = 4   # water / lava: translucent volume


@dataclass(frozen=True)
class Block:
    """One block type. ``tool`` is the tool class that mines it fast; ``needs_tool`` means
    it drops nothing (and breaks slowly) without it, as stone does without a pickaxe."""

    name: str
    hardness: float = 1.0            # seconds-ish: MC hardness; < 0 unbreakable
    tool: str | None = None          # "pickaxe" | "axe" | "shovel" | "hoe" | "shears" | "sword"
    needs_tool: bool = False
    min_tier: int = 0                # 0 wood/gold, 1 stone, 2 iron, 3 diamond
    drops: tuple = ()                # ((item, count, probability), ...); () -> drops itself
    shape: int = SHAPE_CUBE
    box: tuple = (0.0, 0.0, 0.0, 1.0, 1.0, 1.0)   # (x0, y0, z0, x1, y1, z1) for SHAPE_BOX
    solid: bool = True               # collides with entities
    opaque: bool = True              # hides sky light (for the cave shading)
    flammable: bool = False
    replaceable: bool = False        # placing a block into this cell replaces it (grass, water, fire)
    waterlogged: bool = False        # rendered inside water (seagrass)
    facing: bool = False             # has a front face chosen by the meta byte (carved pumpkin)
    drops_nothing: bool = False
    textures: dict = field(default_factory=dict)   # face -> texture name; keys all|top|bottom|side|front


def _b(name: str, **kw):
    return Block(name, **kw)


PLANT = dict(hardness=0.0, shape=SHAPE_CROSS, solid=False, opaque=False, replaceable=True)

# Order fixes the ids; append only (ids are stored in saved worlds and tests).
BLOCK_LIST: list[Block] = [
    _b("air", hardness=-1, shape=SHAPE_NONE, solid=False, opaque=False, replaceable=True),
    _b("stone", hardness=1.5, tool="pickaxe", needs_tool=True, drops=(("cobblestone", 1, 1.0),)),
    _b("grass_block", hardness=0.6, tool="shovel", drops=(("dirt", 1, 1.0),),
       textures=dict(top="grass_top", bottom="dirt", side="grass_side")),
    _b("dirt", hardness=0.5, tool="shovel"),
    _b("cobblestone", hardness=2.0, tool="pickaxe", needs_tool=True),
    _b("oak_planks", hardness=2.0, tool="axe", flammable=True),
    _b("bedrock", hardness=-1),
    _b("sand", hardness=0.5, tool="shovel"),
    _b("gravel", hardness=0.6, tool="shovel"),
    _b("oak_log", hardness=2.0, tool="axe", flammable=True,
       textures=dict(top="oak_log_top", bottom="oak_log_top", side="oak_log")),
    _b("oak_leaves", hardness=0.2, tool="hoe", opaque=False, flammable=True,
       drops=(("oak_sapling", 1, 0.05), ("apple", 1, 0.005))),
    _b("birch_log", hardness=2.0, tool="axe", flammable=True,
       textures=dict(top="birch_log_top", bottom="birch_log_top", side="birch_log")),
    _b("birch_leaves", hardness=0.2, tool="hoe", opaque=False, flammable=True,
       drops=(("birch_sapling", 1, 0.05),)),
    _b("glass", hardness=0.3, opaque=False, drops_nothing=True),
    _b("water", hardness=-1, shape=SHAPE_LIQUID, solid=False, opaque=False, replaceable=True),
    _b("lava", hardness=-1, shape=SHAPE_LIQUID, solid=False, opaque=False, replaceable=True),
    _b("obsidian", hardness=50.0, tool="pickaxe", needs_tool=True, min_tier=3),
    _b("grass", **PLANT, drops=(("wheat_seeds", 1, 0.125),), flammable=True),
    _b("dandelion", **PLANT),
    _b("poppy", **PLANT),
    _b("cornflower", **PLANT),
    _b("seagrass", **{**PLANT, "replaceable": True}, waterlogged=True, drops_nothing=True),
    _b("farmland", hardness=0.6, tool="shovel", shape=SHAPE_BOX, box=(0, 0, 0, 1, 15 / 16, 1),
       drops=(("dirt", 1, 1.0),), textures=dict(top="farmland", bottom="dirt", side="dirt")),
    _b("wheat", **{**PLANT, "replaceable": False}, drops=(("wheat_seeds", 1, 1.0),)),
    _b("pumpkin", hardness=1.0, tool="axe", facing=True,
       textures=dict(top="pumpkin_top", bottom="pumpkin_top", side="pumpkin_side", front="pumpkin_side")),
    _b("carved_pumpkin", hardness=1.0, tool="axe", facing=True,
       textures=dict(top="pumpkin_top", bottom="pumpkin_top", side="pumpkin_side", front="carved_pumpkin")),
    _b("snow_block", hardness=0.2, tool="shovel", needs_tool=True, drops=(("snowball", 4, 1.0),)),
    _b("white_bed_foot", hardness=0.2, shape=SHAPE_BOX, box=(0, 0, 0, 1, 9 / 16, 1), opaque=False,
       drops=(("white_bed", 1, 1.0),), textures=dict(top="bed_foot_top", bottom="oak_planks", side="bed_side")),
    _b("white_bed_head", hardness=0.2, shape=SHAPE_BOX, box=(0, 0, 0, 1, 9 / 16, 1), opaque=False,
       drops_nothing=True, textures=dict(top="bed_head_top", bottom="oak_planks", side="bed_side")),
    _b("oak_door_lower", hardness=3.0, tool="axe", shape=SHAPE_BOX, box=(0, 0, 0, 1, 1, 3 / 16), opaque=False,
       drops=(("oak_door", 1, 1.0),), textures=dict(all="door_lower")),
    _b("oak_door_upper", hardness=3.0, tool="axe", shape=SHAPE_BOX, box=(0, 0, 0, 1, 1, 3 / 16), opaque=False,
       drops_nothing=True, textures=dict(all="door_upper")),
    _b("oak_door_lower_open", hardness=3.0, tool="axe", shape=SHAPE_BOX, box=(0, 0, 0, 3 / 16, 1, 1),
       opaque=False, drops=(("oak_door", 1, 1.0),), textures=dict(all="door_lower")),
    _b("oak_door_upper_open", hardness=3.0, tool="axe", shape=SHAPE_BOX, box=(0, 0, 0, 3 / 16, 1, 1),
       opaque=False, drops_nothing=True, textures=dict(all="door_upper")),
    _b("chest", hardness=2.5, tool="axe", shape=SHAPE_BOX, box=(1 / 16, 0, 1 / 16, 15 / 16, 14 / 16, 15 / 16),
       opaque=False, facing=True, textures=dict(top="chest_top", bottom="chest_top", side="chest_side", front="chest_front")),
    _b("fire", hardness=0.0, shape=SHAPE_CROSS, solid=False, opaque=False, replaceable=True, drops_nothing=True),
    _b("coal_ore", hardness=3.0, tool="pickaxe", needs_tool=True, drops=(("coal", 1, 1.0),)),
    _b("iron_ore", hardness=3.0, tool="pickaxe", needs_tool=True, min_tier=1),
    _b("crafting_table", hardness=2.5, tool="axe", flammable=True,
       textures=dict(top="crafting_table_top", bottom="oak_planks", side="crafting_table_side")),
    _b("white_wool", hardness=0.8, tool="shears", flammable=True),
    _b("blue_wool", hardness=0.8, tool="shears", flammable=True),
    _b("mossy_cobblestone", hardness=2.0, tool="pickaxe", needs_tool=True),
    _b("oak_sapling", **PLANT),
    _b("furnace", hardness=3.5, tool="pickaxe", needs_tool=True, facing=True,
       textures=dict(top="furnace_top", bottom="furnace_top", side="furnace_side", front="furnace_front")),
    _b("enchanting_table", hardness=5.0, tool="pickaxe", needs_tool=True, shape=SHAPE_BOX,
       box=(0, 0, 0, 1, 12 / 16, 1), opaque=False,
       textures=dict(top="enchanting_table_top", bottom="obsidian", side="enchanting_table_side")),
    _b("stonecutter", hardness=3.5, tool="pickaxe", needs_tool=True, shape=SHAPE_BOX, box=(0, 0, 0, 1, 9 / 16, 1),
       opaque=False, textures=dict(top="stonecutter_top", bottom="stonecutter_bottom", side="stonecutter_side")),
]

BLOCKS: dict[str, int] = {b.name: i for i, b in enumerate(BLOCK_LIST)}
N_BLOCKS = len(BLOCK_LIST)
assert N_BLOCKS < 256


def block_id(name: str) -> int:
    """The id of a block name, with a "did you mean" on a typo."""
    try:
        return BLOCKS[name]
    except KeyError:
        raise KeyError(f"unknown block {name!r}{did_you_mean(name, BLOCKS, n=3)}") from None


def block_name(bid: int) -> str:
    return BLOCK_LIST[int(bid)].name


AIR = BLOCKS["air"]
WATER = BLOCKS["water"]
LAVA = BLOCKS["lava"]

# ---- lookup tables for the kernels -------------------------------------------------------------
SHAPE = np.array([b.shape for b in BLOCK_LIST], dtype=np.uint8)
SOLID = np.array([b.solid for b in BLOCK_LIST], dtype=np.bool_)
OPAQUE = np.array([b.opaque and b.shape == SHAPE_CUBE for b in BLOCK_LIST], dtype=np.bool_)
WATERLIKE = np.array([b.name == "water" or b.waterlogged for b in BLOCK_LIST], dtype=np.bool_)
BOX = np.array([b.box if b.shape == SHAPE_BOX else (0, 0, 0, 1, 1, 1) for b in BLOCK_LIST], dtype=np.float32)
FLAMMABLE = np.array([b.flammable for b in BLOCK_LIST], dtype=np.bool_)
REPLACEABLE = np.array([b.replaceable for b in BLOCK_LIST], dtype=np.bool_)
FACING = np.array([b.facing for b in BLOCK_LIST], dtype=np.bool_)

# Faces: 0 -x, 1 +x, 2 -y (bottom), 3 +y (top), 4 -z, 5 +z.  Meta byte for facing blocks = face index.
FACE_NEG_X, FACE_POS_X, FACE_BOTTOM, FACE_TOP, FACE_NEG_Z, FACE_POS_Z = range(6)
FACE_FRONT = 6     # the 7th texture of a facing block: its front, drawn on the face its meta byte names
FACE_NORMALS = ((-1, 0, 0), (1, 0, 0), (0, -1, 0), (0, 1, 0), (0, 0, -1), (0, 0, 1))
OPPOSITE_FACE = (FACE_POS_X, FACE_NEG_X, FACE_TOP, FACE_BOTTOM, FACE_POS_Z, FACE_NEG_Z)


def face_texture_names(b: Block) -> list[str]:
    """The six face textures (plus the front face as a 7th) of a block."""
    t = b.textures
    base = t.get("all", b.name)
    side = t.get("side", base)
    faces = [side, side, t.get("bottom", base), t.get("top", base), side, side, t.get("front", side)]
    return faces
