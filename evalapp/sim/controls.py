"""The player's controls: a MineRL action decoded into held buttons and fresh presses, then applied.

Minecraft reacts to some keys while they are held (walking, mining) and to others once per press
(opening the inventory, dropping, swapping hands): :class:`Controls` keeps last step's buttons to tell
the two apart, so its state is that and nothing else.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

from . import interact, screens
from .actions import BUTTONS
from .actions import validate
from .items import HOTBAR_SLOTS
from .movement import move

if TYPE_CHECKING:
    from .env import SimEnv

MAX_PITCH = 90.0
STILL = dict.fromkeys(BUTTONS, 0)


@dataclass(frozen=True)
class Input:
    """One step's controls: ``held`` buttons (0/1), ``pressed`` (went down this step), camera deltas."""

    held: dict
    pressed: dict
    dpitch: float
    dyaw: float


class Controls:
    def __init__(self):
        self.prev: dict = {}            # the buttons held last step

    def decode(self, action: dict) -> Input:
        """Validate ``action`` (ValueError naming the key) and find the buttons pressed this step."""
        held, dpitch, dyaw = validate(action)
        pressed = {k: v and not self.prev.get(k, 0) for k, v in held.items()}
        self.prev = held
        return Input(held, pressed, dpitch, dyaw)

    def apply(self, env: SimEnv, inp: Input) -> None:
        """An open screen takes the input (cursor, clicks, closing: see :mod:`screens`); else ``inventory`` opens
        one; else, awake and alive: look, hotbar, swap, drop, pick, move, attack, use."""
        p, b, press = env.player, inp.held, inp.pressed
        if p.gui is not None:
            screens.handle(env, b, press, inp.dpitch, inp.dyaw)
            if p.alive and not p.sleeping:
                move(env, p, STILL)          # the body still falls and floats; no key moves it
            return
        if press["inventory"] and p.alive and not p.sleeping:
            screens.open_screen(env, "inventory")
            move(env, p, STILL)
            return
        if not p.alive or p.sleeping:
            return
        p.pitch = min(MAX_PITCH, max(-MAX_PITCH, float(p.pitch + inp.dpitch)))
        p.yaw = (p.yaw + inp.dyaw) % 360.0
        for i in range(1, HOTBAR_SLOTS + 1):
            if b[f"hotbar.{i}"]:
                p.inventory.selected = i - 1
        if press["swapHands"]:
            p.inventory.swap_hands()
            env.emit("swap_hands")
        if press["drop"]:
            interact.drop_one(env)
        if press["pickItem"]:
            interact.pick_block(env)
        move(env, p, b)
        interact.attack(env, b["attack"], press["attack"])
        interact.use(env, b["use"], press["use"])
