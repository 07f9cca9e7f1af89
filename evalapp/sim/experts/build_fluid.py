"""Experts for build_obsidian and build_snow_golems."""
from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np

from ..actions import noop
from .base import Expert, look_at, register_expert
from .tool import (PLANTS, TURN, click, click_on, forward_xz, ground_cell, hotbar, hotbar_slot, look_level,
                   targets_cell, top_centre)

if TYPE_CHECKING:
    from ..env import SimEnv


@register_expert("build_obsidian")
class BuildObsidianExpert(Expert):
    """Dig a one-block mould in the ground ahead, pour a lava bucket into it, then pour water on the
    ground just beyond it: the water runs over the lava source and turns it into obsidian."""

    def act(self, obs: dict[str, Any], env: SimEnv) -> dict:
        p, m, w = env.player, self.mem, env.world
        a = noop()
        if "hole" not in m:
            m["hole"], m["phase"], m["yaw"] = ground_cell(env, 2.5), "dig", p.yaw
        if m.get("wait", 0) > 0:
            m["wait"] -= 1
            return a
        H = m["hole"]
        if m["phase"] == "dig":
            if w.name(*H) == "air":
                m["phase"], m["wait"] = "lava", 4
                return a
            a["camera"] = look_at(env, top_centre(H), TURN)
            if targets_cell(env, H):
                a["attack"] = 1
            else:
                kind, thing, _ = env.target()
                if kind == "block" and w.name(*thing[:3]) in PLANTS:
                    click(self, a, "attack")          # a flower or tall grass in the way
            return a
        if m["phase"] == "lava":
            if w.name(*H) == "lava":
                m["phase"], m["wait"] = "water", 10
                return a
            hotbar(a, 3)
            floor = (H[0], H[1] - 1, H[2])
            fx, fz = forward_xz(m["yaw"])           # the far wall of the mould is what we can see
            aim = np.array([H[0] + 0.5 + 0.45 * fx, H[1] + 0.6, H[2] + 0.5 + 0.45 * fz])
            if p.inventory.selected != 2:
                a["camera"] = look_at(env, aim, TURN)
                return a
            a["camera"] = look_at(env, aim, TURN)
            kind, thing, _ = env.target()
            if kind == "block":
                n = {0: (-1, 0, 0), 1: (1, 0, 0), 2: (0, -1, 0), 3: (0, 1, 0), 4: (0, 0, -1), 5: (0, 0, 1)}[thing[3]]
                if (thing[0] + n[0], thing[1] + n[1], thing[2] + n[2]) == tuple(H) or tuple(thing[:3]) == floor:
                    click(self, a)
            return a
        if m["phase"] == "water":
            if w.name(*H) == "obsidian":
                m["phase"] = "admire"
                return a
            if m.get("poured"):
                return look_level(env, 45.0)            # watch the water run over the lava
            fx, fz = forward_xz(m["yaw"])
            F = (int(math.floor(H[0] + 0.5 + fx)), H[1], int(math.floor(H[2] + 0.5 + fz)))
            if w.name(F[0], F[1] + 1, F[2]) == "water":
                m["poured"] = True
                return a
            hotbar(a, 1)
            if p.inventory.selected != 0:
                a["camera"] = look_at(env, top_centre(F), TURN)
                return a
            return click_on(self, env, a, (F, (F[0], F[1] + 1, F[2])), top_centre(F))
        return look_level(env, 40.0)


@register_expert("build_snow_golems")
class BuildSnowGolemsExpert(Expert):
    """Stack two snow blocks on the ground ahead, then jump and set the carved pumpkin on top."""

    def act(self, obs: dict[str, Any], env: SimEnv) -> dict:
        p, m, w = env.player, self.mem, env.world
        a = noop()
        if "g" not in m:
            m["g"], m["phase"] = ground_cell(env, 2.6), "snow1"
        if m.get("wait", 0) > 0:
            m["wait"] -= 1
            return a
        g = m["g"]
        S1, S2, S3 = ((g[0], g[1] + k, g[2]) for k in (1, 2, 3))
        if m["phase"] == "snow1":
            if w.name(*S1) == "snow_block":
                m["phase"], m["wait"] = "snow2", 4
                return a
            hotbar(a, hotbar_slot(env, "snow_block") + 1)
            return click_on(self, env, a, (g, S1), top_centre(g))
        if m["phase"] == "snow2":
            if w.name(*S2) == "snow_block":
                m["phase"], m["wait"] = "pumpkin", 4
                return a
            if w.name(*S1) != "snow_block":
                m["phase"] = "snow1"
                return a
            hotbar(a, hotbar_slot(env, "snow_block") + 1)
            return click_on(self, env, a, (S1,), top_centre(S1))
        if m["phase"] == "pumpkin":
            if w.name(*S2) != "snow_block":       # the golem came to life (or the stack is gone)
                m["phase"] = "admire"
                return a
            pumpkin = hotbar_slot(env, "carved_pumpkin")
            hotbar(a, pumpkin + 1)
            a["camera"] = look_at(env, top_centre(S2), TURN)
            d = math.hypot(S2[0] + 0.5 - p.pos[0], S2[2] + 0.5 - p.pos[2])
            if d < 2.0:
                a["back"] = 1
            elif d > 3.2:
                a["forward"] = 1
            elif p.body.on_ground and p.inventory.selected == pumpkin and abs(p.pitch - look_pitch(env, S2)) < 8:
                a["jump"] = 1                    # the top of a two-block stack is above eye level
            if p.inventory.selected == pumpkin and targets_cell(env, S2, 3):
                click(self, a)
            return a
        return look_level(env, 10.0)


def look_pitch(env: SimEnv, cell: tuple[int, int, int]) -> float:
    c = top_centre(cell)
    e = env.player.eye
    return -math.degrees(math.atan2(c[1] - e[1], math.hypot(c[0] - e[0], c[2] - e[2])))
