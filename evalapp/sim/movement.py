"""Walking, sprinting, sneaking, swimming and jumping, and rowing a boat: the held movement keys turned
into an acceleration for the physics step (Minecraft's per-tick values are in :mod:`physics`)."""
from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from . import interact
from .physics import SNEAK_FACTOR, SPRINT_ACCEL, WALK_ACCEL, WATER_ACCEL, step_body

if TYPE_CHECKING:
    from .env import SimEnv
    from .player import Player

SPRINT_MIN_FOOD = 6          # Minecraft: no sprinting at 3 drumsticks or fewer
USING_SLOWDOWN = 0.2         # drawing a bow or trident, or blocking with a shield
SPRINT_JUMP_BOOST = 0.2
SINK_SPEED = 0.03            # sneaking in a liquid sinks
SAFE_FALL = 3.0              # blocks fallen without damage
BOAT_TURN = 4.0              # degrees per tick
BOAT_SEAT = np.array([0.0, 0.25, 0.0])


def move(env: SimEnv, p: Player, b: dict) -> None:
    """One tick of the player's own movement from the held buttons ``b``."""
    if p.riding is not None:
        if b["sneak"]:
            interact.dismount(env)
        else:
            _row(env, p, b)
            return
    fwd = b["forward"] - b["back"]
    strafe = b["left"] - b["right"]
    p.sneaking = bool(b["sneak"])
    p.sprinting = bool(b["sprint"] and fwd > 0 and not p.sneaking and p.food > SPRINT_MIN_FOOD)
    body = p.body
    liquid = body.in_water or body.in_lava
    ax, az = _acceleration(p, fwd, strafe, liquid)
    jump = bool(b["jump"])
    if jump and body.on_ground and p.sprinting and not liquid:
        y = math.radians(p.yaw)
        body.vel[0] += -math.sin(y) * SPRINT_JUMP_BOOST
        body.vel[2] += math.cos(y) * SPRINT_JUMP_BOOST
    if liquid and p.sneaking:
        body.vel[1] -= SINK_SPEED
    if jump and body.on_ground and not liquid:
        env.emit("jump")
    fall = step_body(body, env.world.blocks, (ax, az), jump=jump, sneak_edge=p.sneaking, swim_up=jump and liquid)
    if fall > SAFE_FALL:
        env.player_hurt(math.ceil(fall - SAFE_FALL), "fall")


def _acceleration(p: Player, fwd: int, strafe: int, liquid: bool) -> tuple[float, float]:
    """The horizontal acceleration (x, z) of the movement keys at the player's yaw."""
    acc = WATER_ACCEL * (2.0 if p.sprinting else 1.0) if liquid else (SPRINT_ACCEL if p.sprinting else WALK_ACCEL)
    if p.sneaking and not liquid:
        acc *= SNEAK_FACTOR
    if p.using in ("bow", "trident", "shield"):
        acc *= USING_SLOWDOWN
    n = math.hypot(fwd, strafe)
    if n == 0:
        return 0.0, 0.0
    f, s = fwd / n * acc, strafe / n * acc
    y = math.radians(p.yaw)
    return s * math.cos(y) - f * math.sin(y), f * math.cos(y) + s * math.sin(y)


def _row(env: SimEnv, p: Player, b: dict) -> None:
    boat = p.riding
    fwd = b["forward"] - b["back"]
    turn = b["right"] - b["left"]
    boat.row(fwd, turn)
    p.yaw = (p.yaw + turn * BOAT_TURN) % 360.0
    if fwd:
        env.emit("row:boat")
    p.body.pos[:] = boat.pos + BOAT_SEAT
    p.body.vel[:] = 0
