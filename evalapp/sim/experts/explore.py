"""Experts for the explore tasks: run_and_explore, climb_the_mountain, mine_horizontally, travel_by_boat."""
from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np

from ..actions import noop
from ..blocks import SOLID
from ..entities import Boat
from ..raycast import ray_block
from ..world import SEA_LEVEL as SEA_LEVEL_Y
from .base import Expert, aimed_at, angles_to, look_at, register_expert, turn_towards, walk_to

if TYPE_CHECKING:
    from ..env import SimEnv


def _ahead_blocked(env: SimEnv, yaw: float, dist: float = 1.6) -> bool:
    """True if a solid block stands at head height (or a 2-high wall) ``dist`` blocks ahead."""
    p, w = env.player, env.world
    y = math.radians(yaw)
    x = p.pos[0] - math.sin(y) * dist
    z = p.pos[2] + math.cos(y) * dist
    fx, fz = int(math.floor(x)), int(math.floor(z))
    feet = int(math.floor(p.pos[1] + 1e-6))
    return bool(SOLID[w.get(fx, feet + 1, fz)] or (SOLID[w.get(fx, feet, fz)] and SOLID[w.get(fx, feet + 2, fz)]))


class _Walker(Expert):
    """Steady walking towards a heading: jumps one-block steps, steers round trees and walls, and
    side-steps when it makes no progress."""

    def heading_action(self, env: SimEnv, yaw: float, sprint: bool = True) -> dict:
        p = env.player
        a = noop()
        want = self.mem.get("detour")
        if want is not None and self.t >= self.mem.get("detour_until", 0):
            want = self.mem["detour"] = None
        if want is None and _ahead_blocked(env, yaw):
            for off in (25, -25, 50, -50, 80, -80):
                if not _ahead_blocked(env, yaw + off, 2.0):
                    want = self.mem["detour"] = (yaw + off) % 360
                    self.mem["detour_until"] = self.t + 20
                    break
        target_yaw = want if want is not None else yaw
        a["camera"] = turn_towards(env, target_yaw, 5.0, max_turn=10.0)
        diff = abs(((target_yaw - p.yaw + 180) % 360) - 180)
        if diff < 50:
            a["forward"] = 1
            a["sprint"] = int(sprint)
        if p.body.hit_wall or p.body.in_water:
            a["jump"] = 1
        # no progress for a while: step sideways
        last = self.mem.get("last_pos")
        if self.t % 20 == 0:
            if last is not None and math.hypot(p.pos[0] - last[0], p.pos[2] - last[1]) < 1.0:
                self.mem["side_until"] = self.t + 12
            self.mem["last_pos"] = (float(p.pos[0]), float(p.pos[2]))
        if self.t < self.mem.get("side_until", 0):
            a["left"] = 1
            a["jump"] = 1
        return a


@register_expert("run_and_explore")
class RunAndExploreExpert(_Walker):
    """Sprint away from the spawn in one direction, jumping over bumps, steering round trees."""

    def act(self, obs: dict[str, Any], env: SimEnv) -> dict:
        if "heading" not in self.mem:
            self.mem["heading"] = env.player.yaw
        return self.heading_action(env, self.mem["heading"], sprint=True)


@register_expert("climb_the_mountain")
class ClimbTheMountainExpert(_Walker):
    """Walk up the slope straight towards the summit, jumping each step; at the top, look around."""

    def act(self, obs: dict[str, Any], env: SimEnv) -> dict:
        p = env.player
        top = env.world.landmarks["mountain_top"]
        goal = np.array([top[0] + 0.5, top[1], top[2] + 0.5])
        d = math.hypot(goal[0] - p.pos[0], goal[2] - p.pos[2])
        if d < 1.0 or self.mem.get("arrived"):
            self.mem["arrived"] = True
            a = noop()
            a["camera"] = np.array([np.clip(10 - p.pitch, -5, 5), 3.0])      # admire the view
            return a
        yaw, _ = angles_to(p.eye, (goal[0], p.eye[1], goal[2]))
        a = self.heading_action(env, yaw, sprint=d > 6)
        if d < 3:
            a["sprint"] = 0
        return a


@register_expert("mine_horizontally")
class MineHorizontallyExpert(Expert):
    """Walk to the cave wall, then dig a two-high tunnel straight into the rock: head block, feet
    block, step forward, repeat, keeping the same floor height."""

    def reset(self, env: SimEnv) -> None:
        super().reset(env)
        w = env.world
        p = env.player
        x0, y0, z0 = (int(math.floor(v)) for v in p.pos)
        best = None
        for dx, dz in ((0, 1), (0, -1), (1, 0), (-1, 0)):
            # the direction with the most rock at feet and head height within 6..16 blocks
            solid = sum(int(SOLID[w.get(x0 + dx * k, y0 + h, z0 + dz * k)]) for k in range(5, 17) for h in (0, 1))
            if best is None or solid > best[0]:
                best = (solid, dx, dz)
        self.mem["dir"] = (best[1], best[2])
        self.mem["floor"] = y0
        self.mem["origin"] = (x0, z0)
        self.mem["k"] = 1

    def act(self, obs: dict[str, Any], env: SimEnv) -> dict:
        p, w = env.player, env.world
        dx, dz = self.mem["dir"]
        x0, z0 = self.mem["origin"]
        y0 = int(math.floor(p.pos[1] + 1e-6))
        # the column the player stands in along the line, and the next one to clear
        k = self.mem["k"]
        cx, cz = x0 + dx * k, z0 + dz * k
        a = noop()
        for h in (1, 0):                     # head block first, then the feet block
            cell = (cx, y0 + h, cz)
            if SOLID[w.get(*cell)]:
                here = (x0 + dx * (k - 1) + 0.5, z0 + dz * (k - 1) + 0.5)
                if math.hypot(p.pos[0] - here[0], p.pos[2] - here[1]) > 1.2:
                    g = walk_to(env, (here[0], p.pos[1], here[1]), stop=0.3)
                    if g is not None:
                        return g
                # aim at the centre of the face that looks back at the player
                aim = np.array([cx + 0.5 - dx * 0.5, y0 + h + 0.5, cz + 0.5 - dz * 0.5])
                a["camera"] = look_at(env, aim, max_turn=10.0)
                kind, thing, _ = env.target()
                if kind == "block" and tuple(thing[:3]) == cell:
                    a["attack"] = 1
                elif kind == "block" and aimed_at(env, aim, 4.0):
                    a["attack"] = 1          # something nearer in the way (a ledge): dig it too
                return a
        # both cleared: step into the column
        centre = (cx + 0.5, p.pos[1], cz + 0.5)
        g = walk_to(env, centre, stop=0.35, max_turn=10.0)
        if g is None:
            self.mem["k"] = k + 1
            g = noop()
        yaw, _ = angles_to(p.eye, (cx + 0.5 + dx, p.eye[1], cz + 0.5 + dz))
        g["camera"] = turn_towards(env, yaw, 10.0, max_turn=10.0)
        return g


@register_expert("travel_by_boat")
class TravelByBoatExpert(Expert):
    """Walk to the water's edge, put the boat on the water, get in, and row out to sea."""

    def act(self, obs: dict[str, Any], env: SimEnv) -> dict:
        p, w = env.player, env.world
        a = noop()
        if p.riding is not None:
            # row, keeping the bow pointed out to sea (+z) with small steering corrections
            boat = p.riding
            err = ((self.mem.setdefault("course", 0.0) - boat.yaw + 180) % 360) - 180
            a["forward"] = 1
            if err > 6:
                a["right"] = 1               # right turns the boat towards larger yaw
            elif err < -6:
                a["left"] = 1
            a["camera"] = turn_towards(env, None, 25.0, max_turn=5.0)     # the bow in view
            return a
        boats = [e for e in env.entities if isinstance(e, Boat)]
        if boats:
            boat = boats[0]
            aim = boat.pos + np.array([0.0, 0.3, 0.0])
            dist = math.hypot(aim[0] - p.pos[0], aim[2] - p.pos[2])
            if dist > 2.5:
                g = walk_to(env, aim, stop=2.2)
                if g is not None:
                    return g
            a["camera"] = look_at(env, aim)
            kind, thing, _ = env.target()
            if kind == "entity" and thing is boat and float(np.abs(a["camera"]).max()) < 3.0 \
                    and self.t - self.mem.get("last_use", -9) > 1:
                a["use"] = 1
                self.mem["last_use"] = self.t
            return a
        # the first open water ahead (+z, the sea): walk to within two blocks of it
        x, z = p.pos[0], p.pos[2]
        fx = int(math.floor(x))
        if "water" not in self.mem:
            for k in range(1, 30):
                cz = int(math.floor(z)) + k
                if w.name(fx, SEA_LEVEL_Y, cz) == "water" and w.name(fx, SEA_LEVEL_Y + 1, cz) == "air":
                    self.mem["water"] = (fx, SEA_LEVEL_Y, cz)
                    break
        cell = self.mem.get("water")
        if cell is None:
            a["forward"] = 1
            return a
        aim = np.array([cell[0] + 0.5, cell[1] + 0.9, cell[2] + 0.5])
        if math.hypot(aim[0] - x, aim[2] - z) > 2.2 and not p.body.in_water:
            g = walk_to(env, aim, stop=2.0)
            if g is not None:
                g["camera"] = turn_towards(env, 0.0, 20.0, max_turn=10.0)
                return g
        a["camera"] = look_at(env, aim)
        hit = ray_block(w, p.eye, p.look(), 4.5, liquids=True)
        steady = float(np.abs(a["camera"]).max()) < 1.0        # the crosshair is where this step's click lands
        on_water = hit is not None and w.name(*hit[:3]) == "water"
        if steady and on_water and self.t - self.mem.get("last_use", -9) > 1:
            a["use"] = 1
            self.mem["last_use"] = self.t
        elif steady and not on_water:
            a["forward"] = 1                 # the beach's edge hides the water: step up to the edge
            a["sneak"] = 1
        return a
        aim = np.array([math.floor(x) + 0.5, SEA_LEVEL_Y + 0.9, math.floor(z + 2.5) + 0.5])
        a["camera"] = look_at(env, aim)
        if aimed_at(env, aim, 3.0) and self.t - self.mem.get("last_use", -9) > 1:
            a["use"] = 1
            self.mem["last_use"] = self.t
        return a
