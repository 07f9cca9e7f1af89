"""The inventory and container screens: opening and closing them, the mouse while one is open, and the
furnaces ticking.

``inventory`` opens the player's inventory (2x2 crafting grid, recipe book); ``use`` on a placed crafting table,
furnace, enchanting table, stonecutter or chest opens its screen; ``ESC`` or ``inventory`` closes it. While a
screen is open the camera moves the cursor (VPT's GUI mode), ``attack`` is a left click, ``use`` a right click,
sneak + click a shift-click, and the movement keys do nothing. :mod:`.state` holds the click rules,
:mod:`.recipes` the recipes as data, :mod:`.machines` the furnace and the enchanting offers, :mod:`.layout` the
geometry and :mod:`.draw` the pictures.
"""
from __future__ import annotations

from typing import TYPE_CHECKING

from ..items import Container, ItemStack
from .machines import Furnace, tick_furnaces
from .state import PX_PER_DEGREE, Screen  # noqa: F401

if TYPE_CHECKING:
    from ..env import SimEnv

SCREEN_BLOCKS = ("crafting_table", "furnace", "enchanting_table", "stonecutter", "chest")


def open_screen(env: SimEnv, kind: str, pos: tuple | None = None) -> Screen:
    """Open ``kind``'s screen (for a block at ``pos``: its container is created the first time)."""
    p, w = env.player, env.world
    if p.gui is not None:
        close_screen(env)
    machine = None
    if kind in ("furnace", "chest"):
        machine = w.block_entities.get(pos)
        if machine is None or isinstance(machine, Furnace) != (kind == "furnace"):   # a block replaced since
            machine = Furnace() if kind == "furnace" else Container(27)
            w.block_entities[pos] = machine
    p.gui = Screen(kind, pos, machine, seed=p.enchant_seed)
    p.open_container = pos
    env.emit(f"open_screen:{kind}")
    if kind == "chest":
        env.emit("open_container:chest")
    return p.gui


def close_screen(env: SimEnv) -> None:
    p = env.player
    g = p.gui
    if g is None:
        return
    g.close(env)
    p.enchant_seed = g.enchant_seed
    p.gui = None
    p.open_container = None
    env.emit(f"close_screen:{g.kind}")


def handle(env: SimEnv, held: dict, pressed: dict, dpitch: float, dyaw: float) -> None:
    """One step of input while a screen is open."""
    g = env.player.gui
    if pressed["ESC"] or pressed["inventory"]:
        close_screen(env)
        return
    g.move_cursor(dpitch, dyaw)
    shift = bool(held["sneak"])
    if pressed["attack"]:
        g.click(env, "left", shift)
    if pressed["use"]:
        g.click(env, "right", shift)


def world_tick(env: SimEnv) -> None:
    tick_furnaces(env.world.block_entities, env.emit)


def gui_info(env: SimEnv) -> dict | None:
    """The open screen for ``info["gui"]``: its name, the cursor, the carried stack and every slot's contents."""
    g = env.player.gui
    if g is None:
        return None
    inv = env.player.inventory

    def d(s: ItemStack | None) -> dict | None:
        return None if s is None else {"type": s.item, "quantity": s.count}
    slots: dict = {}
    for wd in g.widgets():
        if wd.kind == "slot" and wd.section != "inventory":
            slots.setdefault(wd.section, []).append(d(g.get(inv, wd.section, wd.index)))
    return {"screen": g.kind, "cursor": [float(g.cursor[0]), float(g.cursor[1])], "carried": d(g.carried),
            "recipe_book": g.book_open, "slots": slots}
