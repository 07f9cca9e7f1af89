"""Experts for the build tasks: build_pillar, dig_three_down_and_fill_one_up, build_gate.

Placing works as for a player: aim the crosshair at the face of a block next to the target cell
(the new block goes in front of that face) and right-click once. ``aim_for_cell`` finds a face of
a neighbour that the crosshair can reach from where the player stands; when none can (the top of a
pillar above eye height) the expert jumps and clicks at the top of the jump.
"""
from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np

from ..actions import noop
from ..blocks import FACE_NORMALS, REPLACEABLE, SOLID
from ..raycast import ray_block
from .base import Expert, angles_to, look_at, register_expert, turn_towards, walk_to

if TYPE_CHECKING:
    from ..env import SimEnv

REACH = 4.4
PLANTS = ("grass", "dandelion", "poppy", "cornflower")


def _feet(env: SimEnv) -> tuple[int, int, int]:
    p = env.player
    return int(math.floor(p.pos[0])), int(math.floor(p.pos[1] + 1e-6)), int(math.floor(p.pos[2]))


def aim_for_cell(env: SimEnv, cell: tuple[int, int, int],
                 eye: np.ndarray | None = None) -> tuple[np.ndarray, tuple[tuple[int, int, int], int]] | None:
    """(aim_point, (neighbour, face)) for placing into ``cell`` from ``eye``, or None if no face of a
    solid neighbour is in reach and in sight. A plant in the target cell is fine (it gets replaced);
    a plant in the way gives (aim_point, (plant_cell, -1)): break it first."""
    p = env.player
    eye = p.eye if eye is None else eye
    x, y, z = cell
    blocked = None
    for fi, n in enumerate(FACE_NORMALS):
        nb = (x - n[0], y - n[1], z - n[2])           # the neighbour whose face ``fi`` looks at the cell
        if not SOLID[env.world.get(*nb)]:
            continue
        for off in ((0, 0), (0.25, 0.25), (-0.25, 0.25), (0.25, -0.25), (-0.25, -0.25)):
            pt = np.array([x + 0.5, y + 0.5, z + 0.5]) - np.array(n, np.float64) * 0.5
            axes = [k for k in range(3) if n[k] == 0]
            pt[axes[0]] += off[0]
            pt[axes[1]] += off[1]
            d = pt - eye
            dist = float(np.linalg.norm(d))
            if dist > REACH:
                continue
            hit = ray_block(env.world, eye, d / dist, REACH + 0.3)
            if hit is None:
                continue
            if tuple(hit[:3]) == nb and hit[3] == fi:
                return pt, (nb, fi)
            if tuple(hit[:3]) == tuple(cell) and REPLACEABLE[env.world.get(*cell)]:
                return pt, (tuple(cell), hit[3])
            if blocked is None and env.world.name(*hit[:3]) in PLANTS:
                blocked = (pt, (tuple(hit[:3]), -1))         # a weed in the line of sight: clear it first
    return blocked


class Builder(Expert):
    """Shared moves: fresh right-clicks, aiming at a cell's neighbour face, clearing plants in the way."""

    def click(self, a: dict, key: str = "use", gap: int = 2) -> dict:
        if self.t - self.mem.get(f"last_{key}", -99) > gap:
            a[key] = 1
            self.mem[f"last_{key}"] = self.t
        return a

    def place(self, env: SimEnv, cell: tuple[int, int, int], allow_jump: bool = True) -> dict | None:
        """An action that works towards placing the held block into ``cell``."""
        p = env.player
        a = noop()
        found = aim_for_cell(env, cell)
        if found is None:
            if not allow_jump:
                return None
            # not reachable from the ground: look at the cell's floor face and jump
            pt = np.array(cell, np.float64) + (0.5, 0.0, 0.5)
            a["camera"] = look_at(env, pt)
            if p.body.on_ground and self.t - self.mem.get("jumped", -99) > 12:
                a["jump"] = 1
                self.mem["jumped"] = self.t
            return a
        pt, (nb, face) = found
        a["camera"] = look_at(env, pt)
        kind, thing, _ = env.target()
        if face == -1:
            if kind == "block" and tuple(thing[:3]) == nb:
                a["attack"] = 1
            return a
        if kind == "block":
            tc = tuple(thing[:3])
            steady = float(np.abs(a["camera"]).max()) < 1.5       # this step's turn moves the crosshair first
            if steady and ((tc == nb and thing[3] == face) or (tc == tuple(cell) and REPLACEABLE[env.world.get(*cell)])):
                self.click(a, gap=5)                 # a placing pace a player keeps
            elif env.world.name(*tc) in PLANTS and tc != tuple(cell):
                a["attack"] = 1                      # a flower or weed in the line of sight
        return a


# ------------------------------------------------------------------------------------- build_pillar
PILLAR_TARGET = 12


@register_expert("build_pillar")
class BuildPillarExpert(Builder):
    """Look straight down, then jump and place a dirt block under the feet at the top of each jump
    (the classic pillar jump), up to ``PILLAR_TARGET`` blocks; then look out over the plains."""

    def act(self, obs: dict[str, Any], env: SimEnv) -> dict:
        p = env.player
        a = noop()
        if self.mem.get("placed", 0) >= PILLAR_TARGET or p.inventory.mainhand is None:
            a["camera"] = np.array([np.clip(0 - p.pitch, -10, 10), 4.0 if abs(p.pitch) < 20 else 0.0])
            return a
        if p.pitch < 85:
            a["camera"] = turn_towards(env, None, 90.0, max_turn=12.0)
            return a
        a["camera"] = turn_towards(env, None, 90.0)
        fx, fy, fz = _feet(env)
        if p.body.on_ground:
            self.mem["ground"] = fy
            a["jump"] = 1
            return a
        g = self.mem.get("ground")
        if g is not None and p.pos[1] >= g + 1.02 and env.world.get(fx, g, fz) == 0:
            kind, thing, _ = env.target()
            if kind == "block" and tuple(thing[:3]) == (fx, g - 1, fz) and thing[3] == 3:
                self.click(a)
                self.mem["placed"] = self.mem.get("placed", 0) + 1
        return a


# ------------------------------------------------------------------- dig_three_down_and_fill_one_up
@register_expert("dig_three_down_and_fill_one_up")
class DigThreeFillOneExpert(Builder):
    """Look down and dig the block under the feet three times (dropping into the hole, picking up
    the dirt), then look up at the rim of the hole and place one dirt block above the head."""

    def act(self, obs: dict[str, Any], env: SimEnv) -> dict:
        p, w = env.player, env.world
        a = noop()
        fx, fy, fz = _feet(env)
        if "top" not in self.mem:
            self.mem["top"] = fy - 1                  # the surface block under the spawn
            self.mem["col"] = (fx, fz)
        top = self.mem["top"]
        cx, cz = self.mem["col"]
        dug = sum(1 for k in range(3) if not SOLID[w.get(cx, top - k, cz)])
        if dug < 3:
            if not p.body.on_ground:
                a["camera"] = turn_towards(env, None, 90.0)
                return a
            # keep to the middle of the column
            dx, dz = cx + 0.5 - p.pos[0], cz + 0.5 - p.pos[2]
            if math.hypot(dx, dz) > 0.25 and fy > top - 2:
                g = walk_to(env, (cx + 0.5, p.pos[1], cz + 0.5), stop=0.2)
                if g is not None:
                    g["sneak"] = 1
                    g["camera"] = turn_towards(env, None, 90.0)
                    return g
            a["camera"] = turn_towards(env, None, 90.0)
            kind, thing, _ = env.target()
            if p.pitch > 80 and kind == "block":
                a["attack"] = 1
            return a
        if w.get(cx, top, cz) != 0:
            a["camera"] = turn_towards(env, None, 0.0, max_turn=10.0)      # done: look around
            return a
        # sealing: dirt in the hand, then a neighbour face of the top cell
        inv = p.inventory
        if inv.mainhand is None or inv.mainhand.item != "dirt":
            for i in range(9):
                s = inv.slots[i]
                if s is not None and s.item == "dirt":
                    a[f"hotbar.{i + 1}"] = 1
                    return a
            return a                                   # (no dirt: nothing to seal with)
        if self.mem.get("wait", 0) < 6:                # a short look around before raising the head
            self.mem["wait"] = self.mem.get("wait", 0) + 1
            a["camera"] = np.array([np.clip(-10 - p.pitch, -10, 10), 0.0])
            return a
        act = self.place(env, (cx, top, cz), allow_jump=False)
        if act is None:
            a["camera"] = turn_towards(env, p.yaw + 10, -60.0, max_turn=10.0)
            return a
        return act


# --------------------------------------------------------------------------------------- build_gate
@register_expert("build_gate")
class BuildGateExpert(Builder):
    """Build an archway three blocks wide in front of the spawn: two pillars of planks, raised to
    three blocks with a jump, a lintel laid across from both sides, then walk through the gate."""

    def reset(self, env: SimEnv) -> None:
        super().reset(env)
        x, y, z = _feet(env)
        z0 = z + 3
        a, b = x - 2, x + 2
        self.mem["plan"] = [(a, y, z0), (a, y + 1, z0), (b, y, z0), (b, y + 1, z0), (a, y + 2, z0), (b, y + 2, z0),
                            (a + 1, y + 2, z0), (b - 1, y + 2, z0), (x, y + 2, z0)]
        self.mem["stand"] = (x + 0.5, z + 0.5)
        self.mem["through"] = (x + 0.5, z0 + 3.5)

    def act(self, obs: dict[str, Any], env: SimEnv) -> dict:
        p, w = env.player, env.world
        plan = [c for c in self.mem["plan"] if w.name(*c) != "oak_planks"]
        if not plan:
            # walk through the archway and turn round to look at it
            tx, tz = self.mem["through"]
            g = walk_to(env, (tx, p.pos[1], tz), stop=0.4)
            if g is not None:
                return g
            a = noop()
            yaw, _ = angles_to(p.eye, (tx, p.eye[1], tz - 5))
            a["camera"] = turn_towards(env, yaw, -5.0, max_turn=10.0)
            return a
        sx, sz = self.mem["stand"]
        if math.hypot(p.pos[0] - sx, p.pos[2] - sz) > 0.4 and p.body.on_ground:
            g = walk_to(env, (sx, p.pos[1], sz), stop=0.3)
            if g is not None:
                g["camera"] = look_at(env, np.array(plan[0], np.float64) + 0.5)
                g["sneak"] = 1
                return g
        return self.place(env, plan[0])
