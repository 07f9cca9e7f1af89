"""An open screen: the mouse cursor, the stack it carries, the screen's own slots, and what a click does.

Click semantics are Minecraft's: a left click picks up a whole stack, puts the carried stack down, merges it
into a stack of the same item or swaps it with a different one; a right click picks up half a stack (rounded
up) or puts down one item; a click with sneak held moves the stack to the other section of the screen (player
inventory <-> the container or work slots; main inventory <-> hotbar on crafting screens). The output slot
only gives: a click takes one craft onto the cursor (if it fits), a shift-click crafts as many as fit into the
inventory. A click outside the window throws the carried stack (left) or one of it (right) into the world,
as Minecraft does; a click inside the window but on no slot does nothing. Closing the screen puts the carried
stack and whatever lies on a crafting grid, the enchanting table or the stonecutter back into the inventory
(what does not fit is thrown on the ground), so nothing is lost.
"""
from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ..items import Container, ItemStack
from . import layout
from .machines import FUEL, INPUT, OUTPUT, Furnace, enchant_offers
from .recipes import (CRAFTING, ENCHANTABLE, FUEL_TICKS, SMELTING, STONECUTTING, Recipe, fits, match)

if TYPE_CHECKING:
    from ..env import SimEnv
    from ..items import Inventory

CAMERA_SCALER = 360.0 / 2400.0       # MineRL: degrees of camera per pixel of mouse movement (1280x720 window)
PX_PER_DEGREE = (1.0 / CAMERA_SCALER) * layout.FRAME_H / 720.0   # 3.33 pixels of the 640x360 frame per degree
# Shift-moves into the player's inventory fill it as Minecraft's menus do: hotbar from the right, then the main
# rows from the bottom.
TO_INVENTORY_ORDER = tuple(range(8, -1, -1)) + tuple(range(35, 8, -1))
WORK_SLOTS = {"inventory": 4, "crafting_table": 9, "enchanting_table": 2, "stonecutter": 1}


def _same(a: ItemStack, b: ItemStack) -> bool:
    return a.item == b.item and a.tags == b.tags and a.damage == b.damage


class Screen:
    """``kind`` is one of layout.TITLES; ``machine`` is the furnace or chest container it shows (None for the
    others); ``work`` holds the screen's own slots (crafting grid, enchanting item + lapis, stonecutter input)."""

    def __init__(self, kind: str, pos: tuple | None = None, machine: Container | None = None, seed: int = 0):
        if kind not in layout.TITLES:
            raise ValueError(f"no screen called {kind!r}")
        self.kind, self.pos, self.machine = kind, pos, machine
        self.cursor = [layout.FRAME_W / 2.0, layout.FRAME_H / 2.0]     # Minecraft centres the mouse on opening
        self.carried: ItemStack | None = None
        self.book_open = False
        self.work = Container(WORK_SLOTS.get(kind, 0))
        self.selected: int | None = None        # the stonecutter's chosen cut
        self.enchant_seed = int(seed)

    # ------------------------------------------------------------------ what is where
    @property
    def side(self) -> int:
        return layout.GRID_SIDE.get(self.kind, 0)

    def widgets(self) -> tuple[layout.Widget, ...]:
        return layout.widgets(self.kind, self.book_open)

    def hovered(self) -> layout.Widget | None:
        return layout.hit(self.kind, self.book_open, *self.cursor)

    def _holder(self, inv: Inventory, section: str) -> tuple[list, int]:
        """(the list of slots holding a section, offset of its index 0)."""
        if section == "inventory":
            return inv.slots, 0
        if section in ("grid", "tool"):
            return self.work.slots, 0
        if section == "lapis":
            return self.work.slots, 1
        if section == "chest":
            return self.machine.slots, 0
        if isinstance(self.machine, Furnace):
            return self.machine.slots, {"input": INPUT, "fuel": FUEL, "output": OUTPUT}[section]
        if section == "input":
            return self.work.slots, 0
        raise KeyError(f"screen {self.kind!r} has no slot section {section!r}")

    def get(self, inv: Inventory, section: str, index: int = 0) -> ItemStack | None:
        if section == "output" and not isinstance(self.machine, Furnace):
            return self.output()
        slots, off = self._holder(inv, section)
        return slots[off + index]

    def _set(self, inv: Inventory, section: str, index: int, stack: ItemStack | None) -> None:
        slots, off = self._holder(inv, section)
        slots[off + index] = stack if stack is not None and stack.count > 0 else None

    def recipe(self) -> Recipe | None:
        return match(self.work.slots, self.side) if self.side else None

    def book(self) -> tuple[Recipe, ...]:
        """The recipes the book lists on this screen (those that fit its grid)."""
        return tuple(r for r in CRAFTING if fits(r, self.side))

    def cuts(self) -> tuple[tuple[str, int], ...]:
        src = self.work.slots[0] if self.kind == "stonecutter" else None
        return STONECUTTING.get(src.item, ()) if src is not None else ()

    def offers(self) -> tuple[tuple[str, int, int], ...]:
        tool = self.work.slots[0] if self.kind == "enchanting_table" else None
        if tool is None or tool.tags.get("enchantments"):
            return ()
        return enchant_offers(tool.item, self.enchant_seed)

    def output(self) -> ItemStack | None:
        """What the output slot shows now."""
        if self.side:
            r = self.recipe()
            return ItemStack(r.output, r.count) if r is not None else None
        if self.kind == "stonecutter":
            cuts = self.cuts()
            if self.selected is not None and self.selected < len(cuts):
                return ItemStack(*cuts[self.selected])
        if isinstance(self.machine, Furnace):
            return self.machine.slots[OUTPUT]
        return None

    # ------------------------------------------------------------------ the mouse
    def move_cursor(self, dpitch: float, dyaw: float) -> None:
        """VPT's GUI mode: the camera action moves the mouse; yaw right moves it right, pitch down moves it down."""
        self.cursor[0] = min(layout.FRAME_W - 1.0, max(0.0, self.cursor[0] + dyaw * PX_PER_DEGREE))
        self.cursor[1] = min(layout.FRAME_H - 1.0, max(0.0, self.cursor[1] + dpitch * PX_PER_DEGREE))

    def click(self, env: SimEnv, button: str, shift: bool = False) -> None:
        """A mouse click (``button`` "left" or "right") at the cursor."""
        w = self.hovered()
        where = w.section if w is not None else ("window" if self._inside() else "outside")
        env.emit(f"gui_click:{'shift' if shift else button}:{where}")
        inv = env.player.inventory
        if w is None:
            if where == "outside" and self.carried is not None:
                self._throw(env, button)
            return
        if w.kind == "button":
            self._press(env, w.section, w.index, shift)
        elif w.section == "output":
            self._take_output(env, inv, shift)
        elif shift:
            self._quick_move(env, inv, w.section, w.index)
        else:
            self._click_slot(env, inv, w.section, w.index, right=button != "left")

    def _inside(self) -> bool:
        x0, y0, x1, y1 = layout.window_rect(self.kind, self.book_open)
        return x0 <= self.cursor[0] < x1 and y0 <= self.cursor[1] < y1

    # ------------------------------------------------------------------ slots
    def _limit(self, section: str, stack: ItemStack) -> int:
        """How many of ``stack`` a slot of ``section`` takes (0: it refuses the item)."""
        if section == "fuel" and stack.item not in FUEL_TICKS:
            return 0
        if section == "lapis" and stack.item != "lapis_lazuli":
            return 0
        if section == "tool":
            return 1
        return stack.kind.max_stack

    def _click_slot(self, env: SimEnv, inv: Inventory, section: str, index: int, right: bool) -> None:
        """A plain click on a slot, as Minecraft does it: with nothing carried, a left click picks up the stack and
        a right click half of it (rounded up); carrying, a left click puts down as many as fit and a right click
        one, onto an empty slot or the same item; onto a different item either button swaps the two stacks."""
        s, c = self.get(inv, section, index), self.carried
        if c is None:
            if s is not None:
                n = (s.count + 1) // 2 if right else s.count
                self.carried = s.copy(n)
                s.count -= n
                self._set(inv, section, index, s)       # the slot empties when all of it is taken
                env.emit(f"take_item:{section}:{s.item}")
            return
        limit = self._limit(section, c)
        if limit == 0:
            return
        if s is not None and not _same(s, c):
            if c.count <= limit:
                self._set(inv, section, index, c)
                self.carried = s
                env.emit(f"put_item:{section}:{c.item}")
                env.emit(f"take_item:{section}:{s.item}")
            return
        n = min(1 if right else c.count, limit - (s.count if s is not None else 0))
        if n <= 0:
            return
        if s is None:
            self._set(inv, section, index, c.copy(n))
        else:
            s.count += n
        c.count -= n
        env.emit(f"put_item:{section}:{c.item}")
        if c.count == 0:
            self.carried = None

    def _quick_move(self, env: SimEnv, inv: Inventory, section: str, index: int) -> None:
        s = self.get(inv, section, index)
        if s is None:
            return
        if section != "inventory":
            left = inv.add(s, TO_INVENTORY_ORDER)
            moved = s.count - left
            if moved:
                s.count = left
                if left == 0:
                    self._set(inv, section, index, None)
                env.emit(f"take_item:{section}:{s.item}")
                env.emit(f"put_item:inventory:{s.item}")
            return
        target = self._quick_target(s)
        if target is None:          # main inventory <-> hotbar
            order = range(9, 36) if index < 9 else range(9)
            left = inv.add(s, order)
            if left != s.count:
                inv.slots[index] = s.copy(left) if left else None
                env.emit(f"put_item:inventory:{s.item}")
            return
        tsec, tindex = target
        if tsec == "chest":
            left = self.machine.add(s)
        else:
            t = self.get(inv, tsec, tindex)
            limit = self._limit(tsec, s)
            if t is None:
                n = min(limit, s.count)
                self._set(inv, tsec, tindex, s.copy(n))
            elif _same(t, s):
                n = max(0, min(s.count, limit - t.count))
                t.count += n
            else:
                n = 0
            left = s.count - n
        if left != s.count:
            inv.slots[index] = s.copy(left) if left else None
            env.emit(f"put_item:{tsec}:{s.item}")

    def _quick_target(self, s: ItemStack) -> tuple[str, int] | None:
        """Where a shift-click sends a stack from the player's inventory (None: to the other inventory part)."""
        k = self.kind
        if k == "chest":
            return "chest", 0
        if k == "furnace":
            if s.item in SMELTING:
                return "input", 0
            if s.item in FUEL_TICKS:
                return "fuel", 0
        if k == "enchanting_table":
            if s.item == "lapis_lazuli":
                return "lapis", 0
            if s.item in ENCHANTABLE and self.work.slots[0] is None:
                return "tool", 0
        if k == "stonecutter" and s.item in STONECUTTING:
            return "input", 0
        return None

    # ------------------------------------------------------------------ output
    def _take_output(self, env: SimEnv, inv: Inventory, shift: bool) -> None:
        if isinstance(self.machine, Furnace):        # a real slot that only gives
            if shift:
                self._quick_move(env, inv, "output", 0)
            elif self.carried is None and self.machine.slots[OUTPUT] is not None:
                self._click_slot(env, inv, "output", 0, right=False)
            return
        for _ in range(64 if shift else 1):
            out = self.output()
            if out is None:
                return
            if shift:
                if room(inv, out) < out.count:          # does not fit: Minecraft leaves the craft undone
                    return
                inv.add(out, TO_INVENTORY_ORDER)
            else:
                c = self.carried
                if c is not None and not (_same(c, out) and c.count + out.count <= c.kind.max_stack):
                    return
                if c is None:
                    self.carried = out
                else:
                    c.count += out.count
            self._consume_ingredients()
            env.emit(f"craft_item:{out.item}")
            env.emit(f"take_item:output:{out.item}")
            if shift:
                env.emit(f"put_item:inventory:{out.item}")

    def _consume_ingredients(self) -> None:
        n = self.side * self.side if self.side else 1
        for i in range(n):
            s = self.work.slots[i]
            if s is not None:
                s.count -= 1
                if s.count == 0:
                    self.work.slots[i] = None

    # ------------------------------------------------------------------ buttons
    def _press(self, env: SimEnv, section: str, index: int, shift: bool) -> None:
        inv = env.player.inventory
        if section == "book":
            self.book_open = not self.book_open
            env.emit("click_button:recipe_book")
        elif section == "recipe":
            book = self.book()
            if index < len(book):
                env.emit(f"click_recipe:{book[index].output}")
                if self._fill(inv, book[index], 64 if shift else 1):
                    env.emit(f"fill_recipe:{book[index].output}")
        elif section == "cut":
            cuts = self.cuts()
            if index < len(cuts):
                self.selected = index
                env.emit(f"select_recipe:{cuts[index][0]}")
        elif section == "offer":
            self._enchant(env, index)

    def _fill(self, inv: Inventory, r: Recipe, sets: int) -> bool:
        """The recipe book's click: clear a grid holding another recipe back into the inventory, then lay out
        up to ``sets`` crafts' worth of ingredients from the inventory. True if anything was placed."""
        if self.recipe() is not r:
            self._return_work(inv, None)
        cells = r.cells()
        placed = False
        for _ in range(sets):
            need = r.ingredients()
            if any(inv.count(it) < n for it, n in need.items()):
                break
            full = any(self.work.slots[i * self.side + j] is not None
                       and self.work.slots[i * self.side + j].count >= self.work.slots[i * self.side + j].kind.max_stack
                       for i, row in enumerate(cells) for j, it in enumerate(row) if it)
            if full:
                break
            for i, row in enumerate(cells):
                for j, it in enumerate(row):
                    if it is None:
                        continue
                    inv.remove(it, 1)
                    k = i * self.side + j
                    if self.work.slots[k] is None:
                        self.work.slots[k] = ItemStack(it, 1)
                    else:
                        self.work.slots[k].count += 1
            placed = True
        return placed

    def _enchant(self, env: SimEnv, index: int) -> None:
        offers = self.offers()
        lapis = self.work.slots[1]
        if index >= len(offers) or lapis is None or lapis.count < offers[index][2]:
            return
        name, level, cost = offers[index]
        tool = self.work.slots[0]
        tool.tags = {**tool.tags, "enchantments": {name: level}}
        lapis.count -= cost
        if lapis.count == 0:
            self.work.slots[1] = None
        self.enchant_seed += 1
        env.emit(f"enchant_item:{tool.item}")
        env.emit(f"enchantment:{name}:{level}")

    # ------------------------------------------------------------------ leaving
    def _throw(self, env: SimEnv, button: str) -> None:
        c = self.carried
        n = c.count if button == "left" else 1
        throw(env, c.copy(n))
        c.count -= n
        if c.count == 0:
            self.carried = None

    def _return_work(self, inv: Inventory, env: SimEnv | None) -> None:
        for i, s in enumerate(self.work.slots):
            if s is not None:
                left = inv.add(s)
                if left and env is not None:
                    throw(env, s.copy(left))
                    left = 0
                self.work.slots[i] = s.copy(left) if left else None

    def close(self, env: SimEnv) -> None:
        """Put the carried stack and the screen's own slots back into the inventory (or on the ground)."""
        inv = env.player.inventory
        if self.carried is not None:
            c = self.carried
            left = inv.pickup(c)
            if left:
                throw(env, c.copy(left))
            env.emit(f"return_item:{c.item}")
            self.carried = None
        self._return_work(inv, env)


def room(inv: Inventory, stack: ItemStack) -> int:
    """How many of ``stack`` the player's 36 slots can still take."""
    cap = stack.kind.max_stack
    return sum(cap if s is None else (cap - s.count if _same(s, stack) else 0) for s in inv.slots)


def throw(env: SimEnv, stack: ItemStack) -> None:
    """Throw a stack from the player's eyes the way Minecraft's drop does (picked up again after 2 s)."""
    p = env.player
    look = p.look()
    env.spawn_item(stack, p.eye - np.array([0, 0.3, 0]), vel=look * 0.3 + np.array([0, 0.1, 0]), pickup_delay=40)
    env.emit(f"drop:{stack.item}")
