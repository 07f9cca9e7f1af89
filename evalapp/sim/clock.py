"""The episode's clock: the step count, the world's game time (20 ticks a second) and sleeping through
the night. A tick runs the player's :class:`~evalapp.sim.vitals.Vitals` in Minecraft's order."""
from __future__ import annotations

from typing import TYPE_CHECKING

from .world import TICKS_PER_DAY

if TYPE_CHECKING:
    from collections.abc import Callable

    from .player import Player
    from .vitals import Vitals
    from .world import World

SLEEP_TICKS = 100            # ticks in bed before the night is skipped


class Clock:
    def __init__(self, world: World, player: Player, emit: Callable[[str], None]):
        self.world, self.player, self.emit = world, player, emit
        self.steps = 0

    def tick(self, vitals: Vitals) -> None:
        """Advance game time one tick: time, the player's vitals, sleep, regeneration, then the step count."""
        self.world.time += 1
        vitals.tick()
        self._sleep()
        vitals.regenerate(self.steps)
        self.steps += 1

    def _sleep(self) -> None:
        p, w = self.player, self.world
        if not p.sleeping:
            return
        p.sleep_ticks += 1
        if p.sleep_ticks >= SLEEP_TICKS:
            w.time += (TICKS_PER_DAY - w.time_of_day) % TICKS_PER_DAY
            w.raining = False
            p.sleeping = False
            p.sleep_ticks = 0
            self.emit("wake_up")
            self.emit("skip_night")
