"""Experts for the tool tasks (use_bow, set_fires, lead_animals, carve_pumpkins, use_trident), and the
small helpers the survive and build_fluid experts share: aiming at a block face or a mob and
clicking once, picking a ground cell ahead, hunting the nearest mob.

All cameras turn at most ``TURN`` degrees a step (VPT's camera is quantised to +-10 degrees), and
``use`` is clicked (pressed for one step, then let go) the way a player right-clicks.
"""
from __future__ import annotations

import math
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np

from ..actions import noop
from ..entities import Entity, ItemEntity, Mob
from .base import Expert, aimed_at, angles_to, look_at, register_expert, turn_towards, walk_to
from .collect import find_blocks

if TYPE_CHECKING:
    from ..env import SimEnv

TURN = 10.0


# ------------------------------------------------------------------------------------------ helpers
def forward_xz(yaw: float) -> tuple[float, float]:
    y = math.radians(yaw)
    return -math.sin(y), math.cos(y)


def ground_cell(env: SimEnv, dist: float, yaw: float | None = None) -> tuple[int, int, int]:
    """The top solid block of the column ``dist`` blocks ahead along ``yaw`` (default: the view)."""
    p = env.player
    fx, fz = forward_xz(p.yaw if yaw is None else yaw)
    x = int(math.floor(p.pos[0] + fx * dist))
    z = int(math.floor(p.pos[2] + fz * dist))
    return x, env.world.surface_y(x, z) - 1, z


def top_centre(cell: tuple[int, int, int]) -> np.ndarray:
    return np.array([cell[0] + 0.5, cell[1] + 1.0, cell[2] + 0.5])


def targets_cell(env: SimEnv, cell: tuple[int, int, int], face: int | None = None) -> bool:
    kind, thing, _ = env.target()
    return kind == "block" and tuple(thing[:3]) == tuple(cell) and (face is None or thing[3] == face)


def targets_entity(env: SimEnv, ent: Entity) -> bool:
    kind, thing, _ = env.target()
    return kind == "entity" and thing is ent


def click(expert: Expert, a: dict, key: str = "use") -> dict:
    """Press ``key`` this step unless it was pressed the step before (a click, not a hold)."""
    last = expert.mem.get(f"_last_{key}", -10)
    if last < expert.t - 1:
        a[key] = 1
        expert.mem[f"_last_{key}"] = expert.t
    return a


PLANTS = ("grass", "dandelion", "poppy", "cornflower", "oak_sapling")


def click_on(expert: Expert, env: SimEnv, a: dict, cells: tuple[tuple[int, int, int], ...], point: np.ndarray,
             tol: float = 6.0) -> dict:
    """Aim at ``point``; once aimed, click ``use`` if the crosshair is on one of ``cells``, or knock
    away a plant that stands in the way (grass and flowers break at once)."""
    a["camera"] = look_at(env, point, TURN)
    if not aimed_at(env, point, tol):
        return a
    kind, thing, _ = env.target()
    if kind == "block" and tuple(thing[:3]) in [tuple(c) for c in cells]:
        return click(expert, a)
    if kind == "block" and env.world.name(*thing[:3]) in PLANTS:
        return click(expert, a, "attack")
    return a


def hotbar_slot(env: SimEnv, item: str) -> int:
    """The first hotbar slot (0-8) holding ``item`` (0 if none does: the key press then does no harm)."""
    slots = env.player.inventory.slots[:9]
    return next((i for i, s in enumerate(slots) if s is not None and s.item == item), 0)


def hotbar(a: dict, slot: int) -> dict:
    """Select hotbar slot ``slot`` (1-based, as the MineRL key)."""
    a[f"hotbar.{slot}"] = 1
    return a


def nearest_mob(env: SimEnv, kinds: tuple[str, ...], radius: float = 40.0,
                where: Callable[[Mob], bool] | None = None) -> Mob | None:
    p = env.player
    best, bd = None, radius
    for e in env.entities:
        if isinstance(e, Mob) and e.alive and e.kind in kinds and (where is None or where(e)):
            d = float(np.linalg.norm(e.pos - p.pos))
            if d < bd:
                best, bd = e, d
    return best


def mob_centre(e: Mob) -> np.ndarray:
    return e.pos + np.array([0.0, e.body.height * 0.6, 0.0])


def approach_and_aim(env: SimEnv, e: Mob, reach: float = 2.6, sprint: bool = False) -> tuple[dict, bool]:
    """Walk up to mob ``e`` and aim at its body. Returns (action, True when the crosshair is on it)."""
    p = env.player
    d = math.hypot(e.pos[0] - p.pos[0], e.pos[2] - p.pos[2])
    if d > reach:
        a = walk_to(env, e.pos, stop=reach, sprint=sprint, max_turn=TURN)
        if a is not None:
            yaw, pitch = angles_to(p.eye, mob_centre(e))
            a["camera"] = turn_towards(env, yaw, pitch if d < 6 else 0.0, TURN)
            return a, False
    a = noop()
    a["camera"] = look_at(env, mob_centre(e), TURN)
    if d < 1.2:
        a["back"] = 1
    return a, targets_entity(env, e)


def nearest_item(env: SimEnv, name: str, radius: float = 8.0) -> ItemEntity | None:
    best, bd = None, radius
    for e in env.entities:
        if isinstance(e, ItemEntity) and e.alive and e.stack.item == name:
            d = float(np.linalg.norm(e.pos - env.player.pos))
            if d < bd:
                best, bd = e, d
    return best


def look_level(env: SimEnv, pitch: float = 0.0) -> dict:
    a = noop()
    a["camera"] = turn_towards(env, None, pitch, TURN)
    return a


# ------------------------------------------------------------------------------------------ use_bow
@register_expert("use_bow")
class UseBowExpert(Expert):
    """Aim a little above the horizon, draw for a full second (plus a few ticks), loose, turn a bit,
    and shoot again."""

    DRAW = 26

    def act(self, obs: dict[str, Any], env: SimEnv) -> dict:
        p = env.player
        m = self.mem
        if "yaw" not in m:
            m["yaw"], m["phase"], m["n"] = p.yaw, "aim", 0
        a = noop()
        if m["phase"] == "aim":
            a["camera"] = turn_towards(env, m["yaw"], -8.0, TURN)
            if abs(((m["yaw"] - p.yaw + 180) % 360) - 180) < 1 and abs(p.pitch + 8) < 1:
                m["phase"], m["n"] = "draw", 0
            return a
        if m["phase"] == "draw":
            m["n"] += 1
            if m["n"] <= self.DRAW:
                a["use"] = 1
                return a
            m["phase"], m["n"] = "rest", 0
            return a
        m["n"] += 1                     # rest: watch the arrow fly
        if m["n"] > 15:
            m["yaw"] = (m["yaw"] + 35) % 360
            m["phase"] = "aim"
        return a


# ---------------------------------------------------------------------------------------- set_fires
def trunk_spots(env: SimEnv, radius: int = 14) -> list[tuple[tuple[int, int, int], tuple[int, int, int]]]:
    """(log cell, air cell beside it on the ground) pairs near the player, nearest first."""
    w = env.world
    out = []
    for c in find_blocks(env, ("oak_log", "birch_log"), radius=radius, dy=(-2, 2)):
        x, y, z = c
        if w.name(x, y - 1, z) not in ("dirt", "grass_block"):
            continue                      # the lowest log of the trunk only
        for dx, dz in ((1, 0), (-1, 0), (0, 1), (0, -1)):
            if w.name(x + dx, y, z + dz) in ("air", "grass") and w.name(x + dx, y - 1, z + dz) in ("dirt", "grass_block"):
                out.append((c, (x + dx, y, z + dz)))
    return out


@register_expert("set_fires")
class SetFiresExpert(Expert):
    """Walk to the nearest tree, light the ground beside its trunk with the flint and steel, step back
    and move on to the next tree."""

    def act(self, obs: dict[str, Any], env: SimEnv) -> dict:
        p, m = env.player, self.mem
        lit = m.setdefault("lit", set())
        tgt = m.get("tgt")
        if m.get("backoff", 0) > 0:                    # step away from the flames
            m["backoff"] -= 1
            a = noop()
            a["back"] = 1
            a["camera"] = turn_towards(env, None, 0.0, TURN)
            return a
        if tgt is None or tgt[0] in lit or env.world.name(*tgt[1]) not in ("air", "grass") \
                or not env.world.name(*tgt[0]).endswith("_log"):        # the fire got to the trunk first
            spots = [s for s in trunk_spots(env) if s[0] not in lit and s[1] not in env.fire]
            if not spots:
                a = noop()
                a["forward"] = 1
                a["camera"] = np.array([0.0, 4.0])
                return a
            # prefer the side of the trunk that faces us
            spots.sort(key=lambda s: math.hypot(s[1][0] + 0.5 - p.pos[0], s[1][2] + 0.5 - p.pos[2]))
            tgt = m["tgt"] = spots[0]
        log, air = tgt
        spot = np.array([air[0] + 0.5, air[1], air[2] + 0.5])
        d = math.hypot(spot[0] - p.pos[0], spot[2] - p.pos[2])
        # the face of the log that looks at the air cell
        face = {(1, 0): 1, (-1, 0): 0, (0, 1): 5, (0, -1): 4}[(air[0] - log[0], air[2] - log[2])]
        if d > 1.9:
            a = walk_to(env, spot, stop=1.9, max_turn=TURN)
            if a is not None:
                return a
        aim = np.array([log[0] + 0.5, log[1] + 0.4, log[2] + 0.5])
        n = {0: (-0.5, 0), 1: (0.5, 0), 4: (0, -0.5), 5: (0, 0.5)}[face]
        aim[0] += n[0] * 0.98
        aim[2] += n[1] * 0.98
        a = noop()
        a["camera"] = look_at(env, aim, TURN)
        kind, thing, _ = env.target()
        if targets_cell(env, log, face):
            click(self, a)
            if a["use"]:
                lit.add(log)
                m["backoff"] = 12
        elif kind == "block" and env.world.name(*thing[:3]) in PLANTS:
            click(self, a, "attack")               # a weed in the cell beside the trunk hides the log's face
        elif d < 0.8:
            a["back"] = 1
        return a


# ------------------------------------------------------------------------------------- lead_animals
@register_expert("lead_animals")
class LeadAnimalsExpert(Expert):
    """Walk up to the nearest animal not on a lead yet and right-click it with the lead."""

    def act(self, obs: dict[str, Any], env: SimEnv) -> dict:
        e = nearest_mob(env, ("sheep", "cow"), where=lambda e: e.leashed_to is None)
        if e is None:
            return look_level(env)
        a, on = approach_and_aim(env, e)
        if on:
            click(self, a)
        return a


# ----------------------------------------------------------------------------------- carve_pumpkins
@register_expert("carve_pumpkins")
class CarvePumpkinsExpert(Expert):
    """Place a pumpkin two blocks ahead, carve its face with the shears, break it and pick it up."""

    def act(self, obs: dict[str, Any], env: SimEnv) -> dict:
        p, m, w = env.player, self.mem, env.world
        if "cell" not in m:
            g = ground_cell(env, 2.5)
            m["cell"], m["P"], m["phase"] = g, (g[0], g[1] + 1, g[2]), "place"
        g, P = m["cell"], m["P"]
        a = noop()
        if m.get("wait", 0) > 0:            # a beat between steps, as a player takes
            m["wait"] -= 1
            return a
        if m["phase"] == "place":
            if w.name(*P) == "pumpkin":
                m["phase"], m["wait"] = "carve", 6
            else:
                hotbar(a, 2)
                if p.inventory.selected == 1:
                    click_on(self, env, a, (g, P), top_centre(g))
                else:
                    a["camera"] = look_at(env, top_centre(g), TURN)
                return a
        if m["phase"] == "carve":
            if w.name(*P) == "carved_pumpkin":
                m["phase"], m["wait"] = "break", 8
            else:
                hotbar(a, 1)
                a["camera"] = look_at(env, np.array(P, float) + 0.5, TURN)
                if p.inventory.selected == 0 and targets_cell(env, P):
                    click(self, a)
                return a
        if m["phase"] == "break":
            if w.name(*P) != "carved_pumpkin":
                m["phase"] = "pickup"
            else:
                a["camera"] = look_at(env, np.array(P, float) + 0.5, TURN)
                if targets_cell(env, P):
                    a["attack"] = 1
                return a
        item = nearest_item(env, "carved_pumpkin")
        if item is not None:
            b = walk_to(env, item.pos, stop=0.2, max_turn=TURN)
            if b is not None:
                b["camera"] = turn_towards(env, angles_to(p.eye, item.pos)[0], 30.0, TURN)
                return b
        return look_level(env)


# -------------------------------------------------------------------------------------- use_trident
@register_expert("use_trident")
class UseTridentExpert(Expert):
    """Knock out the grass block ahead with the trident, then, in the rain, draw it for a full second
    and let go: the riptide launches the player; land, turn a little and launch again."""

    DRAW = 26

    def act(self, obs: dict[str, Any], env: SimEnv) -> dict:
        p, m, w = env.player, self.mem, env.world
        a = noop()
        if "phase" not in m:
            m["cell"], m["phase"], m["n"] = ground_cell(env, 2.0), "break", 0
        if m["phase"] == "break":
            c = m["cell"]
            if w.name(*c) not in ("grass_block", "dirt") or m["n"] > 80:
                m["phase"], m["yaw"], m["n"] = "aim", p.yaw, 0
            else:
                m["n"] += 1
                a["camera"] = look_at(env, top_centre(c), TURN)
                if targets_cell(env, c) or targets_cell(env, (c[0], c[1] + 1, c[2])):
                    a["attack"] = 1
                return a
        if m["phase"] == "aim":
            a["camera"] = turn_towards(env, m["yaw"], -20.0, TURN)
            if abs(((m["yaw"] - p.yaw + 180) % 360) - 180) < 1 and abs(p.pitch + 20) < 1 and p.body.on_ground:
                m["phase"], m["n"] = "draw", 0
            return a
        if m["phase"] == "draw":
            m["n"] += 1
            if m["n"] <= self.DRAW:
                a["use"] = 1
                return a
            m["phase"], m["n"] = "fly", 0
            return a
        m["n"] += 1                     # fly, land, look around
        a["camera"] = turn_towards(env, None, 0.0, 3.0)
        if m["n"] > 10 and p.body.on_ground:
            m["yaw"] = (m["yaw"] + 40) % 360
            m["phase"] = "aim"
        return a
