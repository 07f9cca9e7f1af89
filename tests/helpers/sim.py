"""Staging the embedded world for the engine and render tests (the ``flat`` world is a fixture in tests/sim)."""
from __future__ import annotations

from evalapp.sim.items import ItemStack


def give(env, item, count=1, slot=0, **tags):
    env.player.inventory.slots[slot] = ItemStack(item, count, tags=tags)
    env.player.inventory.selected = slot


def run(env, action, n=1):
    """Step ``n`` times with the same action; returns the list of all events and the last info."""
    events, info = [], None
    for _ in range(n):
        _, _, _, _, info = env.step(dict(action))
        events += info["events"]
    return events, info


def look(env, yaw=None, pitch=None):
    if yaw is not None:
        env.player.yaw = float(yaw)
    if pitch is not None:
        env.player.pitch = float(pitch)


def place_player(env, x, y, z, yaw=0.0, pitch=0.0):
    env.player.body.pos[:] = (x, y, z)
    env.player.body.vel[:] = 0
    env.player.yaw, env.player.pitch = float(yaw), float(pitch)
    env.step({})   # settle: gravity pulls, the floor stops it, on_ground becomes true
    env.step({})
